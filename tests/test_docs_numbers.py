"""The numbers README and docs/ state, recomputed from the code and the committed CSVs.

A doc that drifts from the code fails here: the quick tour's and Table 3's DAFs (recomputed
through ``vbi_env.simulate``, the same crossings as the study), the paper's Table 3 values
(``vbi_env/data/paper_table3.csv``), the observation scales and episode length of the envs,
the paper bridge's frequencies, the benchmark tables and the ranges quoted from them
(``benchmarks/*.csv``), and docs/api.md against the public API.
"""

from __future__ import annotations

import csv
import dataclasses
import importlib
import inspect
import re
from functools import cache
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import vbi_env
from vbi_env.config import RoadConfig, SolverConfig
from vbi_env.core.reproducibility import printed_matches
from vbi_env.envs import ENV_DEFINITIONS
from vbi_env.study import RUN_COLUMNS, preset

pytestmark = pytest.mark.pinned  # compares with stored results: the reproducibility policy

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
DOCS = REPO / "docs"


def text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def table_after(doc: str, heading: str) -> list[list[str]]:
    """The cells of the first Markdown table after the line starting with ``heading``."""
    lines = doc.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith(heading))
    rows: list[list[str]] = []
    for line in lines[start + 1 :]:
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif rows:
            break
    return rows[2:]  # without the header and the --- line


def close(doc_value: str, value: float) -> bool:
    """``doc_value`` is ``value`` as the doc prints it, within half a unit of its last digit
    plus what the value may move across machines (the reproducibility policy:
    ``vbi_env.core.reproducibility.printed_matches``, ``REPRODUCIBILITY_RTOL`` of the value)."""
    return printed_matches(doc_value, value)


#: A number as a doc prints it (sign, digits, fraction, exponent).
_PRINTED = r"[-+−]?\d+(?:\.\d+)?(?:[eE][-+−]?\d+)?"


def says(doc: str, template: str, *values: float) -> bool:
    """``doc`` contains ``template`` with each ``{}`` a printed number that is its value (as
    ``close`` compares them: the reproducibility policy, not the characters)."""
    parts = template.split("{}")
    assert len(parts) == len(values) + 1, template
    pattern = re.escape(parts[0]) + "".join(f"({_PRINTED})" + re.escape(part) for part in parts[1:])
    return any(
        all(close(m.group(i + 1), v) for i, v in enumerate(values))
        for m in re.finditer(pattern, doc)
    )


def csv_rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


# ---------------------------------------------------------------- Table 3 and the quick tour


@cache
def paper_table3() -> dict[float, dict[str, str]]:
    rows = csv_rows(REPO / "vbi_env" / "data" / "paper_table3.csv")
    return {float(r["sr_1e6"]): r for r in rows}


@cache
def _table3(convention: str) -> dict[float, tuple[np.ndarray, np.ndarray]]:
    """DAFs and lift-off flags of the paper-table3 preset's crossings, per level (G_d, m^3).

    The study's crossings (its seeds, levels and env keys) in one batched ``simulate`` call:
    the profiles of every level, drawn as the study draws them.
    """
    cfg = preset("paper-table3")
    kwargs = cfg.core_kwargs(convention, cfg.levels[-1], cfg.speeds[0])
    road = kwargs.pop("road")
    profiles = [
        vbi_env.build_road({**road, "gd": gd}).sample(np.random.default_rng(seed))
        for gd in cfg.levels
        for seed in cfg.seeds
    ]
    res = vbi_env.simulate(**kwargs, road=road, profiles=profiles, record=())
    n = cfg.profiles
    return {
        gd: (res.daf[i * n : (i + 1) * n], res.lift_off[i * n : (i + 1) * n])
        for i, gd in enumerate(cfg.levels)
    }


def our_table3(convention: str, level: float) -> tuple[np.ndarray, np.ndarray]:
    """DAFs and lift-off flags of the paper-table3 preset's crossings of one level (m^3)."""
    table = _table3(convention)
    return table[min(table, key=lambda gd: abs(gd - level))]


def test_paper_columns_of_the_reproduction_are_the_paper_csv():
    doc = text(DOCS / "paper_reproduction.md")
    for conv in ("iso", "paper-literal", "paper-angular"):
        rows = table_after(doc, f"**{conv}**")
        assert len(rows) == 6
        for row in rows:
            paper = paper_table3()[float(row[1])]
            assert row[2] == paper["road"]
            for cell, key in zip(row[11:15], ("mean", "max", "min", "std"), strict=True):
                assert (cell == "–") if not paper[key] else close(cell, float(paper[key])), row


def test_table3_iso_rows_recomputed():
    doc = text(DOCS / "paper_reproduction.md")
    cfg = preset("paper-table3")
    rows = table_after(doc, "**iso**")
    assert [float(r[1]) * 1e-6 for r in rows] == pytest.approx(list(cfg.levels), rel=1e-12)
    for row in rows:
        daf, lift = our_table3("iso", float(row[1]) * 1e-6)
        stats = (daf.mean(), daf.max(), daf.min(), daf.std(ddof=1), np.percentile(daf, 95))
        for cell, value in zip(row[5:10], stats, strict=True):
            assert close(cell, value), (row, cell, value)
        assert int(row[10]) == int(lift.sum()), row


def test_readme_table3_framing_recomputed():
    readme = text(README)
    cfg = preset("paper-table3")
    assert cfg.n_crossings == 600 and "600 crossings" in readme
    levels = ", ".join(f"{round(g * 1e6):d}" for g in cfg.levels)
    assert f"S_r = {levels} × 1e-6 m³" in readme.replace("\n", " ")
    paper = paper_table3()
    mean = {g: our_table3("iso", g * 1e-6)[0].mean() for g in (0, 512, 2048, 8192)}
    flat = " ".join(readme.split())
    for g in (512, 8192):
        assert says(flat, f"S_r = {g}: {{}} against {{}}", mean[g], float(paper[g]["mean"]))
    assert says(flat, "the smooth road gives {} against {}", mean[0], float(paper[0]["mean"]))
    ratios = [mean[g] / float(paper[g]["mean"]) for g in (512, 2048, 8192)]
    assert says(flat, "{}–{} times the paper's", min(ratios), max(ratios))
    ours = [our_table3("paper-angular", g * 1e-6)[0].std(ddof=1) for g in (512, 2048, 8192)]
    theirs = [paper[g]["std"] for g in (512, 2048, 8192)]
    assert says(flat, f"std {{}}, {{}}, {{}} against {', '.join(theirs)}", *ours)


def test_quick_tour_numbers():
    readme = " ".join(text(README).split())
    res = vbi_env.simulate(road="C", speed=10.0, seeds=range(100))
    assert says(readme, "1 + IM at the midspan of span 1: {} {}", res.daf.mean(), res.daf.std())
    assert vbi_env.build_road("C").config.gd == pytest.approx(256e-6, rel=1e-12)
    assert "G_d = 256e-6 m³" in readme
    upper = our_table3("iso", 512e-6)[0].mean()
    upper_text = 'road={"gd": 512e-6} or {"class": "C", "class_value": "upper"}'
    assert says(readme, f"{upper_text}, mean {{}}", upper)
    upper_class = vbi_env.build_road({"class": "C", "class_value": "upper"}).config.gd
    assert upper_class == pytest.approx(512e-6, rel=1e-12)
    bridge = vbi_env.build_bridge("nguyen-tri-phuong")
    freqs = bridge.natural_frequencies(5)
    assert says(readme, "print(bridge.natural_frequencies(5)) # Hz: {} {} {} {} {}", *freqs)
    w = bridge.static_deflection([11.175], [245e3], 11.175)
    assert says(readme, "# m, downward: {}", float(np.squeeze(w)))
    envs = " ".join(text(DOCS / "envs.md").split())
    assert says(envs, 'mean 1 + IM is {} for `road="C"` and {}', res.daf.mean(), upper)


# ---------------------------------------------------------------- defaults


def test_defaults_stated_in_the_readme():
    readme = " ".join(text(README).split())
    solver = SolverConfig()
    assert solver.dt == 1e-3 and "dt = 1 ms" in readme
    assert solver.modes == "auto" and solver.modal_cutoff == 250.0
    assert '(`modes="auto"`: every mode up to 250 Hz' in readme
    zeta = vbi_env.build_bridge().damping_ratios(2)
    assert zeta == pytest.approx([0.027, 0.027], abs=5e-5)
    assert "Rayleigh damping 2.7 % on modes 1–2 by default" in readme
    spacing = vbi_env.build_vehicle().config.axle_spacing
    assert f"axle spacing {spacing[0]:g} + {spacing[1]:g} m (assumed)" in readme
    assert RoadConfig().convention == "iso" and "(`iso` default," in readme


# ---------------------------------------------------------------- envs: defaults and scales


def test_observation_scales_and_episode_length_in_envs_md():
    envs = " ".join(text(DOCS / "envs.md").split())
    env = gym.make("vbi/Crossing-v0")  # every v0 id has this layout (SpeedControl-v0 is
    layout = env.unwrapped.observation_layout  # deprecated in favour of v1 by gymnasium)
    bridge = vbi_env.build_bridge()
    f1 = bridge.natural_frequencies(1)[0]
    scale = dict(zip(layout.names, layout.scale, strict=True))
    deflection = scale["deflection@11.175m"]
    assert f"{layout.size} entries for the defaults" in envs
    assert says(envs, "({} mm for the defaults)", deflection * 1e3)
    assert says(envs, "({} m/s; f1 = {} Hz)", deflection * 2 * np.pi * f1, f1)
    assert scale["deflection_rate@11.175m"] == pytest.approx(deflection * 2 * np.pi * f1)
    assert says(envs, "deck length L ({} m)", scale["position"])
    assert f"| speed (m/s) | {scale['speed']:g} m/s |" in envs
    assert {scale[n] for n in layout.names if n.endswith("_displacement")} == {0.01}
    assert {scale[n] for n in layout.names if n.endswith("_velocity")} == {0.1}
    steps = env.unwrapped.decisions_per_episode
    assert f"`decision_interval=0.1` ({steps} steps per episode)" in envs
    env.close()


def test_paper_bridge_frequencies_in_validation_md():
    rows = table_after(text(DOCS / "validation.md"), "The paper's bridge (two 22.35 m spans")
    bridge = vbi_env.build_bridge()
    f = bridge.natural_frequencies(len(rows))
    zeta = bridge.damping_ratios(len(rows))
    for row, fi, zi in zip(rows, f, zeta, strict=True):
        assert close(row[1], fi) and close(row[2], zi), row


def test_readme_env_speeds_are_the_envs_md_table():
    rows = {r[0]: r[1] for r in table_after(text(DOCS / "envs.md"), "| environment | env-steps/s")}
    readme = " ".join(text(README).split())
    single = rows["SpeedControl-v0 single"].replace(" – ", "–")
    vector = rows["SpeedControl-v0 vector ×64"].replace(" – ", "–")
    assert f"env runs {single} steps/s" in readme
    assert f"native vector env {vector} env-steps/s" in readme


# ---------------------------------------------------------------- benchmarks


@cache
def bench() -> dict[tuple[str, str], dict[str, str]]:
    return {(r["task"], r["policy"]): r for r in csv_rows(REPO / "benchmarks" / "results.csv")}


@cache
def sweep() -> list[dict[str, str]]:
    return csv_rows(REPO / "benchmarks" / "constant_speed_sweep.csv")


def test_readme_benchmark_table_is_the_csv_and_the_benchmarks_doc():
    lines = [
        line
        for line in text(README).splitlines()
        if line.startswith(("| `speed-control`", "| `braking`"))
    ]
    assert len(lines) == len(bench())
    doc_rows = {(r[0], r[1]): r for r in table_after(text(DOCS / "benchmarks.md"), "## Results")}
    for line in lines:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        task, policy = cells[0].strip("`"), cells[1].strip("`")
        row = bench()[(task, policy)]
        ret, ci = cells[3].split(" ± ")
        assert cells[2] == row["episodes"]
        assert close(ret, float(row["return_mean"])) and close(ci, float(row["return_ci95"]))
        for cell, key in zip(cells[4:7], ("daf_mean", "daf_p95", "travel_time_mean"), strict=True):
            assert close(cell, float(row[key])), (line, key)
        # the same strings as docs/benchmarks.md's table (one rounding for both)
        doc = doc_rows[(task, policy)]
        assert [cells[3], *cells[4:7]] == [doc[2], doc[3], doc[4], doc[5]], (line, doc)


def test_ranges_quoted_in_benchmarks_md():
    doc = " ".join(text(DOCS / "benchmarks.md").split())
    learned = ("ppo", "sac")
    jerk = [float(r["jerk_mean"]) for k, r in bench().items() if k[1] not in learned]
    assert f"against {min(jerk):.2f}–{max(jerk):.2f} for the baselines" in doc
    ppo = [float(bench()[(t, "ppo")]["jerk_mean"]) for t in ("speed-control", "braking")]
    assert f"mean jerk {ppo[0]:.1f}–{ppo[1]:.1f} m/s³ for PPO" in doc
    sc = [r for r in sweep() if r["task"] == "speed-control"]
    daf = [float(r["daf_mean"]) for r in sc]
    assert f"a mean DAF of {min(daf):.3f}–{max(daf):.3f} across 4–16 m/s" in doc
    p95 = [float(bench()[(t, "ppo")]["daf_p95"]) for t in ("speed-control", "braking")]
    assert f"its 95th percentile ({p95[0]:.3f}, {p95[1]:.3f})" in doc
    # below the mean of every constant speed of the sweep except the slowest of speed-control
    above = [r["policy"] for r in sc if float(r["daf_mean"]) <= p95[0]]
    assert above == ["constant-speed-4"]
    slowest = next(r for r in sc if r["policy"] == "constant-speed-4")
    assert (
        f"(4 m/s: {float(slowest['daf_mean']):.3f}, a {float(slowest['travel_time_mean']):.0f} s"
        in doc
    )
    braking = [float(r["daf_mean"]) for r in sweep() if r["task"] == "braking"]
    assert min(braking) > p95[1]


# ---------------------------------------------------------------- docs/api.md


def _resolve(dotted: str):
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            obj = getattr(obj, name)
        return obj
    raise ImportError(dotted)


def test_api_md_names_exist_and_cover_the_public_api():
    api = text(DOCS / "api.md")
    names = set(re.findall(r"(vbi_env(?:\.[A-Za-z_][A-Za-z0-9_]*)+)", api))
    for dotted in sorted(names):
        _resolve(dotted)  # raises for a name that does not exist
    for name in vbi_env.__all__:
        assert f"vbi_env.{name}" in names, f"vbi_env.{name} is not documented in docs/api.md"
    for name in ("run_study", "StudyResult", "load_study", "preset", "StudyConfig"):
        assert f"vbi_env.study.{name}" in names


def test_api_md_env_ids():
    api = text(DOCS / "api.md")
    ids = set(re.findall(r"`(vbi/[A-Za-z]+-v\d+)`", api))
    assert ids == set(ENV_DEFINITIONS)  # every registered id, and only those
    for env_id, spec in ENV_DEFINITIONS.items():  # the classes it names are the id's entry points
        assert f"`{spec.module}.{spec.env_class}`" in api, env_id
        assert f"`{spec.module}.{spec.vector_env_class}`" in api, env_id


def test_api_md_simulate_signature():
    api = text(DOCS / "api.md")
    head = re.search(r"### `vbi_env\.simulate\((.*)\)`", api).group(1)
    documented = [p.split("=")[0].strip().lstrip("*") for p in re.split(r",\s*(?![^()]*\))", head)]
    documented = [p for p in documented if p]
    actual = [
        ("solver" if p.kind is p.VAR_KEYWORD else name)
        for name, p in inspect.signature(vbi_env.simulate).parameters.items()
    ]
    assert documented == actual
    for name, p in inspect.signature(vbi_env.simulate).parameters.items():
        if p.default is not inspect.Parameter.empty:
            assert f"{name}={p.default!r}".replace("'", '"') in head, name


def test_api_md_result_fields():
    api = text(DOCS / "api.md")
    rows = table_after(api, "### `vbi_env.CrossingResult`")
    documented = set()
    for row in rows:
        documented.update(re.findall(r"`([a-z_]+)`", row[0]))
    fields = {f.name for f in dataclasses.fields(vbi_env.CrossingResult)}
    assert documented == fields | {"im"}
    members = table_after(api, "### `vbi_env.Bridge(config)`")
    for row in members:
        for name in re.findall(r"`([a-z_]+)", row[0]):
            assert hasattr(vbi_env.Bridge, name), name
    study_rows = table_after(api, "### `vbi_env.study.StudyResult`")
    from vbi_env.study import StudyResult

    attrs = {f.name for f in dataclasses.fields(StudyResult)} | {"table", "replay"}
    for row in study_rows:
        for name in re.findall(r"`([a-z_]+)", row[0]):
            assert name in attrs, name
    runs_row = next(r for r in study_rows if r[0] == "`runs`")
    for col in RUN_COLUMNS:
        assert f"`{col}`" in runs_row[1], col
