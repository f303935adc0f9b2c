"""Outputs no other test reads (recorded velocities and accelerations, static bending moments,
``Bridge.on_deck``) against independent computations, and the core's remaining error paths."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from beam_reference import PAPER_CHAIN

import vbi_env
from vbi_env.config import BridgeConfig
from vbi_env.core import NonFiniteStateError, build_road
from vbi_env.core.bridge import Bridge
from vbi_env.core.plan import build_model
from vbi_env.core.simulator import Simulator
from vbi_env.errors import ConfigError

#: the full FE model without the static correction: the recorded deflection is then exactly
#: the retained modes' (the correction's quasi-static share has no recorded rate)
EXACT_MODES = {"static_correction": False, "backend": "numpy"}


@pytest.fixture(scope="module")
def rough():
    """Two crossings of the paper case on a class C road, every history recorded."""
    return vbi_env.simulate(
        road="C",
        seeds=[0, 1],
        record=("deflection", "velocity", "acceleration", "vehicle"),
        **EXACT_MODES,
    )


def test_velocity_and_acceleration_histories_are_the_deflections_rates(rough):
    """The solver is the trapezoidal rule on the first-order form, so consecutive samples obey
    w(k+1) - w(k) = dt/2 (w'(k) + w'(k+1)) and the same for w' and w'' (to rounding: measured
    5e-16 of the peak deflection and 7e-13 of the peak rate); an independent second-order
    central difference of the deflection agrees with the recorded rate to O(dt^2) (measured
    1.4e-3 of the peak rate)."""
    dt = rough.time[1] - rough.time[0]
    assert dt == pytest.approx(1e-3)
    d, v, a = rough.deflection, rough.velocity, rough.acceleration
    assert d.shape == v.shape == a.shape == (2, rough.time.size, 6)
    trap_d = np.diff(d, axis=1) - dt / 2 * (v[:, 1:] + v[:, :-1])
    assert np.abs(trap_d).max() < 1e-13 * np.abs(d).max()
    trap_v = np.diff(v, axis=1) - dt / 2 * (a[:, 1:] + a[:, :-1])
    assert np.abs(trap_v).max() < 1e-11 * np.abs(v).max() * dt
    central = (d[:, 2:] - d[:, :-2]) / (2 * dt)
    assert np.abs(central - v[:, 1:-1]).max() < 5e-3 * np.abs(v).max()
    central_a = (v[:, 2:] - v[:, :-2]) / (2 * dt)
    assert np.abs(central_a - a[:, 1:-1]).max() < 5e-2 * np.abs(a).max()
    # a rough road shakes the deck: the accelerations are not trivially small
    assert np.abs(a).max() > 1.0


def test_vehicle_velocity_history_is_the_displacements_rate(rough):
    dt = rough.time[1] - rough.time[0]
    z, zd = rough.vehicle_displacement, rough.vehicle_velocity
    assert z.shape == zd.shape == (2, rough.time.size, 6)  # 3 bodies + 3 axles
    trap = np.diff(z, axis=1) - dt / 2 * (zd[:, 1:] + zd[:, :-1])
    assert np.abs(trap).max() < 1e-13 * np.abs(z).max()
    assert rough.body_acceleration.shape == (2, rough.time.size, 3)


def test_acceleration_alone_equals_acceleration_beside_the_others(rough):
    alone = vbi_env.simulate(road="C", seeds=[0, 1], record=("acceleration",), **EXACT_MODES)
    assert alone.deflection is None and alone.velocity is None
    np.testing.assert_array_equal(alone.acceleration, rough.acceleration)


def test_static_bending_moment_of_a_simply_supported_span():
    """P a b / L under the load, P b x / L to its left and P a (L - x) / L to its right."""
    bridge = vbi_env.build_bridge("simply-supported")
    L, P = 22.35, 1.0e5
    # the load on a node (48 elements: 18 L / 48 = 8.38125 m): the elements either side are
    # unloaded, so their Hermite moments are exact (off the nodes a loaded element's linear
    # moment misses the kink under the load: 0.6 % at 0.12 m from it)
    a = bridge.nodes[18]
    assert a == pytest.approx(18 * L / 48)
    b = L - a
    x = np.array([2.0, 5.0, a, 15.0, 20.0])
    expected = np.where(x <= a, P * b * x / L, P * a * (L - x) / L)
    got = bridge.static_bending_moment([a], [P], x)
    assert expected[2] == pytest.approx(P * a * b / L)
    np.testing.assert_allclose(got, expected, rtol=1e-9)  # measured: 3e-11
    assert bridge.static_bending_moment([a], [P], a) == pytest.approx(P * a * b / L, rel=1e-9)


def test_static_bending_moment_of_the_paper_bridge_against_three_moments():
    """Hogging over the inner supports and sagging in the spans, from Clapeyron's equation
    (tests/core/beam_reference.py), for loads on nodes (read anywhere: exact)."""
    bridge = vbi_env.build_bridge("nguyen-tri-phuong")
    nodes = bridge.nodes
    pos = np.array([nodes[np.argmin(np.abs(nodes - x))] for x in (5.0, 11.0, 30.0)])
    loads = np.array([1e5, 2e5, 1.5e5])
    x = np.array([3.0, 11.175, 17.0, 22.35, 23.05, 23.75, 34.925, 40.0])
    expected = PAPER_CHAIN.moment(pos, loads, x)
    got = bridge.static_bending_moment(pos, loads, x)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * scale)  # measured 1.5e-11
    assert expected[3] < 0 and expected[5] < 0  # hogging over the link slab's supports


def test_on_deck():
    bridge = vbi_env.build_bridge("nguyen-tri-phuong")
    assert bridge.length == pytest.approx(46.1)
    x = np.array([-1e-9, 0.0, 22.35, 23.0, 46.1, 46.1 + 1e-9, np.nan])
    np.testing.assert_array_equal(bridge.on_deck(x), [False, True, True, True, True, False, False])
    assert bridge.on_deck(np.float64(10.0)).shape == ()


def _simulator(batch=2, **solver):
    model = build_model(None, None, {"backend": "numpy", **solver})
    road = build_road("C")
    sim = Simulator(model, road, batch, x_min=-10, x_max=60)
    return sim, road


def test_reset_needs_one_profile_per_crossing_and_a_full_reset_first():
    sim, road = _simulator()
    profile = road.sample(np.random.default_rng(0))
    with pytest.raises(RuntimeError, match=r"reset\(\) of all crossings must come first"):
        sim.reset([profile], 0.0, 10.0, index=[1])
    with pytest.raises(ValueError, match=r"profiles has 1 item\(s\).*one per crossing \(2\)"):
        sim.reset([profile], 0.0, 10.0)


def test_rk_merson_reports_the_non_finite_crossing():
    sim, road = _simulator(integrator="rk-merson", dt=2e-3)
    sim.reset([road.sample(np.random.default_rng(i)) for i in range(2)], 0.0, 10.0)
    sim.advance(3)
    sim.s[1, 0] = np.nan  # corrupt crossing 1's state
    with pytest.raises(NonFiniteStateError, match=r"RK-Merson .* crossing\(s\) \[1\]") as err:
        sim.advance(3)
    assert err.value.crossings.tolist() == [1]


def test_a_deck_that_is_a_mechanism_is_refused_by_the_core():
    """The config refuses one pin (tests/robustness); a config built past its checks reaches
    the core's own guard, the singular stiffness."""
    sec = {"youngs_modulus": 3e10, "density": 2500.0, "area": 1.0, "second_moment": 0.5}
    cfg = BridgeConfig.coerce(
        {"segments": [{"length": 20.0, **sec}], "supports": [0.0, 20.0], "element_length": 1.0}
    )
    one_pin = dataclasses.replace(cfg, supports=cfg.supports[:1])
    with pytest.raises(ConfigError, match=r"bridge.supports = \[0.0\] .* mechanism"):
        Bridge(one_pin)
