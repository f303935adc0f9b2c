"""Traffic (docs/model.md §13): vehicles of any kind, each with its own start and motion.

The validations of issue 28 item 5: one vehicle as traffic is ``simulate(vehicle=...)`` bit for
bit (the one-vehicle route on the numpy and the compiled backend, and the general
:class:`~vbi_env.core.traffic.TrafficModel` on the numpy path); a platoon as traffic is the
platoon form bit for bit; two vehicles far apart in time superpose; a vehicle driven towards
x = 0 over the mirrored bridge is the original driven towards increasing x; R_S, the impact
factor's denominator, is the static response of the same traffic; the meeting case of a
braking rigid truck and a tractor-semitrailer on a damaged 25 m beam runs; bad input is
refused naming the entry.
"""

from __future__ import annotations

import functools
import re
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import vbi_env
from vbi_env.config import ConfigError
from vbi_env.core import kernels
from vbi_env.core import traffic as traffic_module
from vbi_env.core.traffic import TrafficModel, build_traffic_model

SIMULATE = sys.modules["vbi_env.core.simulate"]
SPAN = "simply-supported"  # 22.35 m
L_SPAN = 22.35
#: every history a result can carry
HISTORIES = (
    "deflection",
    "velocity",
    "acceleration",
    "bending_moment",
    "static_deflection",
    "contact_force",
    "vehicle_displacement",
    "vehicle_velocity",
    "body_acceleration",
    "position",
    "vehicle_acceleration",
    "contact_deflection",
    "road_elevation",
)
EXTREMES = (
    "daf",
    "daf_all",
    "daf_moment",
    "max_dynamic_deflection",
    "max_static_deflection",
    "max_dynamic_moment",
    "max_static_moment",
    "min_contact_force",
    "lift_off",
)
DAMAGED_25M = {
    "preset": "simply-supported",
    "spans": [25.0],
    "damage": [{"position": 10.0, "length": 2.0, "stiffness_reduction": 0.3}],
}
#: the meeting case of issue 28: a rigid two-axle truck braking towards x = 0 meets a
#: tractor-semitrailer driving towards increasing x
MEETING = [
    {"vehicle": "two-axle-truck", "position": 35.0, "speed": -15.0, "acceleration": -2.0},
    {"vehicle": "hs20-44", "position": -20.0, "speed": 20.0},
]


def _same(a, b, fields=EXTREMES + HISTORIES) -> None:
    for name in fields:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert np.array_equal(x, y), name


@pytest.fixture
def general(monkeypatch):
    """Run every traffic on a TrafficModel (no one-vehicle route)."""
    monkeypatch.setattr(
        SIMULATE, "traffic_case", functools.partial(traffic_module.traffic_case, single=False)
    )


def _entry(vehicle, direction, approach=3.0):
    """The traffic entry of ``simulate(vehicle, approach_length=approach, direction=...)``."""
    position = -approach if direction == 1 else L_SPAN + approach
    return {"vehicle": vehicle, "position": position, "speed": 10.0 * direction}


# --------------------------------------------------------------------- one vehicle, platoons
@pytest.mark.parametrize("vehicle", ["foton-dumper", "two-axle-truck", "hs20-44"])
@pytest.mark.parametrize("direction", [1, -1])
def test_one_vehicle_as_traffic_is_the_vehicle_bit_for_bit(vehicle, direction, general):
    """The general traffic model gives the one-vehicle crossing's floats, every record."""
    approach = 3.0 if direction == 1 else 0.0  # L - (L + a) is -a exactly only for a = 0 here
    kw = {"road": "C", "seeds": [0, 1], "tail_time": 0.1, "record": "all", "backend": "numpy"}
    alone = vbi_env.simulate(
        SPAN, vehicle, speed=10.0, approach_length=approach, direction=direction, **kw
    )
    traffic = vbi_env.simulate(SPAN, traffic=[_entry(vehicle, direction, approach)], **kw)
    assert traffic.model_info["traffic_entries"] == 1  # the general model ran
    _same(alone, traffic)
    assert traffic.speed == alone.speed


@pytest.mark.parametrize(
    "backend",
    [
        "numpy",
        pytest.param("numba", marks=pytest.mark.skipif(not kernels.AVAILABLE, reason="numba")),
    ],
)
def test_one_vehicle_traffic_runs_as_the_crossing_on_either_backend(backend):
    kw = {"road": "B", "seeds": [3, 4], "record": (), "backend": backend}
    for direction in (1, -1):
        alone = vbi_env.simulate(SPAN, "foton-dumper", speed=12.0, direction=direction, **kw)
        entry = {"vehicle": "foton-dumper", "position": 0.0 if direction == 1 else L_SPAN}
        traffic = vbi_env.simulate(SPAN, traffic=[{**entry, "speed": 12.0 * direction}], **kw)
        assert "traffic_entries" not in traffic.model_info  # the one-vehicle route
        _same(alone, traffic, EXTREMES)


PLATOON = {
    "vehicles": ["foton-dumper", "yang-yau-sprung-mass", "foton-dumper"],
    "headway": [6.0, 9.0],
}


def test_a_platoon_as_traffic_is_the_platoon_bit_for_bit(general):
    kw = {"road": "C", "seeds": [0, 1], "record": "all", "backend": "numpy"}
    table = vbi_env.simulate(SPAN, PLATOON, speed=15.0, approach_length=2.0, **kw)
    listed = vbi_env.simulate(
        SPAN,
        ["foton-dumper", "yang-yau-sprung-mass", "foton-dumper"],
        speed=15.0,
        headway=[6.0, 9.0],
        approach_length=2.0,
        **kw,
    )
    traffic = vbi_env.simulate(
        SPAN, traffic=[{"vehicle": PLATOON, "position": -2.0, "speed": 15.0}], **kw
    )
    _same(table, listed)
    _same(table, traffic)
    assert np.array_equal(traffic.axle_vehicle, table.axle_vehicle)


def test_a_platoon_as_separate_entries_agrees_to_rounding():
    """Each vehicle its own entry, its front axle where the platoon puts it (positions differ
    by the rounding of p0 + v t - d against p0 - (D + d) + v t: ~1e-15 m)."""
    kw = {"road": "C", "seeds": [0, 1], "record": ("deflection", "contact_force")}
    table = vbi_env.simulate(SPAN, PLATOON, speed=15.0, backend="numpy", **kw)
    offsets = vbi_env.config.coerce_vehicle(PLATOON).vehicle_offsets
    entries = [
        {"vehicle": v, "position": -d, "speed": 15.0}
        for v, d in zip(PLATOON["vehicles"], offsets, strict=True)
    ]
    traffic = vbi_env.simulate(SPAN, traffic=entries, **kw)
    assert np.array_equal(traffic.axle_vehicle, table.axle_vehicle)
    assert len(traffic.time) == len(table.time)
    scale = np.abs(table.deflection).max()
    assert np.abs(traffic.deflection - table.deflection).max() <= 1e-12 * scale
    assert np.abs(traffic.daf_all - table.daf_all).max() <= 1e-12
    force = np.abs(table.contact_force).max()
    assert np.abs(traffic.contact_force - table.contact_force).max() <= 1e-12 * force


# --------------------------------------------------------------------- superposition
#: the span with 10 % damping on modes 1 and 2: a crossing's free vibration decays by e^-30
#: in the 12 s before the next vehicle arrives (at 2.7 % by e^-9, whose 1e-4 the second
#: vehicle's mass and springs then alter: the responses add to 4e-7 only)
DAMPED_SPAN = {"preset": "simply-supported", "damping": {"ratio": 0.1, "modes": [1, 2]}}


@pytest.mark.parametrize(("road", "tol"), [(None, 1e-12), ("C", 1e-7)])
def test_two_vehicles_far_apart_in_time_superpose(road, tol):
    """A rigid truck towards +x, then (300 m later) a semitrailer towards x = 0: the deck's
    response is the sum of each alone, each vehicle's forces and accelerations its own.

    Smooth road: to rounding (measured 6e-16 in the deck, 1e-15 in the tyre forces, 7e-14 in
    the accelerations). Rough road: to the road table's interpolation (below 8e-8 of each
    harmonic, docs/model.md §3), whose nodes start at the run's first axle position, which
    the pair and each vehicle alone place differently (measured 6e-10 in the deck, 1.4e-8 in
    the tyre forces)."""
    a = {"vehicle": "two-axle-truck", "position": 0.0, "speed": 20.0}
    b = {"vehicle": "hs20-44", "position": L_SPAN + 300.0, "speed": -15.0, "acceleration": 0.5}
    rec = ("deflection", "bending_moment", "contact_force", "vehicle_acceleration")
    kw = {"road": road, "seeds": [0, 1], "record": rec}
    both = vbi_env.simulate(DAMPED_SPAN, traffic=[a, b], **kw)
    n = len(both.time) - 1
    alone_b = vbi_env.simulate(DAMPED_SPAN, traffic=[b], **kw)
    assert len(alone_b.time) == n + 1  # the later vehicle sets the run's length
    first = vbi_env.simulate(DAMPED_SPAN, traffic=[a], **kw)
    tail = (n - (len(first.time) - 1)) * 1e-3
    alone_a = vbi_env.simulate(DAMPED_SPAN, traffic=[a], tail_time=tail, **kw)
    assert len(alone_a.time) == n + 1
    for name in ("deflection", "bending_moment"):
        total = getattr(alone_a, name) + getattr(alone_b, name)
        err = np.abs(getattr(both, name) - total).max() / np.abs(total).max()
        assert err < tol, (name, err)
    na = 2
    for name in ("contact_force", "vehicle_acceleration"):
        ch = na if name == "contact_force" else alone_a.vehicle_acceleration.shape[-1]
        for got, ref in (
            (getattr(both, name)[..., :ch], getattr(alone_a, name)),
            (getattr(both, name)[..., ch:], getattr(alone_b, name)),
        ):
            err = np.abs(got - ref).max() / np.abs(ref).max()
            assert err < tol, (name, err)
    # R_S of the pair is the larger single R_S; R_D likewise (they never share the deck)
    assert np.allclose(
        both.max_static_deflection,
        np.maximum(alone_a.max_static_deflection, alone_b.max_static_deflection),
        rtol=1e-12,
    )
    assert np.allclose(
        both.max_dynamic_deflection,
        np.maximum(alone_a.max_dynamic_deflection, alone_b.max_dynamic_deflection),
        rtol=1e-9,
    )


# --------------------------------------------------------------------- mirrored bridge
def _asymmetric(mirrored: bool) -> dict:
    segments = [
        {
            "length": 8.0,
            "youngs_modulus": 36e9,
            "density": 2500.0,
            "area": 0.723,
            "second_moment": 0.097,
        },
        {
            "length": 12.0,
            "youngs_modulus": 30e9,
            "density": 2400.0,
            "area": 0.6,
            "second_moment": 0.08,
        },
    ]
    supports = [{"x": 0.0}, {"x": 20.0}]
    damage = [{"position": 5.0, "length": 2.0, "stiffness_reduction": 0.3, "mass_change": 0.1}]
    if mirrored:
        segments = segments[::-1]
        damage = [{**z, "position": 20.0 - z["position"]} for z in damage]
    return {
        "segments": segments,
        "supports": supports,
        "damage": damage,
        "damping": {"ratio": 0.02, "modes": [1, 2]},
    }


@pytest.mark.parametrize("vehicle", ["two-axle-truck", "foton-dumper"])
def test_driven_towards_zero_over_the_mirrored_bridge_is_the_original(vehicle):
    """The same braking vehicle, +x over an asymmetric damaged bridge and -x over its
    mirror image: the same crossing, to the mirrored mesh's rounding (its eigen-solution)."""
    mon = [6.0, 10.0, 14.0]
    kw = {"road": "C", "seeds": [0, 1], "record": ("deflection", "contact_force", "vehicle")}
    fwd = vbi_env.simulate(
        _asymmetric(False),
        traffic=[{"vehicle": vehicle, "position": -4.0, "speed": 14.0, "acceleration": -1.5}],
        monitor=mon,
        **kw,
    )
    rev = vbi_env.simulate(
        _asymmetric(True),
        traffic=[{"vehicle": vehicle, "position": 24.0, "speed": -14.0, "acceleration": -1.5}],
        monitor=[20.0 - x for x in mon],
        **kw,
    )
    assert len(fwd.time) == len(rev.time)
    for name in ("deflection", "contact_force", "vehicle_displacement"):
        ref = getattr(fwd, name)
        err = np.abs(getattr(rev, name) - ref).max() / np.abs(ref).max()
        assert err < 5e-9, (name, err)  # measured 6e-11 to 7e-10
    assert np.allclose(rev.daf_all, fwd.daf_all, rtol=5e-9)
    assert np.allclose(rev.max_static_deflection, fwd.max_static_deflection, rtol=1e-9)


# --------------------------------------------------------------------- R_S and the DAF
def test_the_impact_factor_is_against_the_same_traffics_static_response():
    """R_S = max over the steps of sum_i IL(x_mon; x_i(t)) W_i over every vehicle's axles on
    the deck, the kinematics written out here; DAF = R_D / R_S."""
    kw = {"road": "B", "seeds": [0, 1, 2], "record": ("static_deflection",), "tail_time": 0.3}
    r = vbi_env.simulate(DAMAGED_25M, traffic=MEETING, **kw)
    bridge = vbi_env.Bridge(vbi_env.config.BridgeConfig.coerce(DAMAGED_25M))
    L = bridge.length
    t = r.time
    static = np.zeros((len(t), len(r.monitor)))
    loads = r.static_axle_loads
    k = 0
    for entry in MEETING:
        v = vbi_env.core.vehicle.build_vehicle(entry["vehicle"])
        v0, a = abs(entry["speed"]), entry.get("acceleration", 0.0)
        t_stop = -v0 / a if a < 0 else np.inf
        te = np.minimum(t, t_stop)
        travelled = v0 * te + 0.5 * a * te**2
        sign = np.sign(entry["speed"])
        for d in v.axle_offsets:  # the axle's deck coordinate: front axle minus d, facing its way
            x = entry["position"] + sign * (travelled - d)
            on = (x >= 0) & (x <= L)
            il = np.zeros((len(t), len(r.monitor)))
            il[on] = bridge.influence_line(r.monitor, x[on])
            static += il * loads[k]
            k += 1
    assert k == len(loads)
    assert np.allclose(r.static_deflection[0], np.abs(static), rtol=1e-9, atol=1e-12)
    r_s = np.abs(static).max(axis=0)
    assert np.allclose(r.max_static_deflection, r_s, rtol=1e-9)
    assert np.array_equal(r.daf_all, r.max_dynamic_deflection / r.max_static_deflection)
    assert np.array_equal(r.daf, r.daf_all[:, 0])


# --------------------------------------------------------------------- the meeting case
def test_meeting_trucks_on_a_damaged_beam():
    """Issue 28's acceptance case: DAF, peak deflection and vehicle accelerations."""
    r = vbi_env.simulate(
        DAMAGED_25M,
        traffic=MEETING,
        road="B",
        seeds=range(3),
        record=("deflection", "vehicle_acceleration"),
        tail_time=0.5,
    )
    assert r.n_vehicles == 2 and r.axle_vehicle.tolist() == [0, 0, 1, 1, 1]
    assert np.all(np.isfinite(r.daf)) and np.all((r.daf > 1.0) & (r.daf < 1.5))
    assert np.all(r.max_dynamic_deflection[:, 0] > 0.03)  # ~5 cm under 52 t at midspan
    nv = 2 + 2 + 3 + 3  # truck: bounce, pitch, 2 hops; semitrailer: bounce, 2 pitches, 3 hops
    assert r.vehicle_acceleration.shape == (3, len(r.time), nv)
    assert np.all(np.isfinite(r.vehicle_acceleration))
    # the braking truck's bodies pitch (its own acceleration), the other's do not start to
    assert np.abs(r.vehicle_acceleration[:, 1, 1]).max() > 0.1
    # the run ends 0.5 s after the later of the two leaves the deck: the braking truck, whose
    # rear axle leaves after 10 + 25 + 5 m at 15 m/s - 2 m/s^2: t^2 - 15 t + 40 = 0
    t_truck = (15.0 - np.sqrt(15.0**2 - 4 * 40.0)) / 2
    assert t_truck > (20.0 + 25.0 + 8.534) / 20.0  # the semitrailer has left before
    assert r.time[-1] == pytest.approx(t_truck + 0.5, abs=1.01e-3)


def test_the_docs_example_runs_as_shown():
    """The code block of docs/model.md §13 runs; its numbers are the test's."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "model.md").read_text()
    section = text[text.index("## 13. Traffic") :]
    code = textwrap.dedent(re.search(r"```python\n(.*?)\n *```", section, re.S).group(1))
    scope: dict = {}
    exec(compile(code, "docs/model.md §13", "exec"), scope)
    r = scope["r"]
    assert r.vehicle_acceleration.shape == (8, 3970, 10)
    assert r.time[-1] == pytest.approx(3.969)
    assert round(float(r.daf.mean()), 3) == 1.123  # the numbers printed in §13
    assert round(float(r.max_dynamic_deflection[:, 0].max() * 1e3), 1) == 51.9
    bounce = np.abs(r.vehicle_acceleration).max(axis=(0, 1))[[0, 4]]
    assert np.round(bounce, 2).tolist() == [1.55, 4.33]


# --------------------------------------------------------------------- stop rule
def test_a_vehicle_that_stops_on_the_deck_stays_and_ends_the_run():
    entry = {"vehicle": "two-axle-truck", "position": -5.0, "speed": 10.0, "acceleration": -4.0}
    r = vbi_env.simulate(SPAN, traffic=[entry], record=("position", "deflection"), tail_time=0.2)
    t_stop = 2.5  # 10 / 4 s; stopped 12.5 m on: front axle at 7.5 m
    assert r.time[-1] == pytest.approx(t_stop + 0.2, abs=1e-3)
    stopped = r.time >= t_stop
    assert np.allclose(r.position[0, stopped], 12.5 - 5.0, atol=1e-12)
    assert np.all(np.diff(r.position[0]) >= 0)  # never reverses


def test_model_is_cached_and_refuses_what_the_kernel_cannot_take():
    m1 = build_traffic_model(SPAN, MEETING[:1] + MEETING[1:], None)
    m2 = build_traffic_model(SPAN, [dict(e) for e in MEETING], None)
    assert m1 is m2 and isinstance(m1, TrafficModel)
    assert m1.kernel_arrays is None  # the numpy path runs a traffic


# --------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("traffic", "match"),
    [
        ([], r"traffic = \[\] is not allowed: must be a list with at least 1"),
        ("foton-dumper", r"traffic = 'foton-dumper' is not allowed: must be a list"),
        (
            [["foton-dumper", 0, 10]],
            r"traffic\[0\] = \['foton-dumper', 0, 10\] is not allowed: a table",
        ),
        (
            [{"vehicle": "foton-dumpr", "position": 0.0, "speed": 10.0}],
            r"traffic\[0\]\.vehicle = 'foton-dumpr' is not allowed: unknown vehicle preset \(did",
        ),
        (
            [MEETING[1], {"vehicle": "hs20-44", "position": 0.0, "speed": 0.0}],
            r"traffic\[1\]\.speed = 0\.0 is not allowed: must have a magnitude in \[0\.01, 100\]",
        ),
        (
            [{"vehicle": "hs20-44", "position": "0", "speed": 10.0}],
            r"traffic\[0\]\.position = '0' is not allowed: must be a real number \(m\)",
        ),
        (
            [{"vehicle": "hs20-44", "position": 0.0, "speed": True}],
            r"traffic\[0\]\.speed = True is not allowed: must be a real number",
        ),
        (
            [{"vehicle": "hs20-44", "position": 0.0, "speed": 10.0, "acceleration": -20.0}],
            r"traffic\[0\]\.acceleration = -20\.0 is not allowed: must be >= -10",
        ),
        (
            [{"vehicle": "hs20-44", "position": 0.0}],
            r"traffic\[0\]\.speed = None is not allowed: must be given",
        ),
        ([{"vehicle": "hs20-44", "position": 0.0, "speed": 10.0, "sped": 1}], r"traffic\[0\]"),
        (
            [MEETING[1], {"vehicle": "hs20-44", "position": 40.0, "speed": 10.0}],
            r"traffic\[1\]\.position = 40\.0 is not allowed: .* never reaches .* towards incr",
        ),
        (
            [MEETING[1], {"vehicle": "hs20-44", "position": -12.0, "speed": -10.0}],
            r"traffic\[1\]\.position = -12\.0 is not allowed: .* never reaches .* towards x = 0",
        ),
        (
            [
                MEETING[1],
                {"vehicle": "hs20-44", "position": -30.0, "speed": 10.0, "acceleration": -2.0},
            ],
            r"traffic\[1\]\.acceleration = -2\.0 is not allowed: .* stops after 25 m, 5 m before",
        ),
    ],
)
def test_bad_traffic_is_refused_naming_the_entry(traffic, match):
    with pytest.raises(ConfigError, match=match):
        vbi_env.simulate(SPAN, traffic=traffic)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"vehicle": "foton-dumper"}, r"vehicle = 'foton-dumper' is not allowed with traffic"),
        ({"speed": 12.0}, r"speed = 12\.0 is not allowed with traffic"),
        ({"approach_length": 5.0}, r"approach_length = 5\.0 is not allowed with traffic"),
        ({"direction": -1}, r"direction = -1 is not allowed with traffic"),
        ({"integrator": "rk-merson"}, r"integrator = 'rk-merson' is not allowed with traffic"),
        ({"initial_state": "logic-control"}, r"initial_state = 'logic-control' is not allowed"),
    ],
)
def test_single_vehicle_arguments_and_unsupported_solvers_are_refused(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        vbi_env.simulate(SPAN, traffic=MEETING, **kwargs)
