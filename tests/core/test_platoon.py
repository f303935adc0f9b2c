"""Several vehicles on the deck (a platoon, docs/model.md §10) against independent computations.

Every crossing here uses ``backend="numpy"``: a platoon of 4-9 axles would otherwise compile a
new numba kernel variant (~60 s of CPU each).
"""

from __future__ import annotations

import numpy as np
import pytest

import vbi_env
from vbi_env.config import ConfigError, VehicleConfig
from vbi_env.config.platoon import HEADWAY, PlatoonConfig, coerce_platoon
from vbi_env.core.vehicle import IndependentAxleVehicle, build_vehicle

NUMPY = {"backend": "numpy", "dt": 0.002}
DUMPER = "foton-dumper"
SPRUNG = "yang-yau-sprung-mass"
#: the FOTON truck's axle spacings (m), vbi_env/presets.py
S1, S2 = 3.8, 1.35


def platoon(vehicles, headway=None):
    """The platoon table (docs/model.md §10)."""
    table = {"vehicles": vehicles}
    if headway is not None:
        table["headway"] = headway
    return table


def test_headway_arithmetic_matches_a_hand_written_layout():
    cfg = coerce_platoon(platoon([DUMPER, SPRUNG, DUMPER], [5.0, 7.5]))
    assert isinstance(cfg, PlatoonConfig)
    # rear axle of each vehicle to the next front axle: the headways join the spacings
    assert cfg.axle_spacing == (S1, S2, 5.0, 7.5, S1, S2)
    v = build_vehicle(cfg)
    expected = [0.0, 3.8, 5.15, 10.15, 17.65, 21.45, 22.8]
    np.testing.assert_allclose(v.axle_offsets, expected, rtol=0, atol=1e-12)
    assert v.axle_vehicle.tolist() == [0, 0, 0, 1, 2, 2, 2]
    np.testing.assert_allclose(cfg.vehicle_offsets, [0.0, 10.15, 17.65], rtol=0, atol=1e-12)
    assert v.length == pytest.approx(22.8, abs=1e-12)
    # per-axle quantities stay each vehicle's own
    loads = np.concatenate([build_vehicle(n).static_axle_loads for n in (DUMPER, SPRUNG, DUMPER)])
    np.testing.assert_array_equal(v.static_axle_loads, loads)
    assert v.total_mass == pytest.approx(2 * 25000.0 + 5750.0, rel=1e-12)


def test_platoon_frequencies_are_those_of_its_members():
    v = build_vehicle(coerce_platoon(platoon([DUMPER, SPRUNG], 10.0)))
    own = np.sort(
        np.concatenate([build_vehicle(n).natural_frequencies() for n in (DUMPER, SPRUNG)])
    )
    np.testing.assert_allclose(np.sort(v.natural_frequencies()), own, rtol=1e-10)


def test_each_vehicle_of_a_platoon_has_its_own_load_transfer():
    v = build_vehicle(coerce_platoon(platoon([DUMPER, DUMPER, SPRUNG], [6.0, 9.0])))
    a = np.array([-2.0, 0.5])
    one = build_vehicle(DUMPER).load_transfer(a)
    np.testing.assert_array_equal(v.load_transfer(a), np.concatenate([one, one, 0 * a[:, None]], 1))
    # a single vehicle's: dF = m a h / wheelbase on the front axle, -dF/2 on each rear axle
    dF = 25000.0 * -2.0 * 1.5 / ((S1 + S1 + S2) / 2)
    np.testing.assert_allclose(one[0], [dF, -dF / 2, -dF / 2], rtol=1e-12)


def test_a_list_of_one_vehicle_is_that_vehicle_bit_for_bit():
    assert coerce_platoon(platoon([DUMPER])) == VehicleConfig.coerce(DUMPER)
    a = vbi_env.simulate(vehicle=platoon([DUMPER], []), road="C", seeds=[3], **NUMPY)
    b = vbi_env.simulate(vehicle=DUMPER, road="C", seeds=[3], **NUMPY)
    np.testing.assert_array_equal(a.daf_all, b.daf_all)
    np.testing.assert_array_equal(a.deflection, b.deflection)


def _moving_force(vehicle, **kw):
    return vbi_env.simulate(
        vehicle=vehicle,
        speed=12.0,
        road="C",
        seeds=[1],
        interaction=False,
        record=("deflection", "bending_moment"),
        **NUMPY,
        **kw,
    )


def test_moving_forces_of_a_platoon_are_the_superposition_of_each_vehicle_alone():
    members, gaps = [DUMPER, SPRUNG, DUMPER], [6.0, 9.0]
    together = _moving_force(platoon(members, gaps))
    offsets = build_vehicle(platoon(members, gaps)).axle_offsets
    first = [0, 3, 4]  # the front axle of each vehicle
    n = len(together.time)
    total_d = np.zeros_like(together.deflection)
    total_m = np.zeros_like(together.bending_moment)
    for k, name in enumerate(members):
        off = float(offsets[first[k]])
        # alone: its front axle where it is in the platoon (approach), run at least as long
        tail = (float(offsets[-1]) - off) / 12.0 + 0.1
        alone = _moving_force(name, approach_length=off, tail_time=tail)
        assert len(alone.time) >= n
        total_d += alone.deflection[:, :n]
        total_m += alone.bending_moment[:, :n]
    scale_d = np.abs(together.deflection).max()
    scale_m = np.abs(together.bending_moment).max()
    # linear in the loads at the same positions: agreement to round-off (measured ~1e-15)
    assert np.abs(together.deflection - total_d).max() <= 1e-9 * scale_d
    assert np.abs(together.bending_moment - total_m).max() <= 1e-9 * scale_m


def test_vehicles_far_apart_reproduce_each_vehicle_alone():
    # the second truck enters 300 m after the first: the deck's free vibration from the first
    # has decayed (Rayleigh 2.7 %, f1 = 4.4 Hz: by e^-20) before the second arrives
    gap = 300.0
    kw = {"road": "C", "seeds": [0, 1, 2], "speed": 10.0, **NUMPY}
    both = vbi_env.simulate(vehicle=platoon([DUMPER, DUMPER], gap), **kw)
    first = vbi_env.simulate(vehicle=DUMPER, **kw)
    second = vbi_env.simulate(vehicle=DUMPER, approach_length=S1 + S2 + gap, **kw)
    # R_S and R_D: the larger of the two passages (R_S is sampled at the steps, where each
    # truck is; the DAFs agree to 4e-11, measured)
    np.testing.assert_allclose(
        both.max_static_deflection,
        np.maximum(first.max_static_deflection, second.max_static_deflection),
        rtol=1e-12,
    )
    np.testing.assert_allclose(both.daf, np.maximum(first.daf, second.daf), rtol=0, atol=1e-9)
    # the second truck's tyre forces are its own, attributable through axle_vehicle
    np.testing.assert_allclose(
        both.per_vehicle(both.min_contact_force)[:, 1],
        second.min_contact_force.min(axis=1),
        rtol=1e-9,
    )
    assert both.n_vehicles == 2
    weight = 25000.0 * 9.81  # each truck: 25 t (g = 9.81 m/s^2, vbi_env.core.GRAVITY)
    np.testing.assert_allclose(both.per_vehicle(both.static_axle_loads, np.sum), [weight] * 2)


@pytest.mark.parametrize(
    ("vehicle", "names"),
    [
        (platoon([DUMPER, DUMPER], 0.0), "vehicle.headway = 0.0"),
        (platoon([DUMPER, DUMPER], -3.0), "vehicle.headway = -3.0"),
        (platoon([DUMPER, DUMPER], HEADWAY.low / 2), f"vehicle.headway = {HEADWAY.low / 2!r}"),
        (platoon([DUMPER] * 3, [5.0, 1.0]), "vehicle.headway[1] = 1.0"),
        (platoon([DUMPER] * 3, [5.0]), "vehicle.headway = [5.0]"),
        (platoon([DUMPER, DUMPER]), "vehicle.headway = None"),
        (platoon([DUMPER], 5.0), "vehicle.headway = 5.0"),
        (platoon([DUMPER, "foton-dumpr"], 5.0), "vehicle.vehicles[1]"),
        (platoon([]), "vehicle.vehicles = []"),
        (platoon([DUMPER, "foton-dumper-rigid"], 5.0), "vehicles[1] = 'foton-dumper-rigid'"),
        ({"vehicles": [DUMPER, DUMPER], "headway": 5.0, "gap": 1}, "gap"),
        ([DUMPER, DUMPER], "vehicle = ['foton-dumper', 'foton-dumper']"),
    ],
)
def test_bad_platoons_are_refused_before_anything_runs(vehicle, names):
    calls = []
    with pytest.raises(ConfigError) as err:
        vbi_env.simulate(vehicle=vehicle, progress=lambda *a: calls.append(a))
    assert names in str(err.value)
    assert calls == []  # refused before the first step


def test_engines_of_a_platoon_must_share_one_frequency():
    eng = lambda f: {"preset": DUMPER, "engine": {"amplitude": 1e3, "frequency": f}}  # noqa: E731
    cfg = coerce_platoon(platoon([eng(3.0), DUMPER, eng(3.0)], 5.0))
    assert cfg.engine.frequency == 3.0
    assert cfg.engine.amplitude == (1e3,) * 3 + (0.0,) * 3 + (1e3,) * 3
    with pytest.raises(ConfigError, match=r"vehicles\[...\]\.engine\.frequency"):
        coerce_platoon(platoon([eng(3.0), eng(4.0)], 5.0))


def test_vehicle_class_accepts_the_platoon_config():
    cfg = coerce_platoon(platoon([DUMPER, DUMPER], 8.0))
    v = IndependentAxleVehicle(cfg)
    assert v.n_axles == 6 and v.config is cfg
    assert v.wheelbase == build_vehicle(DUMPER).wheelbase


def test_a_list_of_vehicles_with_headway_is_the_platoon_table():
    """``simulate(vehicle=[v1, v2], headway=[h])`` runs the same platoon as the table form."""
    simulate = vbi_env.simulate
    kwargs = {"road": "B", "speed": 12.0, "seeds": [3], "record": (), "backend": "numpy"}
    listed = simulate(vehicle=["foton-dumper", "foton-dumper"], headway=[12.0], **kwargs)
    table = {"vehicles": ["foton-dumper", "foton-dumper"], "headway": [12.0]}
    tabled = simulate(vehicle=table, **kwargs)
    np.testing.assert_array_equal(listed.daf, tabled.daf)
    np.testing.assert_array_equal(listed.axle_vehicle, [0, 0, 0, 1, 1, 1])


@pytest.mark.parametrize(
    ("vehicle", "headway", "match"),
    [
        ("foton-dumper", [10.0], "headway = \\[10.0\\] is not allowed: only with a list"),
        (
            {"vehicles": ["foton-dumper", "foton-dumper"], "headway": [10.0]},
            10.0,
            "headway = 10.0 is not allowed: only with a list",
        ),
        (["foton-dumper", "foton-dumper"], None, "several vehicles are a table"),
    ],
)
def test_headway_beside_anything_but_a_list_is_refused(vehicle, headway, match):
    with pytest.raises(ConfigError, match=match):
        vbi_env.simulate(vehicle=vehicle, headway=headway, seeds=[0], record=(), backend="numpy")
