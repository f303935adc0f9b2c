"""A study of a rigid-body vehicle of the library (docs/vehicles.md): ``vbi-study`` end to end.

``[env] vehicle = "two-axle-truck"`` (a rigid body on two axles, docs/model.md §6): the study's
crossings are ``vbi/Crossing-v0`` rollouts of it, on the study's numpy backend (no compiled
kernel variant for two axles is needed).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import vbi_env
from vbi_env.core import RigidBodyVehicle, build_model
from vbi_env.study.cli import main
from vbi_env.study.config import StudyConfig, load_config
from vbi_env.study.figures import _static_history

#: 2 levels x 2 profiles at 10 m/s on one 22.35 m span, a coarse road: 4 crossings.
RIGID_TOML = """
[study]
name = "test-rigid"
levels = [0.0, 512e-6]
speeds = [10.0]
profiles = 2
seed = 3
chunk_size = 2

[env]
bridge = "simply-supported"
vehicle = "two-axle-truck"

[env.road]
harmonics = 64
"""

TINY = {"levels": [512e-6], "speeds": [10.0], "profiles": 1}


def test_cli_study_of_a_rigid_vehicle_equals_simulate(tmp_path, capsys):
    toml = tmp_path / "rigid.toml"
    toml.write_text(RIGID_TOML, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["--config", str(toml), "--out", str(out), "--no-progress"]) == 0
    assert "4 crossings (4 computed)" in capsys.readouterr().out
    for name in ("runs.csv", "summary.csv", "report.md", "fig07_deflections.png"):
        assert (out / name).exists(), name
    cfg = load_config(toml)
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 4 and (runs.status == "ok").all()
    for level, gd in enumerate(cfg.levels):
        rows = runs[runs.level == level]
        kw = cfg.core_kwargs("iso", gd, 10.0)
        assert kw["vehicle"] == "two-axle-truck"
        sim = vbi_env.simulate(**kw, seeds=list(rows.seed), record=())
        # the same crossings (to rounding: another batch size, as the independent-axle truck)
        np.testing.assert_allclose(rows.daf, sim.daf, rtol=1e-12)
        np.testing.assert_allclose(rows.max_static_deflection, sim.max_static_deflection[:, 0])
        np.testing.assert_array_equal(rows.lift_off, sim.lift_off)
    rough = runs[runs.level == 1]
    assert (rough.daf > runs[runs.level == 0].daf.max()).all()  # the road excites the truck


def test_figures_static_reference_of_a_rigid_vehicle_is_the_cores():
    # Fig. 7's static deflection (the axle loads at rest, times the influence line) against
    # the core's static deflection under the same truck along the same path
    bridge, vehicle = "simply-supported", "two-axle-truck"
    model = build_model(bridge, vehicle)
    assert isinstance(model.vehicle, RigidBodyVehicle)
    xq = 0.25 * model.bridge.length
    sim = vbi_env.simulate(
        bridge=bridge,
        vehicle=vehicle,
        monitor=[xq],
        backend="numpy",
        approach_length=2.0,
        record=("static_deflection", "position"),
    )
    got = _static_history(model.bridge, model.vehicle, sim.position[0], xq)
    ref = sim.static_deflection[0, :, 0]
    assert np.abs(ref).max() > 0
    # measured 2.2e-16 of the largest value (the same influence line): margin > 1000
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize(
    ("vehicle", "kept"),
    [
        ({"preset": "two-axle-truck"}, {"preset": "two-axle-truck"}),  # rigid over independent
        ({"name": "calibrated-copy"}, None),  # same kind: merged one level deep
    ],
)
def test_a_rigid_vehicle_replaces_a_presets_independent_axle_table(vehicle, kept):
    study = {"preset": "paper-table3-calibrated", **TINY}
    cfg = StudyConfig.from_dict({"study": study, "env": {"vehicle": vehicle}})
    if kept is not None:
        assert cfg.env["vehicle"] == kept
    else:
        merged = cfg.env["vehicle"]
        assert merged["name"] == "calibrated-copy" and "engine" in merged
