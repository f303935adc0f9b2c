"""Traffic in the study: ``study.traffic``, ``study.meeting`` and the ``meeting`` presets.

A traffic study runs each crossing through ``vbi_env.simulate(traffic=[...])``; a meeting study
runs each case (each vehicle alone, the two meeting at each point) at each speed as a traffic
study of its own and sets them side by side (docs/study.md, "Traffic: vehicles meeting on the
deck").
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import vbi_env
from vbi_env.config import ConfigError
from vbi_env.study import chunks, replay, run_study
from vbi_env.study import runner as study_runner
from vbi_env.study.cli import main
from vbi_env.study.config import StudyConfig, preset
from vbi_env.study.presets import MEETING_POINTS, MEETING_SPEEDS
from vbi_env.study.traffic_config import meeting_start

ENV = {"bridge": "simply-supported", "road": {"harmonics": 64}, "dt": 0.002}
SMALL = {"levels": [256e-6], "speeds": [10.0], "profiles": 2, "seed": 4, "chunk_size": 1}
MEETING = {"points": ["midspan-1", 15.0]}
TRUCK = {"vehicle": "foton-dumper", "position": -5.0, "speed": 10.0}


def _meeting(**study):
    return {"study": {**SMALL, "meeting": MEETING, **study}, "env": {**ENV, "approach_length": 5.0}}


def _read(out, names=("meeting.csv", "report.md")):
    files = sorted(p for p in out.rglob("*") if p.suffix == ".csv") + [out / n for n in names]
    return {str(p.relative_to(out)): p.read_bytes() for p in files}


def test_the_meeting_presets_grid():
    cfg = preset("meeting")
    assert cfg.meeting["points"] == list(MEETING_POINTS) and cfg.speeds == MEETING_SPEEDS
    slow = StudyConfig.from_dict(
        {
            "study": {**cfg.study_dict(), "meeting": {**cfg.meeting, "speed_ratio": 0.5}},
            "env": cfg.env,
        }
    )  # vehicle 2 at half the speed
    case, sub = slow.traffic_studies()[1]
    assert case.case == "alone-2" and sub.speeds == (10.0,) and sub.traffic[0]["speed"] == -5.0
    cases = cfg.traffic_studies()
    assert len(cases) == 5 * 3 and cfg.n_crossings == 15 * 2 * 100
    assert [c.label for c, _ in cases[:5]] == [
        "alone-1-10mps",
        "alone-2-10mps",
        "meet-midspan-1-10mps",
        "meet-link-1-middle-10mps",
        "meet-midspan-2-10mps",
    ]
    for case, sub in cases:
        assert sub.speeds == (case.speed,) and len(sub.traffic) == case.vehicles
        assert sub.meeting is None and "approach_length" not in sub.env
    quick = cfg.quick()
    assert quick.hash == preset("meeting-quick").hash and quick.profiles == 10
    again = StudyConfig.from_dict(cfg.to_dict())
    assert again == cfg and again.hash == cfg.hash


def test_a_study_without_traffic_keeps_its_layout_and_hash():
    cfg = preset("paper-table3")
    assert not {"traffic", "meeting"} & set(cfg.to_dict()["study"])
    assert not {"traffic", "meeting"} & set(cfg.fingerprint()["study"])
    assert cfg.traffic_studies() == []


def test_a_one_vehicle_traffic_study_is_the_ordinary_studys_cell():
    """The same crossings bit for bit: the one-vehicle traffic is the one-vehicle crossing."""
    study = {**SMALL, "levels": [0.0, 256e-6], "profiles": 3, "chunk_size": None}
    plain = run_study(
        {"study": study, "env": {**ENV, "approach_length": 5.0}}, progress=False, figures=False
    )
    traffic = run_study(
        {"study": {**study, "traffic": [TRUCK]}, "env": ENV}, progress=False, figures=False
    )
    assert traffic.config.speeds == (10.0,)
    cols = ["seed", "daf", "max_dynamic_deflection", "max_static_deflection"]
    cols += ["min_contact_force", "lift_off"]
    pd.testing.assert_frame_equal(traffic.runs[cols], plain.runs[cols])
    assert traffic.runs.max_body_acceleration.isna().all()  # simulate keeps no running max
    # each row is simulate(traffic=...) with its seed; replaying its chunk gives it bit for bit
    kw = traffic.config.core_kwargs("iso", 256e-6, 10.0)
    assert kw["traffic"] == [{**TRUCK, "acceleration": 0.0}] and "vehicle" not in kw
    rows = traffic.runs[traffic.runs.level == 1]
    sim = vbi_env.simulate(**kw, seeds=list(rows.seed), record=())
    np.testing.assert_array_equal(rows.daf, sim.daf)
    row = traffic.runs.iloc[4].to_dict()
    assert replay(traffic.config, row)["daf"] == row["daf"]
    assert replay(traffic.config, row, exact=False)["daf"] == pytest.approx(row["daf"], rel=1e-12)


@pytest.mark.parametrize("point", ["midspan-1", "link-1-middle", 30.0])
@pytest.mark.parametrize(("speed", "ratio", "a"), [(10.0, 1.0, 100.0), (20.0, 0.6, 7.5)])
def test_a_meeting_meets_where_it_is_asked(point, speed, ratio, a):
    """The front axles at t_m, from the kinematics and from the recorded positions."""
    cfg = StudyConfig.from_dict(
        {
            "study": {
                "levels": [0.0],
                "speeds": [speed],
                "profiles": 1,
                "meeting": {"points": [point], "speed_ratio": ratio, "alone": False},
            },
            "env": {"approach_length": a},
        }
    )
    ((case, sub),) = cfg.traffic_studies()
    x_m = {"midspan-1": 11.175, "link-1-middle": 23.05}.get(point, point)
    assert case.x_m == pytest.approx(x_m, abs=1e-12)
    one, two = case.traffic
    length = 46.1
    assert one["speed"] == speed and two["speed"] == -ratio * speed
    # the kinematics: each front axle at x_m at t_m; each at least a before its entrance
    assert one["position"] + speed * case.t_m == pytest.approx(x_m, abs=1e-9)
    assert two["position"] - ratio * speed * case.t_m == pytest.approx(x_m, abs=1e-9)
    assert min(-one["position"], two["position"] - length) == pytest.approx(a, abs=1e-12)
    assert case.t_m == meeting_start(x_m, speed, ratio * speed, length, a)[0]
    # the recorded positions (each vehicle's front axle first in its own run): p = x towards
    # increasing x, p = L - x towards x = 0
    dt = 1e-3
    for entries, to_x in (((one, two), lambda p: p), ((two, one), lambda p: length - p)):
        r = vbi_env.simulate(traffic=list(entries), record=("position",), road="smooth")
        k = int(np.argmin(np.abs(r.time - case.t_m)))
        assert to_x(r.position[0, k]) == pytest.approx(x_m, abs=abs(speed) * dt)
    assert sub.hash == StudyConfig.from_dict(sub.to_dict()).hash


def test_a_meeting_study_runs_and_reports_like_a_platoon(tmp_path):
    res = run_study(_meeting(), out=tmp_path, progress=False, figures=True)
    labels = [label for label, _, _ in res.cases]
    assert labels == ["alone-1-10mps", "alone-2-10mps", "meet-midspan-1-10mps", "meet-15m-10mps"]
    assert res.computed == 8 and len(res.runs) == 8
    for label, case, sub in res.cases:
        assert (tmp_path / label / "runs.csv").exists() and (tmp_path / label / "study.json")
        alone = run_study(sub.config, progress=False, figures=False)  # the same study alone
        pd.testing.assert_series_equal(sub.runs.daf, alone.runs.daf)
        rows = res.runs[res.runs.study == label]
        assert (rows.case == case.case).all() and (rows.vehicles == case.vehicles).all()
    assert not (tmp_path / "study.json").exists()
    table = pd.read_csv(tmp_path / "meeting.csv")
    assert list(table.study) == labels and list(table.kind) == ["alone"] * 2 + ["meeting"] * 2
    assert table.x_m.iloc[2] == 11.175 and math.isnan(table.x_m.iloc[0])
    # a meeting at midspan: R_S is both trucks' static deflection there, twice one truck's
    meet = res.runs[res.runs.case == "meet-midspan-1"].max_static_deflection
    one = res.runs[res.runs.case == "alone-1"].max_static_deflection
    np.testing.assert_allclose(meet, 2 * one, rtol=1e-3)
    text = (tmp_path / "report.md").read_text()
    assert "[meet-midspan-1](meet-midspan-1-10mps/report.md)" in text
    rd = res.runs[res.runs.case == "meet-midspan-1"].max_dynamic_deflection.mean()
    rs1 = max(
        res.runs[res.runs.case == c].max_static_deflection.mean() for c in ("alone-1", "alone-2")
    )
    assert f"| {rd / rs1:.3f} |" in text
    row = res.summary[res.summary.study == "meet-midspan-1-10mps"].iloc[0]
    assert f"{row['mean']:.3f} [{row['mean_lo']:.3f}, {row['mean_hi']:.3f}]" in text
    assert (tmp_path / "fig_meeting.png").read_bytes()[:4] == b"\x89PNG"
    assert not (tmp_path / "meet-15m-10mps" / "fig07_deflections.png").exists()  # env vehicle


def test_an_interrupted_meeting_study_loses_nothing(tmp_path, monkeypatch):
    full = run_study(_meeting(), out=tmp_path / "full", progress=False, figures=False)
    calls = {"n": 0}
    real = study_runner.compute_chunk

    def dies_at_the_sixth(spec):
        calls["n"] += 1
        if calls["n"] == 6:
            raise KeyboardInterrupt
        return real(spec)

    monkeypatch.setattr(study_runner, "compute_chunk", dies_at_the_sixth)
    with pytest.raises(KeyboardInterrupt):
        run_study(_meeting(), out=tmp_path / "cut", progress=False, figures=False)
    assert not (tmp_path / "cut" / "meeting.csv").exists()
    monkeypatch.setattr(study_runner, "compute_chunk", real)
    resumed = run_study(
        _meeting(), out=tmp_path / "cut", resume=True, progress=False, figures=False
    )
    assert resumed.reused == 5 and resumed.computed == 3  # the five rows written are kept
    assert _read(tmp_path / "cut") == _read(tmp_path / "full")
    assert full.computed == 8
    # resuming a finished meeting study computes nothing
    again = run_study(_meeting(), out=tmp_path / "cut", resume=True, progress=False, figures=False)
    assert again.computed == 0 and again.reused == 8


def test_the_quick_preset_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "m"
    args = ["--preset", "meeting", "--quick", "--profiles", "1", "--speed", "20", "--level", "C"]
    assert main([*args, "--out", str(out), "--no-progress", "--no-figures"]) == 0
    assert "5 crossings (5 computed)" in capsys.readouterr().out
    assert {p.name for p in out.iterdir()} >= {"meeting.csv", "report.md", "meet-midspan-2-20mps"}
    assert main([*args, "--out", str(out), "--no-progress", "--no-figures", "--resume"]) == 0
    assert "5 reused" in capsys.readouterr().out


def test_chunk_specs_of_a_traffic_study_name_simulate():
    cfg = StudyConfig.from_dict({"study": {**SMALL, "traffic": [TRUCK]}, "env": ENV})
    spec = chunks.chunk_spec(cfg, chunks.plan_chunks(cfg)[0])
    assert "env_kwargs" not in spec and spec["simulate"]["traffic"][0]["position"] == -5.0


BAD = [
    ({"traffic": [{**TRUCK, "speed": 0.0}]}, {}, "config.study.traffic[0].speed = 0.0"),
    ({"traffic": ["foton-dumper"]}, {}, "config.study.traffic[0] = 'foton-dumper'"),
    ({"traffic": [{**TRUCK, "vehicle": "foton-dumpr"}]}, {}, "config.study.traffic[0].vehicle"),
    ({"traffic": [{**TRUCK, "position": 100.0}]}, {}, "traffic[0].position = 100.0"),
    ({"traffic": [{**TRUCK, "position": -20.0, "acceleration": -5.0}]}, {}, "acceleration = -5.0"),
    ({"traffic": [TRUCK], "speeds": [12.0, 15.0]}, {}, "config.study.speeds = [12.0, 15.0]"),
    ({"traffic": [TRUCK]}, {"vehicle": "two-axle-truck"}, "config.env.vehicle"),
    ({"traffic": [TRUCK]}, {"approach_length": 2.0}, "config.env.approach_length = 2.0"),
    ({"traffic": [TRUCK], "meeting": {}}, {}, "config.study.meeting"),
    ({"meeting": {}, "platoons": [{"vehicles": ["foton-dumper"]}]}, {}, "config.study.platoons"),
    ({"meeting": {}}, {"vehicle": "two-axle-truck"}, "config.env.vehicle = 'two-axle-truck'"),
    ({"meeting": "midspan"}, {}, "config.study.meeting = 'midspan'"),
    ({"meeting": {"vehicles": ["foton-dumper"]}}, {}, "config.study.meeting.vehicles"),
    ({"meeting": {"vehicles": ["foton-dumper", "x"]}}, {}, "config.study.meeting.vehicles[1]"),
    ({"meeting": {"points": ["midspan-3"]}}, {}, "config.study.meeting.points[0] = 'midspan-3'"),
    ({"meeting": {"points": [30.0]}}, {}, "config.study.meeting.points[0] = 30.0"),
    ({"meeting": {"points": [0.0]}}, {}, "config.study.meeting.points[0] = 0.0"),
    ({"meeting": {"points": [5.0, 5.0]}}, {}, "config.study.meeting.points[1] = 5.0"),
    ({"meeting": {"points": []}}, {}, "config.study.meeting.points = []"),
    ({"meeting": {"speed_ratio": 0.0}}, {}, "config.study.meeting.speed_ratio = 0.0"),
    ({"meeting": {"speed_ratio": 20.0}}, {}, "config.study.meeting.speed_ratio = 20.0"),
    ({"meeting": {"alone": "yes"}}, {}, "config.study.meeting.alone = 'yes'"),
    ({"meeting": {"point": [5.0]}}, {}, "unknown key 'point' in config.study.meeting"),
]


@pytest.mark.parametrize(("study", "env", "names"), BAD)
def test_bad_traffic_studies_are_refused_naming_the_key(study, env, names, tmp_path):
    with pytest.raises(ConfigError) as err:
        run_study({"study": {**SMALL, **study}, "env": {**ENV, **env}}, out=tmp_path / "x")
    assert names in str(err.value)
    assert not (tmp_path / "x").exists()
