"""The v2 ids: the v1 tasks with the speed-floor governor (``speed_floor = "release"``).

At ``min_speed`` v1 clips the achieved acceleration (the brakes stay applied while the speed
holds); v2 sets the actuator to the forces that land the truck on the floor: at the floor the
brakes are released, the drive holds the resistance, m a = F_drive - F_brake - R always.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vbi_env  # noqa: F401
from vbi_env.core import GRAVITY
from vbi_env.envs.spec import ACTUATOR_IDS, ENV_DEFINITIONS, V1_IDS, V2_IDS
from vbi_env.errors import ConfigError

pytestmark = pytest.mark.filterwarnings("ignore:.*is out of date.*:DeprecationWarning")

FAST_V1 = {
    "bridge": "simply-supported",
    "approach_length": 5.0,
    "decision_interval": 0.2,
    "road": {"class": "A", "harmonics": 64},
}
#: a full-brake episode of the laden dumper from 20 m/s (Braking's defaults: the floor at 4.6 s)
PINS = {"road": "A", "payload": 1.0, "initial_speed": 20.0}


def full_brake(env_id: str, steps: int | None = None, then: float | None = None, **config):
    """Step u = -1 (then ``then`` from step ``steps`` on) to the end; return the trace."""
    env = gym.make(env_id, **config)
    env.reset(seed=30000, options=PINS)
    task = env.unwrapped.task
    rows, done, k = [], False, 0
    while not done:
        u = -1.0 if steps is None or k < steps else then
        _, reward, term, trunc, info = env.step(np.array([u], np.float32))
        rows.append(
            {
                "speed": info["speed"],
                "brake": info["brake_force"],
                "drive": info["drive_force"],
                "a": info["acceleration"],
                "command": float(task.command[0]),
                "reward": reward,
                "time": info["time"],
            }
        )
        done, k = term or trunc, k + 1
    trace = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    return trace, task


def test_v2_ids_are_registered_beside_v1_with_the_same_keys_and_defaults():
    assert V2_IDS == ("vbi/SpeedControl-v2", "vbi/Braking-v2")
    assert (*V1_IDS, *V2_IDS) == ACTUATOR_IDS
    for v1, v2 in zip(V1_IDS, V2_IDS, strict=True):
        assert gym.registry[v2].entry_point == ENV_DEFINITIONS[v2].entry_point
        assert ENV_DEFINITIONS[v2].control == "actuator"
        c1, c2 = (gym.make(i).unwrapped.config for i in (v1, v2))
        assert (c1.speed_floor, c2.speed_floor) == ("clip", "release")
        d1, d2 = c1.to_dict(), c2.to_dict()
        assert "speed_floor" not in d1  # v1's canonical form (its config hashes) unchanged
        assert d2.pop("speed_floor") == "release" and d1 == d2  # v2: everything else as v1


@pytest.mark.parametrize("env_id", V2_IDS)
def test_gymnasium_check_env(env_id, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make(env_id, observation="preview", **FAST_V1)
    with pytest.warns(UserWarning, match="needs a display"):
        check_env(env.unwrapped)
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", ACTUATOR_IDS)
@pytest.mark.parametrize("value", ["stop", "", None, 1])
def test_a_bad_speed_floor_is_refused_naming_the_key(env_id, value):
    with pytest.raises(ConfigError, match=rf"{env_id}\.speed_floor = .* 'clip', 'release'"):
        gym.make(env_id, speed_floor=value)


def test_at_the_floor_v2_releases_the_brakes_and_v1_keeps_them_applied():
    """A full-brake Braking episode: the same speed history (the floor is 2 m/s both ways),
    but v1 reports the brakes applied at the floor (about 123 kN: the laden dumper's 25 t
    decelerating at 4.9 m/s^2 once the resistance is added) and v2 none."""
    v1, task = full_brake("vbi/Braking-v1")
    v2, _ = full_brake("vbi/Braking-v2")
    floor = task.config.min_speed
    np.testing.assert_array_equal(v1["speed"], v2["speed"])
    np.testing.assert_array_equal(v1["reward"], v2["reward"])  # the same accelerations
    assert v2["speed"].min() == floor  # never below the floor, and it reaches it
    at = v2["speed"] == floor
    assert at.sum() > 50  # more than 5 s at the floor
    k = int(np.argmax(at))
    assert v2["time"][k] == pytest.approx(4.6)
    mass = task.actuators[-1].mass
    assert np.all(v1["brake"][at] > 0.49 * mass * 10.0)
    assert np.all(v1["command"][at] == -5.0)  # v1: wound down to the request
    assert np.all(v2["brake"][at] == 0.0)
    assert np.all(v2["a"][at] == 0.0) and np.all(v2["command"][at] == 0.0)
    # before the floor v2 is v1, the actuator state included
    for key in ("brake", "drive", "command"):
        np.testing.assert_array_equal(v1[key][:k], v2[key][:k])


@pytest.mark.parametrize("env_id", V2_IDS)
@pytest.mark.parametrize("payload", [0.0, 1.0])
def test_the_floor_is_the_closed_form_of_the_released_actuator(env_id, payload):
    """At the floor the actuator is at rest on the resistance of a level road: brake 0,
    drive C_rr m g + 1/2 rho C_d A v_min^2 (written out here from the actuator's constants),
    acceleration 0: its settled state at v_min (``initial_state``); a speed history from the
    floor equals that of a truck started at v_min, and v1's lags behind it."""
    env = gym.make(env_id)
    task = env.unwrapped.task
    pins = {**PINS, "payload": payload, "initial_speed": 9.0}
    env.reset(seed=30001, options=pins)
    act = task.actuators[int(task.simulators.level[0])]
    floor = task.config.min_speed
    u = np.array([-1.0], np.float32)
    k = 0
    while task.simulators.speed[0] > floor:
        info = env.step(u)[4]
        k += 1
    hold = []
    for _ in range(10):
        info = env.step(u)[4]
        hold.append((info["speed"], info["brake_force"], info["drive_force"], info["acceleration"]))
    hold = np.array(hold)
    resistance = act.rolling_resistance * act.mass * GRAVITY + (
        0.5 * act.air_density * act.drag_area * floor**2
    )
    np.testing.assert_array_equal(hold[:, 0], floor)
    np.testing.assert_array_equal(hold[:, 1], 0.0)
    np.testing.assert_allclose(hold[:, 2], resistance, rtol=1e-12)
    np.testing.assert_array_equal(hold[:, 3], 0.0)
    settled = act.initial_state(np.array([floor]))
    assert task.command[0] == settled.command[0]
    assert task.drive_force[0] == settled.drive_force[0]
    assert task.brake_force[0] == settled.brake_force[0] == 0.0

    def drive_away(env, steps=12):
        return np.array([env.step(np.array([1.0], np.float32))[4]["speed"] for _ in range(steps)])

    released = drive_away(env)
    fresh = gym.make(env_id)
    fresh.reset(seed=30001, options={**pins, "initial_speed": floor})
    np.testing.assert_array_equal(released, drive_away(fresh))
    clipped = gym.make(env_id.replace("-v2", "-v1"))
    clipped.reset(seed=30001, options=pins)
    for _ in range(k + 10):
        clipped.step(u)
    lagging = drive_away(clipped)
    assert lagging[0] == floor and np.all(lagging < released)  # v1: the brakes release first


@pytest.mark.parametrize("env_id", V2_IDS)
def test_the_tyre_forces_realise_the_acceleration_in_every_step(env_id):
    """m a = F_drive - F_brake - R(v) over each step's last sub-interval (v its start speed),
    on v2 always; on v1 it fails at the floor by the applied brake force."""
    config = {**FAST_V1, "min_speed": 6.0, "approach_length": 40.0}
    for version in (env_id, env_id.replace("-v2", "-v1")):
        env = gym.make(version, **config)
        task = env.unwrapped.task
        env.reset(seed=3, options={"initial_speed": 12.0, "payload": 0.5})
        act = task.actuators[int(task.simulators.level[0])]
        h = task.sub_steps * task.dt
        rng = np.random.default_rng(1)
        residual, at_floor, done = [], [], False
        while not done:
            u = np.array([rng.uniform(-1.0, 0.2)], np.float32)
            _, _, term, trunc, info = env.step(u)
            done = term or trunc
            if done:
                break  # the last sub-interval may be shortened
            v0 = info["speed"] - info["acceleration"] * h
            net = info["drive_force"] - info["brake_force"] - act.resistance(np.array([v0]))[0]
            residual.append(act.mass * info["acceleration"] - net)
            at_floor.append(info["speed"] == 6.0)
        residual, at_floor = np.array(residual), np.array(at_floor)
        assert at_floor.sum() >= 3
        if version in V2_IDS:
            assert np.abs(residual).max() < 1e-6 * act.mass
        else:
            assert np.abs(residual[~at_floor]).max() < 1e-6 * act.mass
            assert np.all(residual[at_floor] > 1e3)  # N: the brakes applied at the floor


def test_v1_with_release_is_v2_and_v2_with_clip_is_v1():
    """One engine: the key, not the id, decides (the other keys being the defaults)."""
    a, _ = full_brake("vbi/Braking-v1", speed_floor="release")
    b, _ = full_brake("vbi/Braking-v2")
    c, _ = full_brake("vbi/Braking-v2", speed_floor="clip")
    d, _ = full_brake("vbi/Braking-v1")
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
        np.testing.assert_array_equal(c[key], d[key])


def test_v2_vector_env_rows_equal_single_envs_at_the_floor():
    n = 3
    config = {**FAST_V1, "min_speed": 6.0, "approach_length": 80.0}
    venv = gym.make_vec("vbi/Braking-v2", n, vectorization_mode="vector_entry_point", **config)
    venv.reset(seed=40)
    singles = [gym.make("vbi/Braking-v2", **config) for _ in range(n)]
    for i, env in enumerate(singles):
        env.reset(seed=40 + i)
    u = np.full((n, 1), -1.0, np.float32)
    seen = 0
    for _ in range(40):
        _, _, term, trunc, info = venv.step(u)
        for i, env in enumerate(singles):
            single = env.step(u[i])[4]
            assert info["speed"][i] == single["speed"]
            assert info["brake_force"][i] == single["brake_force"]
            seen += int(single["speed"] == 6.0)
        if (term | trunc).any():
            break
    assert seen >= n
