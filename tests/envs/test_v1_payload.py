"""The v1 payload model: masses, centre of gravity, pitch inertia and static axle loads.

The combined body is checked against an independent computation: every rigid block replaced by
point masses with the same mass, centre of gravity and pitch inertia, and the sums taken
directly; the static axle loads against the lever rule of the load-sharing tandem.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import vbi_env  # noqa: F401
from vbi_env.config.payload import PAYLOADS, PayloadConfig, body_with_payload, vehicle_with_payload
from vbi_env.config.rigid_vehicle import RigidVehicleConfig
from vbi_env.core import GRAVITY, build_vehicle
from vbi_env.core.reproducibility import printed_matches
from vbi_env.errors import ConfigError

LADEN = RigidVehicleConfig.coerce("foton-dumper-rigid")
BLOCK = PayloadConfig.coerce(PAYLOADS["foton-dumper-rigid"])


def point_masses(mass, inertia, x, h):
    """Four point masses (kg, m, m) with the given mass, CG and pitch inertia about the CG."""
    r = np.sqrt(inertia / mass)  # each quarter at distance r from the CG
    return [(mass / 4, x + dx, h + dh) for dx, dh in ((r, 0), (-r, 0), (0, r), (0, -r))]


def summed(points):
    m = sum(p[0] for p in points)
    x = sum(p[0] * p[1] for p in points) / m
    h = sum(p[0] * p[2] for p in points) / m
    inertia = sum(p[0] * ((p[1] - x) ** 2 + (p[2] - h) ** 2) for p in points)
    return m, x, h, inertia


@pytest.mark.parametrize("fraction", [0.0, 0.25, 0.5, 1.0])
def test_body_of_a_fraction_is_the_empty_body_plus_the_scaled_block(fraction):
    empty = body_with_payload(LADEN.body, BLOCK, 0.0)
    body = body_with_payload(LADEN.body, BLOCK, fraction)
    m_f = fraction * BLOCK.rated_mass
    points = point_masses(empty.mass, empty.pitch_inertia, empty.cg_position, empty.cg_height)
    if m_f:
        k = BLOCK.radius_of_gyration
        points += point_masses(m_f, m_f * k**2, BLOCK.cg_position, BLOCK.cg_height)
    m, x, h, inertia = summed(points)
    assert body.mass == pytest.approx(m, rel=1e-12)
    assert body.cg_position == pytest.approx(x, rel=1e-12)
    assert body.cg_height == pytest.approx(h, rel=1e-12)
    assert body.pitch_inertia == pytest.approx(inertia, rel=1e-10)


@pytest.mark.pinned
def test_full_payload_is_the_preset_and_the_empty_truck_is_the_stated_tare():
    assert body_with_payload(LADEN.body, BLOCK, 1.0) is LADEN.body
    empty = body_with_payload(LADEN.body, BLOCK, 0.0)
    # empty body + the whole block (point masses) gives the laden preset back
    k = BLOCK.radius_of_gyration
    points = point_masses(empty.mass, empty.pitch_inertia, empty.cg_position, empty.cg_height)
    points += point_masses(
        BLOCK.rated_mass, BLOCK.rated_mass * k**2, BLOCK.cg_position, BLOCK.cg_height
    )
    m, x, h, inertia = summed(points)
    b = LADEN.body
    assert (m, x, h) == pytest.approx((b.mass, b.cg_position, b.cg_height), rel=1e-12)
    assert inertia == pytest.approx(b.pitch_inertia, rel=1e-10)
    # the numbers docs/envs.md and vbi_env/config/payload.py state
    assert empty.mass == pytest.approx(10000.0)
    assert printed_matches("2.64", empty.cg_position)
    assert printed_matches("0.98", empty.cg_height)
    assert printed_matches("1.52", np.sqrt(empty.pitch_inertia / empty.mass))


@pytest.mark.parametrize("fraction", [0.0, 0.5, 1.0])
def test_static_axle_loads_follow_the_lever_rule_of_the_tandem(fraction):
    vehicle = build_vehicle(vehicle_with_payload(LADEN, BLOCK, fraction))
    b = vehicle.config.body
    tandem = 3.8 + 1.35 / 2  # the load-sharing tandem carries the body at its centre
    front = b.mass * GRAVITY * (1.0 - b.cg_position / tandem) + 260.0 * GRAVITY
    rear = (b.mass * GRAVITY * b.cg_position / tandem) / 2 + 870.0 * GRAVITY
    np.testing.assert_allclose(vehicle.static_axle_loads, [front, rear, rear], rtol=1e-9)
    assert vehicle.total_mass == pytest.approx(12000.0 + fraction * 13000.0)


def test_the_empty_truck_is_stiffer_per_mass():
    """Lighter body on the same springs: bounce and pitch frequencies rise."""
    laden = build_vehicle(LADEN).natural_frequencies()
    empty = build_vehicle(vehicle_with_payload(LADEN, BLOCK, 0.0)).natural_frequencies()
    assert empty[0] > 1.3 * laden[0] and empty[1] > 1.2 * laden[1]


@pytest.mark.parametrize(
    "payload, match",
    [
        ({**PAYLOADS["foton-dumper-rigid"], "rated_mass": 23000.0}, "payload.rated_mass"),
        ({**PAYLOADS["foton-dumper-rigid"], "radius_of_gyration": 3.0}, "empty body"),
        ({**PAYLOADS["foton-dumper-rigid"], "cg_height": 3.0}, "empty body"),
        ({**PAYLOADS["foton-dumper-rigid"], "mass": 1.0}, "unknown key 'mass'"),
        ({"rated_mass": 1000.0}, "missing key"),
        ({**PAYLOADS["foton-dumper-rigid"], "rated_mass": float("nan")}, "rated_mass"),
        ({**PAYLOADS["foton-dumper-rigid"], "radius_of_gyration": -1.0}, "radius_of_gyration"),
    ],
)
def test_bad_payload_tables_are_refused_naming_the_key(payload, match):
    with pytest.raises(ConfigError, match=match):
        gym.make("vbi/SpeedControl-v1", bridge="simply-supported", payload=payload)


def test_vehicles_without_a_payload_model():
    with pytest.raises(ConfigError, match="payload_levels"):
        gym.make("vbi/SpeedControl-v1", vehicle="hs20-44")
    env = gym.make("vbi/SpeedControl-v1", vehicle="hs20-44", payload_levels=[1.0])
    assert env.unwrapped.task.model.vehicle.n_bodies == 2
    custom = dataclasses.asdict(LADEN)
    custom["name"] = "my-truck"
    with pytest.raises(ConfigError, match="must be a payload table"):
        gym.make("vbi/SpeedControl-v1", vehicle=custom)
    env = gym.make("vbi/SpeedControl-v1", vehicle=custom, payload=PAYLOADS["foton-dumper-rigid"])
    assert env.unwrapped.task.models[0].vehicle.total_mass == pytest.approx(12000.0)


def test_level_references_are_each_levels_own_static_reference():
    """The payload levels' R_S,ref, evaluated on one set of influence lines, equal each
    level's model on its own, bit for bit, and scale with the loads."""
    from vbi_env.envs.observation import static_reference

    task = gym.make("vbi/SpeedControl-v1").unwrapped.task
    assert len(task.models) == 3
    path = (task.start_position, task.exit_position)
    own = np.array([static_reference(m, *path) for m in task.models])
    assert np.array_equal(task.level_reference, own)
    assert len(np.unique(own[:, 0])) == 3  # the levels differ
    model = task.models[0]
    single = static_reference(model, *path, static_loads=model.static_loads)
    assert single.shape == (model.n_monitor,)
    assert np.array_equal(single, own[0])
    # linear in the loads: doubling every load doubles each maximum exactly
    assert np.array_equal(
        static_reference(model, *path, static_loads=[2 * model.static_loads]), 2 * own[:1]
    )
    with pytest.raises(ValueError, match=r"static_loads of shape \(2,\) is not allowed"):
        static_reference(model, *path, static_loads=[1.0, 2.0])
