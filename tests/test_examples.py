"""The example scripts in examples/ run end to end at a tiny size.

The PPO examples run a few hundred env steps; the own-bridge study (examples/own_bridge.py and
examples/three_span_study.toml) runs two crossings on the numpy backend (the study's default:
no numba variant of the five-axle truck is compiled).
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: one 22.35 m span and 5 m of approach at 0.2 s per decision: v1 episodes of ~20 steps
TINY = json.dumps(
    {
        "bridge": "simply-supported",
        "approach_length": 5.0,
        "decision_interval": 0.2,
        "road": {"class": "A", "harmonics": 64},
    }
)
pytestmark = pytest.mark.filterwarnings("ignore:.*is out of date.*:DeprecationWarning")


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check_returns(returns: list[float], printed: str, num_envs: int) -> None:
    # 256 steps of ~20-step episodes: every sub-env finishes several episodes
    assert len(returns) >= num_envs
    assert all(math.isfinite(r) for r in returns)
    lines = [line for line in printed.splitlines() if line.startswith("global_step=")]
    lines = [line for line in lines if "episodic_return=" in line]
    assert len(lines) == len(returns)
    assert float(lines[0].rsplit("=", 1)[1]) == pytest.approx(returns[0], abs=5e-5)


@pytest.mark.parametrize("env_id", ["vbi/SpeedControl-v1", "vbi/Braking-v0"])
def test_cleanrl_style_ppo_on_the_native_vector_env(env_id, capsys):
    pytest.importorskip("torch")
    example = _load("ppo_native_vector")
    argv = ["--env-id", env_id, "--total-timesteps", "256", "--num-envs", "4"]
    argv += ["--num-steps", "32", "--update-epochs", "2", "--seed", "0", "--config", TINY]
    returns = example.main(argv)
    _check_returns(returns, capsys.readouterr().out, num_envs=4)


def test_sb3_ppo_through_the_adapter(capsys):
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    example = _load("ppo_sb3")
    argv = ["--env-id", "vbi/SpeedControl-v1", "--total-timesteps", "256", "--num-envs", "4"]
    argv += ["--n-steps", "32", "--batch-size", "64", "--seed", "0", "--config", TINY]
    returns = example.main(argv)
    _check_returns(returns, capsys.readouterr().out, num_envs=4)


# ---------------------------------------------------------------------------------------------
# examples/own_bridge.py and examples/three_span_study.toml (docs/engineering.md)
# ---------------------------------------------------------------------------------------------

#: two crossings: one profile pair at ISO class A, 10 m/s
SMALL = ["--profiles", "2", "--level", "A", "--speed", "10"]
TOML = EXAMPLES / "three_span_study.toml"


def test_section_properties_against_integration_in_strips():
    """Area, centroid and I of the drawn deck against a midpoint sum over 1e-5 m strips.

    The strip sum misses each strip's own b dy³/12: a relative error of about
    A dy² / (12 I) = 5e-11 here; tolerance 1e-9.
    """
    np = pytest.importorskip("numpy")
    example = _load("own_bridge")
    rects = example.DECK_RECTANGLES
    area, second_moment, centroid = example.section_properties(rects)
    top = max(y + h for _, h, y in rects)
    dy = 1e-5
    y = (np.arange(round(top / dy)) + 0.5) * dy
    width = sum(np.where((y > y0) & (y < y0 + h), b, 0.0) for b, h, y0 in rects)
    a_strips = width.sum() * dy
    c_strips = (width * y).sum() * dy / a_strips
    i_strips = (width * (y - c_strips) ** 2).sum() * dy
    assert area == pytest.approx(a_strips, rel=1e-9)
    assert centroid == pytest.approx(c_strips, rel=1e-9)
    assert second_moment == pytest.approx(i_strips, rel=1e-9)
    # one rectangle: b h³ / 12 about its mid-height
    assert example.section_properties([(0.6, 1.3, 0.2)]) == pytest.approx(
        (0.78, 0.6 * 1.3**3 / 12, 0.85), rel=1e-14
    )


def test_the_toml_file_is_the_script_study():
    """Every number of the TOML file is what own_bridge.py derives (the same study hash)."""
    pytest.importorskip("pandas")
    from vbi_env.study import load_config

    example = _load("own_bridge")
    assert load_config(TOML).hash == example.study_config().hash
    assert load_config(TOML).hash != example.study_config(damping_modes=(1, 3)).hash


def test_the_independent_axle_truck_keeps_the_library_axle_loads():
    """Body masses rounded to 0.1 kg: each static axle load within 0.05 kg x g of the library's."""
    np = pytest.importorskip("numpy")
    import vbi_env
    from vbi_env.core.constants import GRAVITY

    example = _load("own_bridge")
    truck = example.independent_axle_truck()
    mine = vbi_env.build_vehicle(truck).static_axle_loads
    library = vbi_env.build_vehicle(example.LIBRARY_TRUCK).static_axle_loads
    assert len(truck["axles"]) == 5
    np.testing.assert_allclose(mine, library, rtol=0, atol=0.05 * GRAVITY * (1 + 1e-9))
    assert mine.sum() / GRAVITY == pytest.approx(40000.0, abs=5 * 0.05)


def _table_rows(report: str, heading: str) -> list[list[str]]:
    lines = report.split(heading, 1)[1].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_the_study_runs_from_the_toml_and_the_script(tmp_path):
    """Both forms of the study run (two crossings) and agree; the report's damping table.

    The sections of a continuous three-span deck: the three midspans and, beside each
    interior support, 2 % of a span (0.4 m) into each span. The report's modal damping
    ratios against Rayleigh's formula, zeta(w) = zeta0 (wi wj / w + w) / (wi + wj).
    """
    pd = pytest.importorskip("pandas")
    np = pytest.importorskip("numpy")
    import vbi_env
    from vbi_env.study.cli import main as vbi_study

    example = _load("own_bridge")
    out = tmp_path / "toml"
    argv = ["--config", str(TOML), *SMALL, "--out", str(out), "--no-figures", "--no-progress"]
    assert vbi_study(argv) == 0
    summary = pd.read_csv(out / "summary.csv")
    sections = {"midspan-1": 10.0, "midspan-2": 30.0, "midspan-3": 50.0}
    beside = {"support-2-left": 19.6, "support-2-right": 20.4}
    beside |= {"support-3-left": 39.6, "support-3-right": 40.4}
    expected = {("deflection", k): x for k, x in sections.items()}
    expected |= {("moment", k): x for k, x in (sections | beside).items()}
    got = {(r.response, r.point): r.x for r in summary.itertuples()}
    assert got.keys() == expected.keys()
    assert all(got[k] == pytest.approx(x, abs=1e-9) for k, x in expected.items())
    assert (summary.n == 2).all() and np.isfinite(summary["mean"]).all()
    assert (summary["mean"] > 0.9).all() and (summary["mean"] < 1.5).all()

    result = example.main([*SMALL, "--no-figures", "--out", str(tmp_path / "script")])
    np.testing.assert_allclose(result.summary["mean"], summary["mean"], rtol=1e-12)

    # vbi_env.simulate crosses the same roads as the study: the independent-axle truck's 1+IM
    # equal to rounding (1.4e-9 measured at 50 crossings; tolerance 1e-8)
    vehicles = example.compare_vehicle_models(profiles=2, level="A", speed=10.0)
    both = vehicles.merge(summary, on=["response", "point"])
    assert len(both) == len(summary) == 10
    np.testing.assert_allclose(both.mean_independent, both["mean"], rtol=0, atol=1e-8)
    assert (both.mean_rigid != both.mean_independent).all()

    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## 1+IM at the primary monitored point (midspan of span 1)\n" in report
    rows = _table_rows(report, "## Damping and the moments' impact factors")
    bridge = vbi_env.build_bridge(example.bridge_config())
    f = bridge.natural_frequencies(len(rows))
    for modes, column in (((1, 2), 2), ((1, 3), 3)):
        fi, fj = f[modes[0] - 1], f[modes[1] - 1]
        zeta = 0.027 * (fi * fj / f + f) / (fi + fj)
        shown = np.array([float(r[column]) for r in rows])
        np.testing.assert_allclose(shown, zeta, rtol=0, atol=0.5e-4 * (1 + 1e-6))
    np.testing.assert_allclose([float(r[1]) for r in rows], f, rtol=0, atol=0.005 + 1e-9)


def test_compare_damping_changes_only_with_the_anchor_modes():
    """The same anchoring twice changes nothing; modes 1 and 4 move every moment's 1+IM."""
    pytest.importorskip("pandas")
    example = _load("own_bridge")
    config = example.study_config(profiles=2, levels=["A"], speeds=[10.0])
    same = example.compare_damping(config, (1, 2))
    assert len(same) == 10
    assert (same.mean_diff == 0).all() and (same.p95_diff == 0).all()
    other = example.compare_damping(config, (1, 4))
    moments = other[other.response == "moment"]
    assert len(moments) == 7 and (moments.mean_diff.abs() > 1e-6).all()
    assert (other.mean_diff_ci >= 0).all()


def test_the_tutorial_quotes_the_reports_damping_sensitivity():
    """docs/engineering.md's table of the paper's bridge is the report's (one measurement)."""
    pytest.importorskip("pandas")
    from vbi_env.study.report import DAMPING_SENSITIVITY, DAMPING_SENSITIVITY_COMMAND

    doc = (EXAMPLES.parent / "docs" / "engineering.md").read_text(encoding="utf-8")
    assert " ".join(DAMPING_SENSITIVITY_COMMAND.split()) in " ".join(
        doc.replace("\\\n", "").split()
    )
    rows = _table_rows(doc, "**The paper's bridge**")
    assert len(rows) == len(DAMPING_SENSITIVITY)
    for row, (what, cells) in zip(rows, DAMPING_SENSITIVITY, strict=True):
        assert row[0] == what
        assert row[1:] == [f"{m:+.3f} ({p:+.3f})" for m, p in cells]
