"""The drive-by data set (docs/study.md, "Drive-by data set"): the quick preset end to end.

Every chunk file against the documented schema (keys, shapes, dtypes, units; the docs table
parsed), the labels against the planned cells, the records against a direct
``vbi_env.simulate`` call of the same crossings, the damage scenarios' FE frequencies against
``vbi_env.build_bridge(...)`` of a damaged bridge written out here, resume after a deleted
chunk and after an interruption, the baseline estimator on synthetic signals and on the quick
data, and bad options refused before anything runs.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from study_support import REPO

import vbi_env
from vbi_env.config.declare import keys_of
from vbi_env.core.reproducibility import assert_reproducible
from vbi_env.errors import ConfigError
from vbi_env.study import (
    DRIVEBY_SCHEMA,
    DrivebyConfig,
    driveby_preset,
    driveby_runner,
    estimate_frequency,
    load_chunk,
    load_driveby,
    run_driveby,
)
from vbi_env.study.cli import main
from vbi_env.study.driveby_chunks import plan_driveby_chunks
from vbi_env.study.store import StudyError

SPAN1 = (0.0, 22.35)  # the paper's bridge: span 1 (m), docs/model.md §1
DEFAULT_DT = 1e-3
FILES = ("driveby.json", "labels.csv", "scenarios.csv", "baseline.csv", "fig_driveby_f1.png")
#: a tiny data set for the checks that run their own: the cart on the 22.35 m span
TINY = {
    "name": "test-tiny",
    "bridge": "simply-supported",
    "severities": [0.0, 0.3],
    "damage_locations": [0.5],
    "vehicles": ["cart"],
    "levels": ["smooth", "B"],
    "speeds": [10.0],
    "profiles": 3,
}


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    """``vbi-study --preset driveby --quick --out DIR`` (the CLI, as documented)."""
    out = tmp_path_factory.mktemp("driveby") / "quick"
    assert main(["--preset", "driveby", "--quick", "--out", str(out), "--no-progress"]) == 0
    return out


def _arrays(out: Path) -> dict[str, dict]:
    return {p.name: load_chunk(p) for p in sorted((out / "chunks").glob("chunk-*.npz"))}


def _docs_schema() -> dict[str, tuple[str, str, str]]:
    """The schema table of docs/study.md: key -> (shape, dtype, unit)."""
    text = (REPO / "docs" / "study.md").read_text(encoding="utf-8")
    section = text[text.index("## Drive-by data set") :]
    table = section[section.index("| key | shape | dtype | unit |") :]
    rows = {}
    for line in table.splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0].strip("`")] = (cells[1].strip("`"), cells[2].strip("`"), cells[3])
    return rows


# ---------------------------------------------------------------- schema
def test_quick_preset_writes_the_documented_files_and_schema(quick):
    cfg = driveby_preset("driveby-quick")
    for name in FILES:
        assert (quick / name).is_file(), name
    chunks = _arrays(quick)
    assert len(chunks) == len(plan_driveby_chunks(cfg)) == 24
    docs = _docs_schema()
    assert set(docs) == {f.name for f in DRIVEBY_SCHEMA}  # the docs list every key, only those
    for f in DRIVEBY_SCHEMA:
        shape = "(" + ", ".join(f.shape) + ("," if len(f.shape) == 1 else "") + ")"
        assert docs[f.name] == (shape, f.dtype, "–" if f.unit == "-" else f.unit), f.name
    units = {f.name: f.unit for f in DRIVEBY_SCHEMA}
    for name, a in chunks.items():
        assert set(a) == set(units), name
        assert a["meta"]["units"] == units and a["meta"]["hash"] == cfg.hash
        dims: dict[str, int] = {}
        for f in DRIVEBY_SCHEMA:
            if f.name == "meta":
                continue
            v = a[f.name]
            kind = {"float64": np.float64, "int64": np.int64}.get(f.dtype)
            assert v.dtype == kind if kind else v.dtype.kind == "U", (name, f.name, v.dtype)
            assert v.ndim == len(f.shape), (name, f.name)
            for d, size in zip(f.shape, v.shape, strict=True):
                assert dims.setdefault(d, size) == size, (name, f.name, d)
        # the sampling: 100 Hz (record_interval 10 at dt = 1 ms), steps 0, 10, 20, ...
        assert a["sampling_rate"] == 100.0
        np.testing.assert_allclose(
            a["time"], np.arange(dims["N_r"]) * 10 * DEFAULT_DT, rtol=0, atol=1e-12
        )
        # constant speed from the deck entrance: x = v t
        np.testing.assert_allclose(a["position"], a["speed"][0] * a["time"], rtol=1e-12, atol=1e-9)
        assert a["position"][-1] >= 46.1  # the last axle leaves the 46.1 m deck
        assert dims["n_f"] == cfg.frequencies
        assert list(a["dof_units"]) == ["m/s^2"] * dims["n_v"]  # no pitch DOF in these vehicles
    truck = next(a for a in chunks.values() if a["vehicle"][0] == "foton-dumper")
    assert list(truck["dof_names"]) == ["body0", "axle0", "body1", "axle1", "body2", "axle2"]
    np.testing.assert_array_equal(truck["contact_dofs"], [1, 3, 5])
    np.testing.assert_array_equal(truck["axle_offsets"], [0.0, 3.8, 5.15])
    cart = next(a for a in chunks.values() if a["vehicle"][0] == "cart")
    assert list(cart["dof_names"]) == ["body0", "axle0"]
    np.testing.assert_allclose(cart["static_axle_loads"], [1100.0 * 9.81], rtol=1e-3)


def test_labels_match_the_configs_and_records_equal_simulate(quick):
    cfg = driveby_preset("driveby-quick")
    data = load_driveby(quick)
    assert data.config.hash == cfg.hash and len(data) == 24
    for chunk, a in zip(data.chunks, data, strict=True):
        c, s = chunk.cell, chunk.cell.scenario
        np.testing.assert_array_equal(a["seed"], chunk.seeds)
        # a smooth road without noise is deterministic: its cells hold one crossing
        assert len(chunk.seeds) == (1 if c.gd == 0.0 else cfg.profiles)
        assert set(a["vehicle"]) == {c.vehicle} and set(a["speed"]) == {c.speed}
        assert set(a["road_class"]) == {"smooth" if c.gd == 0 else "A"}
        assert set(a["gd"]) == {c.gd} and set(a["scenario"]) == {s.index}
        assert set(a["severity"]) == {s.severity}
        if s.severity == 0.0:
            assert np.isnan(a["damage_fraction"]).all() and np.isnan(a["damage_position"]).all()
            assert set(a["damage_length"]) == {0.0}
        else:
            assert set(a["damage_fraction"]) == {s.fraction}
            assert set(a["damage_position"]) == {SPAN1[0] + s.fraction * (SPAN1[1] - SPAN1[0])}
            assert set(a["damage_length"]) == {2.0}
    labels = data.labels()
    assert labels["seed"].size == cfg.n_crossings == 36
    assert (quick / "labels.csv").read_text().count("\n") == 36 + 1
    # the records are the crossings the labels name: a direct simulate call, bit for bit
    for index in (0, 23):
        chunk, a = data.chunks[index], data.chunk(index)
        s = chunk.cell.scenario
        bridge = {"preset": "nguyen-tri-phuong"}
        if s.severity:
            bridge["damage"] = [
                {"position": s.position, "length": 2.0, "stiffness_reduction": s.severity}
            ]
        vehicle = cfg.vehicle_table(chunk.cell.vehicle)
        r = vbi_env.simulate(
            bridge=bridge,
            vehicle=vehicle,
            road={"gd": chunk.cell.gd},
            speed=chunk.cell.speed,
            seeds=list(chunk.seeds),
            record=("vehicle_acceleration", "contact_response"),
            record_interval=10,
            backend="numpy",
        )
        for key in ("vehicle_acceleration", "contact_deflection", "road_elevation", "daf"):
            np.testing.assert_array_equal(a[key], getattr(r, key), err_msg=key)


def test_scenario_frequencies_are_those_of_the_damaged_bridge(quick):
    """Each scenario's stored frequencies equal build_bridge(...).natural_frequencies() of the
    paper's bridge with that zone, written out here; the damage lowers f1, more at midspan."""
    seen = {}
    for a in _arrays(quick).values():
        r, frac = float(a["severity"][0]), float(a["damage_fraction"][0])
        bridge: dict = {"preset": "nguyen-tri-phuong"}
        if r > 0:
            x = frac * 22.35
            bridge["damage"] = [{"position": x, "length": 2.0, "stiffness_reduction": r}]
        expected = vbi_env.build_bridge(bridge).natural_frequencies(6)
        for row in a["bridge_frequencies"]:
            np.testing.assert_array_equal(row, expected)
        seen[(r, frac if r > 0 else None)] = expected[0]
    f_und, f_q, f_m = seen[(0.0, None)], seen[(0.3, 0.25)], seen[(0.3, 0.5)]
    assert f_m < f_q < f_und
    assert f_und == pytest.approx(4.4109, abs=1e-4)  # docs/study.md, the paper's bridge f1
    rows = (quick / "scenarios.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 and rows[0].startswith("scenario,label,severity")


# ---------------------------------------------------------------- resume
def test_resume_recomputes_only_a_deleted_chunk(quick, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(quick, out)
    before = _arrays(out)
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "chunks").glob("*.npz")}
    victim = "chunk-00007.npz"
    (out / "chunks" / victim).unlink()
    result = run_driveby(None, out=out, resume=True, progress=False, figures=False)
    assert result.computed == [7] and len(result.reused) == 23
    after = _arrays(out)
    assert set(after) == set(before)
    for name, a in after.items():
        if name != victim:  # not rewritten at all
            assert (out / "chunks" / name).stat().st_mtime_ns == stamps[name], name
        for key in a:
            if key != "meta":
                np.testing.assert_array_equal(a[key], before[name][key], err_msg=f"{name} {key}")
    assert (out / "baseline.csv").read_bytes() == (quick / "baseline.csv").read_bytes()
    assert (out / "labels.csv").read_bytes() == (quick / "labels.csv").read_bytes()


def test_an_interrupted_run_resumes_to_the_same_data(tmp_path, monkeypatch):
    cfg = DrivebyConfig.from_dict(TINY)
    full = run_driveby(cfg, out=tmp_path / "full", progress=False, figures=False)
    calls = {"n": 0}
    real = driveby_runner.compute_driveby_chunk

    def dies_at_the_third(spec):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(spec)

    monkeypatch.setattr(driveby_runner, "compute_driveby_chunk", dies_at_the_third)
    with pytest.raises(KeyboardInterrupt):
        run_driveby(cfg, out=tmp_path / "cut", progress=False, figures=False)
    assert len(list((tmp_path / "cut" / "chunks").glob("*.npz"))) == 2  # nothing torn
    assert not list((tmp_path / "cut" / "chunks").glob(".*.tmp"))
    monkeypatch.setattr(driveby_runner, "compute_driveby_chunk", real)
    resumed = run_driveby(cfg, out=tmp_path / "cut", resume=True, progress=False, figures=False)
    assert resumed.reused == [0, 1] and resumed.computed == [2, 3]
    a, b = _arrays(tmp_path / "full"), _arrays(tmp_path / "cut")
    assert set(a) == set(b) and len(a) == len(full.computed) == 4
    for name in a:
        for key in a[name]:
            if key != "meta":
                np.testing.assert_array_equal(a[name][key], b[name][key])
    for name in ("labels.csv", "baseline.csv", "scenarios.csv"):
        assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "cut" / name).read_bytes()


def test_a_folder_of_something_else_is_refused(quick, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(quick, out, ignore=shutil.ignore_patterns("*.npz"))
    other = driveby_preset("driveby-quick").replace(seed=1)
    with pytest.raises(StudyError, match="different drive-by data set"):
        run_driveby(other, out=out, progress=False)
    assert main(["--preset", "paper-table3", "--quick", "--out", str(out)]) == 2
    assert not (out / "study.json").exists()
    study = tmp_path / "study"
    study.mkdir()
    (study / "study.json").write_text("{}")
    with pytest.raises(StudyError, match="impact-factor study"):
        run_driveby(TINY, out=study, progress=False)


# ---------------------------------------------------------------- the baseline estimator
def test_estimator_recovers_a_sinusoid_in_noise():
    """4.37 Hz at 100 Hz for 10 s (resolution 0.1 Hz): with noise of 2x its amplitude the peak
    is within the resolution in every one of 20 realisations; at 0.3x (single realisations
    fail) the mean PSD of the 20 finds it; Welch segments of 250 samples widen the
    resolution to 0.4 Hz."""
    fs, f0, n = 100.0, 4.37, 1000
    t = np.arange(n) / fs
    rng = np.random.default_rng(7)
    band = (3.0, 6.0)
    loud = np.sin(2 * np.pi * f0 * t + rng.uniform(0, 2 * np.pi, (20, 1)))
    noisy = loud + 2.0 * rng.standard_normal((20, n))
    for x in noisy:
        est = estimate_frequency(x, fs, band)
        assert est.resolution == pytest.approx(0.1)
        assert abs(est.frequency - f0) < est.resolution
    faint = 0.3 * loud + rng.standard_normal((20, n))
    singles = estimate_frequency(faint, fs, band).singles
    assert np.mean(np.abs(singles - f0) < 0.1) < 1.0  # some single realisations miss it
    mean = estimate_frequency(faint, fs, band)
    assert abs(mean.frequency - f0) < mean.resolution
    seg = estimate_frequency(noisy, fs, band, nperseg=250)
    assert seg.resolution == pytest.approx(0.4) and abs(seg.frequency - f0) < seg.resolution
    # the band excludes a stronger line outside it
    two = np.sin(2 * np.pi * 2.0 * t) * 10 + np.sin(2 * np.pi * f0 * t)
    assert abs(estimate_frequency(two, fs, band).frequency - f0) < 0.1


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fs": 0.0}, r"fs = 0.0 is not allowed"),
        ({"band": (3.0, 60.0)}, r"band\[1\] = 60.0 is not allowed"),
        ({"band": (6.0, 3.0)}, r"band = \[6.0, 3.0\] is not allowed: must have low < high"),
        ({"band": 5.0}, r"band = 5.0 is not allowed"),
        ({"nperseg": 2000}, r"nperseg = 2000 is not allowed"),
        ({"signal": np.ones(5)}, r"signal = .* at least 8 samples"),
        ({"signal": np.full(100, np.nan)}, r"must be finite"),
    ],
)
def test_estimator_refuses_bad_input(kwargs, match):
    args = {"signal": np.sin(np.arange(1000) * 0.3), "fs": 100.0, "band": (3.0, 6.0), **kwargs}
    with pytest.raises(ConfigError, match=match):
        estimate_frequency(args.pop("signal"), args.pop("fs"), args.pop("band"), **args)


def test_baseline_on_the_quick_data(quick):
    """The light cart on the smooth road finds f1 within the resolution (body channel, every
    scenario and speed); the 25 t truck does not (its own modes and the coupled system's
    frequency mask the bridge's: docs/study.md)."""
    rows = list(_csv(quick / "baseline.csv"))
    body = [r for r in rows if r["channel"] == "body" and r["road_class"] == "smooth"]
    cart = [r for r in body if r["vehicle"] == "cart"]
    truck = [r for r in body if r["vehicle"] == "foton-dumper"]
    assert len(cart) == len(truck) == 3 * 2  # scenarios x speeds
    for r in cart:
        assert abs(float(r["f_est"]) - float(r["f1_fe"])) <= float(r["resolution"]), r
        assert r["within"] == "True"
    assert all(abs(float(r["error"])) > float(r["resolution"]) for r in truck)
    # the shifts are against the undamaged scenario of the same cell
    for r in rows:
        if r["severity"] == "0.0":
            assert float(r["fe_shift"]) == 0.0 and float(r["est_shift"]) == 0.0


def _csv(path: Path):
    lines = path.read_text().splitlines()
    head = lines[0].split(",")
    for line in lines[1:]:
        yield dict(zip(head, line.split(","), strict=True))


# ---------------------------------------------------------------- noise, Dask
def test_sensor_noise_makes_smooth_cells_random_and_leaves_the_physics(tmp_path):
    sigma = 0.01
    clean = run_driveby(TINY, progress=False)
    noisy = run_driveby({**TINY, "sensor_noise": {"vehicle_acceleration": sigma}}, progress=False)
    assert [len(c["seed"]) for c in clean.chunks.values()] == [1, 3, 1, 3]
    assert [len(c["seed"]) for c in noisy.chunks.values()] == [3, 3, 3, 3]
    diff = noisy.chunks[1]["vehicle_acceleration"] - clean.chunks[1]["vehicle_acceleration"]
    assert np.std(diff) == pytest.approx(sigma, rel=0.05)
    np.testing.assert_array_equal(
        noisy.chunks[1]["contact_deflection"], clean.chunks[1]["contact_deflection"]
    )
    smooth = noisy.chunks[0]["vehicle_acceleration"]  # one road, three noise streams
    assert not np.array_equal(smooth[0], smooth[1])


def test_dask_workers_compute_the_same_chunks(tmp_path):
    pytest.importorskip("distributed")
    local = run_driveby(TINY, out=tmp_path / "local", progress=False, figures=False)
    dask = run_driveby(TINY, out=tmp_path / "dask", workers=1, progress=False, figures=False)
    assert sorted(dask.computed) == sorted(local.computed)
    a, b = _arrays(tmp_path / "local"), _arrays(tmp_path / "dask")
    for name in a:
        for key in ("vehicle_acceleration", "contact_deflection", "bridge_frequencies"):
            assert_reproducible(b[name][key], a[name][key], err_msg=f"{name} {key}")


# ---------------------------------------------------------------- bad options
@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"severites": [0.1]}, r"severites.*did you mean 'severities'"),
        ({"severities": [0.0, 1.0]}, r"driveby.severities\[1\] = 1.0 is not allowed: must be"),
        ({"severities": [0.1, 0.1]}, r"must not repeat a severity"),
        ({"damage_locations": [0.0]}, r"driveby.damage_locations\[0\] = 0.0 is not allowed"),
        ({"damage_locations": [0.02]}, r"damage_locations\[0\] = 0.02 .* must lie inside span 1"),
        (
            {"damage_span": 3},
            r"driveby.damage_span = 3 is not allowed: must be a span of the bridge, 1 \.\.\. 1",
        ),
        ({"damage_length": 0.0}, r"driveby.damage_length = 0.0 is not allowed"),
        ({"vehicles": ["cartt"]}, r"vehicles\[0\] = 'cartt' .*did you mean 'cart'"),
        ({"vehicles": [{"vehicles": ["foton-dumper"] * 2}]}, r"a platoon or a table is not"),
        ({"speeds": [0.0]}, r"driveby.speeds\[0\] = 0.0 is not allowed"),
        ({"levels": ["Z"]}, r"driveby.levels\[0\] = 'Z' is not allowed"),
        ({"record_interval": 0}, r"driveby.record_interval = 0 is not allowed"),
        (
            {"sensor_noise": {"vehicle_acceleration": -1.0}},
            r"sensor_noise\['vehicle_acceleration'\] = -1.0",
        ),
        ({"sensor_noise": {"vehicle_acceleration": [0.1, 0.2]}}, r"must be one number"),
        ({"sensor_noise": {"body": 0.1}}, r"body"),
        (
            {
                "bridge": {
                    "preset": "simply-supported",
                    "damage": [{"position": 5.0, "length": 1.0, "stiffness_reduction": 0.2}],
                }
            },
            r"driveby.bridge.damage .* must be empty",
        ),
        ({"bridge": "nguyen"}, r"unknown bridge preset"),
        ({"frequencies": 1000}, r"driveby.frequencies = 1000 is not allowed"),
        ({"dt": 0.5}, r"dt"),
        ({"preset": "drivebyy"}, r"unknown drive-by preset \(did you mean 'driveby'\?\)"),
    ],
)
def test_bad_options_are_refused_before_anything_runs(change, match, monkeypatch):
    def must_not_run(spec):  # pragma: no cover - reached only on a failure
        raise AssertionError("a crossing ran before the config was checked")

    monkeypatch.setattr(driveby_runner, "compute_driveby_chunk", must_not_run)
    with pytest.raises(ConfigError, match=match):
        run_driveby({**TINY, **change}, progress=False)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--preset", "driveby", "--response", "all"], r"--response = \['all'\] is not allowed"),
        (["--preset", "driveby", "--convention", "iso"], r"--convention"),
        (["--preset", "driveby-quick", "--field-speeds"], r"--field-speeds"),
        (["--preset", "driveby", "--speed", "-1"], r"driveby.speeds\[0\] = -1.0"),
        (["--preset", "driveby", "--level", "Q"], r"driveby.levels\[0\] = 'Q'"),
        (["--preset", "driveby", "--sensor-noise", "loud"], r"--sensor-noise = 'loud'"),
        (["--preset", "driveby", "--record-interval", "0"], r"--record-interval = 0"),
        (["--preset", "driveby", "--profiles", "0"], r"--profiles = 0"),
        (["--preset", "paper-table3", "--sensor-noise", "0.1"], r"only a drive-by preset"),
        (["--preset", "drivebyy"], r"did you mean 'driveby'"),
        (["--preset", "driveby", "--resume"], r"--resume needs --out"),
    ],
)
def test_cli_refuses_bad_driveby_options(argv, match, tmp_path, capsys):
    out = tmp_path / "never"
    assert main([*argv, "--out", str(out)] if "--resume" not in argv else argv) == 2
    assert re.search(match, capsys.readouterr().err), argv
    assert not out.exists()


def test_cli_flags_compose_over_the_preset():
    from vbi_env.study.cli import build_parser, driveby_config_from_args

    args = build_parser().parse_args(
        [
            "--preset",
            "driveby",
            "--quick",
            "--speed",
            "36 km/h",
            "--level",
            "smooth",
            "--level",
            "64e-6",
            "--profiles",
            "3",
            "--sensor-noise",
            "0.002",
            "--record-interval",
            "5",
        ]
    )
    cfg = driveby_config_from_args(args)
    assert cfg.name == "driveby-quick" and cfg.speeds == (10.0,) and cfg.levels == (0.0, 64e-6)
    assert cfg.profiles == 3 and cfg.sensor_noise == {"vehicle_acceleration": 0.002}
    assert cfg.sampling_rate == pytest.approx(200.0)
    assert cfg.n_crossings == 3 * 2 * 2 * 3  # noise: the smooth cells get every seed too


def test_every_config_key_is_documented():
    text = (REPO / "docs" / "study.md").read_text(encoding="utf-8")
    section = text[text.index("## Drive-by data set") :]
    for key in keys_of(DrivebyConfig):
        assert f"| `{key}` |" in section, key
    presets = json.loads(json.dumps(list(vbi_env.study.DRIVEBY_PRESETS)))
    for name in presets:
        assert f"`{name}`" in section, name
    assert not math.isnan(driveby_preset("driveby-span").scenarios[1].position)


def test_baseline_tracks_the_damage_on_the_simply_supported_span():
    """On one span (f1 isolated: f2 = 4 f1) the cart on the smooth road finds f1 to 0.02 Hz at
    10 m/s (resolution 0.45 Hz) and the 30 % midspan zone's shift (-0.158 Hz) to 0.02 Hz; on
    the class B road its body is shaken by the road (the peak is elsewhere) while the
    contact-point channel still finds f1 within the resolution."""
    rows = run_driveby(TINY, progress=False).baseline
    pick = {(r["channel"], r["road_class"], r["severity"]): r for r in rows}
    for severity in (0.0, 0.3):
        r = pick[("body", "smooth", severity)]
        assert abs(r["error"]) < 0.02 < r["resolution"]
        assert abs(pick[("contact", "B", severity)]["error"]) < r["resolution"]
        assert not pick[("body", "B", severity)]["within"]  # no peak, or one elsewhere
    damaged = pick[("body", "smooth", 0.3)]
    assert damaged["fe_shift"] == pytest.approx(-0.158, abs=1e-3)
    assert abs(damaged["est_shift"] - damaged["fe_shift"]) < 0.02
