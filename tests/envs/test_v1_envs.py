"""The v1 ids: registration, checkers, vector env == single envs seed for seed, actions, options."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from envs_support import UNBOUNDED_BOX
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import vbi_env  # noqa: F401  (registers the ids)
from vbi_env.envs.actuator_config import ROAD_CLASSES
from vbi_env.envs.spec import ENV_DEFINITIONS, V0_CONTROL_IDS, V0_IDS, V1_IDS
from vbi_env.envs.vector import VBIVectorEnv

pytestmark = pytest.mark.filterwarnings(UNBOUNDED_BOX)

#: one 22.35 m span, 5 m of approach, 0.2 s per step, 64 harmonics: short v1 episodes that still
#: draw every road class and payload level
FAST_V1 = {
    "bridge": "simply-supported",
    "approach_length": 5.0,
    "decision_interval": 0.2,
    "road": {"class": "A", "harmonics": 64},
}
RTOL = 1e-10


def make_vec(env_id, n, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def test_v1_ids_are_registered_beside_the_frozen_v0_suite():
    assert V1_IDS == ("vbi/SpeedControl-v1", "vbi/Braking-v1")
    assert V0_IDS == ("vbi/Crossing-v0", "vbi/SpeedControl-v0", "vbi/Braking-v0")
    assert V0_CONTROL_IDS == ("vbi/SpeedControl-v0", "vbi/Braking-v0")
    for env_id in V1_IDS:
        spec = gym.registry[env_id]
        assert spec.entry_point == ENV_DEFINITIONS[env_id].entry_point
        assert spec.vector_entry_point == ENV_DEFINITIONS[env_id].vector_entry_point
        assert ENV_DEFINITIONS[env_id].control == "actuator"
        env = gym.make(env_id)
        assert env.unwrapped.config.vehicle.name == "foton-dumper-rigid"
        assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)


@pytest.mark.parametrize("env_id", V1_IDS)
@pytest.mark.parametrize("observation", ["full", "onboard"])
def test_gymnasium_check_env(env_id, observation, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make(env_id, observation=observation, **FAST_V1)
    with pytest.warns(UserWarning, match="needs a display"):
        check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", V1_IDS)
def test_gymnasium_check_env_with_defaults(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", V1_IDS)
def test_sb3_check_env_and_adapter(env_id):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from vbi_env.envs.sb3 import make_sb3_vec_env

    env = gym.make(env_id, **FAST_V1)
    sb3_check_env(env, warn=True)
    venv = make_sb3_vec_env(env_id, n_envs=2, seed=3, monitor=False, **FAST_V1)
    obs = venv.reset()
    np.testing.assert_array_equal(obs, make_vec(env_id, 2, **FAST_V1).reset(seed=3)[0])
    dones_seen = False
    for _ in range(30):
        obs, rewards, dones, _ = venv.step(np.ones((2, 1), dtype=np.float32))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
        dones_seen |= bool(dones.any())
    assert dones_seen


def _close(a, b, key):
    if isinstance(a, str) or (isinstance(a, np.ndarray) and a.dtype == object):
        assert np.array_equal(np.asarray(a), np.asarray(b)), key
    else:
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=1e-12, err_msg=key)


def _single_trace(env_id, seed, actions, mode, cfg):
    env = gym.make(env_id, **cfg)
    obs, info = env.reset(seed=seed)
    out, done = [], False
    for a in actions:
        if done and mode == AutoresetMode.NEXT_STEP:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
            done = False
            continue
        obs, reward, terminated, truncated, info = env.step(a)
        done = terminated or truncated
        if done and mode == AutoresetMode.SAME_STEP:
            obs, info = env.reset()
            done = False
        out.append((obs, reward, terminated, truncated, info))
    return (env.unwrapped.task, out)


@pytest.mark.parametrize("env_id", V1_IDS)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("observation", ["full", "onboard", "preview"])
def test_sub_env_i_equals_single_env_seeded_s_plus_i(env_id, mode, observation):
    """Random actions, every autoreset, sensor noise on: row i is the single env of seed s + i."""
    n, steps, seed = 3, 40, 11
    cfg = {**FAST_V1, "observation": observation, "sensor_noise": 0.1}
    actions = np.random.default_rng(2).uniform(-1.2, 1.2, size=(steps, n, 1)).astype(np.float32)
    venv = make_vec(env_id, n, autoreset_mode=mode, **cfg)
    assert isinstance(venv, VBIVectorEnv)
    obs, info = venv.reset(seed=seed)
    trace = [venv.step(a) for a in actions]
    ends = 0
    payloads = set()
    for i in range(n):
        _, ref = _single_trace(env_id, seed + i, actions[:, i], mode, cfg)
        env = gym.make(env_id, **cfg)
        obs_i, info_i = env.reset(seed=seed + i)
        np.testing.assert_allclose(obs[i], obs_i, rtol=1e-6, atol=1e-6)
        for key in info_i:
            _close(info[key][i], info_i[key], key)
        for k, (r, v) in enumerate(zip(ref, trace, strict=True)):
            np.testing.assert_allclose(v[0][i], r[0], rtol=1e-6, atol=1e-6, err_msg=f"step {k}")
            np.testing.assert_allclose(v[1][i], r[1], rtol=RTOL, atol=1e-12)
            assert (v[2][i], v[3][i]) == (r[2], r[3]), (k, i)
            for key in r[4]:
                _close(v[4][key][i], r[4][key], key)
                payloads.add(float(r[4]["payload"]))
            ends += bool(r[2] or r[3])
    assert ends >= n  # every sub-env finished at least one episode
    assert len(payloads) >= 2  # episodes on different payload levels shared the batch


@pytest.mark.parametrize("env_id", V1_IDS)
def test_action_map_neutral_point_and_clipping(env_id):
    env = gym.make(env_id, **FAST_V1).unwrapped
    amap = env.action_map
    c = env.config
    assert amap.control == "actuator"
    np.testing.assert_allclose(
        amap.to_acceleration([-1.0, -0.5, 0.0, 0.5, 1.0]),
        [
            -c.max_deceleration,
            -0.5 * c.max_deceleration,
            0.0,
            0.5 * c.max_acceleration,
            c.max_acceleration,
        ],
    )
    np.testing.assert_allclose(
        amap.to_action(amap.to_acceleration([-0.7, 0.0, 0.3])), [-0.7, 0.0, 0.3], rtol=1e-6
    )
    env.reset(seed=0)
    _, _, _, _, clipped = env.step(np.array([5.0], dtype=np.float32))
    env.reset(seed=0)
    _, _, _, _, full = env.step(np.array([1.0], dtype=np.float32))
    assert clipped["acceleration_command"] == full["acceleration_command"] == c.max_acceleration
    assert clipped["speed"] == full["speed"]
    for bad in (np.array([np.nan], np.float32), np.array([np.inf]), np.zeros((2,)), "1", [[0.1]]):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)


def test_no_command_holds_the_speed_through_the_actuator():
    """u = 0 requests no acceleration: on a smooth road the speed stays put (rolling resistance
    balanced by the drive force); full brake decelerates after the lag and jerk limit."""
    env = gym.make("vbi/SpeedControl-v1", **FAST_V1, road_classes=["smooth"]).unwrapped
    env.reset(seed=1, options={"initial_speed": 10.0})
    for _ in range(5):
        _, _, _, _, info = env.step(np.zeros(1, np.float32))
    assert info["speed"] == pytest.approx(10.0, abs=1e-9)
    assert info["acceleration"] == pytest.approx(0.0, abs=1e-12)
    env.reset(seed=1, options={"initial_speed": 10.0})
    accelerations = []
    for _ in range(10):
        _, _, _, _, info = env.step(-np.ones(1, np.float32))
        accelerations.append(info["acceleration"])
    # jerk limit 5 m/s^3: after one 0.2 s step the deceleration is at most 1 m/s^2
    assert -1.0 - 1e-9 <= accelerations[0] < 0.0
    assert np.all(np.diff(accelerations) <= 1e-12)  # builds up monotonically
    assert accelerations[-1] < -2.0  # towards the 3 m/s^2 requested


@pytest.mark.parametrize("env_id", V1_IDS)
def test_reset_options_pin_the_draws_and_keep_the_rest(env_id):
    env = gym.make(env_id, **FAST_V1)
    _, free = env.reset(seed=4)
    _, pinned = env.reset(seed=4, options={"road": "C", "payload": 1.0, "initial_speed": 12.0})
    # the road class is a numeric info entry: its index in ROAD_CLASSES (RL clients need numbers)
    assert ROAD_CLASSES[pinned["road_class_index"]] == "C" and pinned["payload"] == 1.0
    assert "road_class" not in pinned and isinstance(pinned["road_class_index"], int)
    assert pinned["speed"] == 12.0
    _, only_speed = env.reset(seed=4, options={"initial_speed": 12.0})
    assert only_speed["road_class_index"] == free["road_class_index"]
    assert only_speed["payload"] == free["payload"]
    # the vector env: one value for all, or one per sub-env
    venv = make_vec(env_id, 2, **FAST_V1)
    _, info = venv.reset(seed=0, options={"payload": [0.0, 1.0], "road": "B"})
    assert info["payload"].tolist() == [0.0, 1.0]
    assert info["road_class_index"].tolist() == [ROAD_CLASSES.index("B")] * 2
    assert info["road_class_index"].dtype == np.int64
    assert info["vehicle_mass"][1] - info["vehicle_mass"][0] == pytest.approx(13000.0)


@pytest.mark.parametrize(
    "options, match",
    [
        ({"road": "Z"}, "options\\['road'\\]"),
        ({"road": 3}, "options\\['road'\\]"),
        ({"payload": 0.3}, "payload_levels"),
        ({"payload": True}, "options\\['payload'\\]"),
        ({"payload": "1"}, "options\\['payload'\\]"),
        ({"initial_speed": 30.0}, "min_speed, max_speed"),
        ({"initial_speed": float("nan")}, "initial_speed"),
        ({"initial_speed": "fast"}, "initial_speed"),
        ({"weather": "rain"}, "weather"),
        ({"payload": [0.0, 1.0, 0.5]}, "one value per sub-env"),
    ],
)
def test_bad_reset_options(options, match):
    env = gym.make("vbi/SpeedControl-v1", **FAST_V1)
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


def test_v0_ids_still_take_no_reset_options():
    env = gym.make("vbi/SpeedControl-v0", bridge="simply-supported")
    with pytest.raises(ValueError, match="this env takes no options"):
        env.reset(options={"road": "C"})


@pytest.mark.parametrize(
    "vehicle, extra",
    [
        ("two-axle-truck", {}),
        ("hs20-44", {"payload_levels": [1.0]}),
        # on the numpy integrators: the suite compiles no kernel variant for five axles
        (
            "five-axle-semitrailer",
            {"payload_levels": [1.0], "observation": "onboard", "backend": "numpy"},
        ),
    ],
)
def test_other_library_vehicles_run(vehicle, extra):
    env = gym.make("vbi/Braking-v1", vehicle=vehicle, **FAST_V1, **extra)
    obs, info = env.reset(seed=0)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(np.array([-0.5], np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        done = terminated or truncated
    assert terminated and info["daf"] > 1.0


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_pickle_and_deepcopy_continue_identically(how):
    import copy
    import pickle

    env = gym.make("vbi/SpeedControl-v1", **FAST_V1, sensor_noise=0.1).unwrapped
    env.reset(seed=9)
    for _ in range(3):
        env.step(np.array([0.5], np.float32))
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    for u in (1.0, -1.0, 0.2):
        a = env.step(np.array([u], np.float32))
        b = clone.step(np.array([u], np.float32))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]
