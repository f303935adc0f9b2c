"""The native vector envs: sub-env i == a single env seeded s + i; autoreset modes; info."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST, IDS, V0_CONTROL_IDS, action_sequence
from gymnasium.vector import AutoresetMode

from vbi_env.envs.spec import BRAKING_ID, CROSSING_ID, SPEED_CONTROL_ID
from vbi_env.envs.vector import VBIVectorEnv

RTOL = 1e-10


def make_vec(env_id, n, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def single_reference(env_id, seed, actions, mode, **cfg):
    """What sub-env with ``seed`` must return at each vector step (Gymnasium's semantics)."""
    env = gym.make(env_id, **cfg)
    obs, info = env.reset(seed=seed)
    out, done = [], False
    for a in actions:
        if done and mode == AutoresetMode.NEXT_STEP:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info, None))
            done = False
            continue
        obs, reward, terminated, truncated, info = env.step(a)
        final = None
        done = terminated or truncated
        if done and mode == AutoresetMode.SAME_STEP:
            final = (obs, info)
            obs, info = env.reset()
            done = False
        out.append((obs, reward, terminated, truncated, info, final))
    return out


def assert_close_info(vinfo, i, info, keys=None):
    for key in keys or info:
        np.testing.assert_allclose(vinfo[key][i], info[key], rtol=RTOL, atol=1e-12, err_msg=key)
        assert vinfo[f"_{key}"][i]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_sub_env_i_equals_single_env_seeded_s_plus_i(env_id, mode):
    n, steps, seed = 3, 45, 20
    actions = action_sequence(env_id, steps, num_envs=n, seed=1)
    venv = make_vec(env_id, n, autoreset_mode=mode, **FAST)
    assert isinstance(venv, VBIVectorEnv)
    assert venv.metadata["autoreset_mode"] == mode
    obs, info = venv.reset(seed=seed)
    trace = [venv.step(a) for a in actions]
    episodes = 0
    for i in range(n):
        env = gym.make(env_id, **FAST)
        obs_i, info_i = env.reset(seed=seed + i)
        np.testing.assert_allclose(obs[i], obs_i, rtol=RTOL)
        assert_close_info(info, i, info_i)
        ref = single_reference(env_id, seed + i, actions[:, i], mode, **FAST)
        for k, (r, v) in enumerate(zip(ref, trace, strict=True)):
            np.testing.assert_allclose(v[0][i], r[0], rtol=1e-6, atol=1e-6, err_msg=f"step {k}")
            np.testing.assert_allclose(v[1][i], r[1], rtol=RTOL, atol=1e-12)
            assert (v[2][i], v[3][i]) == (r[2], r[3]), (k, i)
            assert_close_info(v[4], i, r[4])
            if r[5] is not None:
                episodes += 1
                assert v[4]["_final_obs"][i] and v[4]["_final_info"][i]
                np.testing.assert_allclose(v[4]["final_obs"][i], r[5][0], rtol=1e-6, atol=1e-6)
                final_info = v[4]["final_info"]
                for key in r[5][1]:
                    np.testing.assert_allclose(final_info[key][i], r[5][1][key], rtol=RTOL)
                    assert final_info[f"_{key}"][i]
            if r[2] or r[3]:
                episodes += mode == AutoresetMode.NEXT_STEP
    assert episodes >= n  # every sub-env finished at least one episode


def test_observations_agree_to_float32_rounding_before_scaling():
    """The float64 states behind the observations agree to ~1e-10 (obs are float32)."""
    env_id, n = SPEED_CONTROL_ID, 3
    actions = action_sequence(env_id, 8, num_envs=n)
    venv = make_vec(env_id, n, **FAST)
    venv.reset(seed=0)
    singles = [gym.make(env_id, **FAST).unwrapped for _ in range(n)]
    for i, env in enumerate(singles):
        env.reset(seed=i)
    for a in actions:
        venv.step(a)
        for i, env in enumerate(singles):
            env.step(a[i])
            np.testing.assert_allclose(
                venv.unwrapped.task.sim.s[i], env.task.sim.s[0], rtol=1e-10, atol=1e-13
            )


def test_seed_list_and_unseeded_rows():
    env_id = SPEED_CONTROL_ID
    venv = make_vec(env_id, 3, **FAST)
    obs, _ = venv.reset(seed=[9, 4, 7])
    for i, s in enumerate([9, 4, 7]):
        np.testing.assert_allclose(obs[i], gym.make(env_id, **FAST).reset(seed=s)[0], rtol=RTOL)
    assert venv.unwrapped.np_random_seed == (9, 4, 7)
    obs2, _ = venv.reset(seed=[9, None, None])
    np.testing.assert_array_equal(obs2[0], obs[0])
    with pytest.raises(ValueError, match="num_envs"):
        venv.reset(seed=[1, 2])


@pytest.mark.parametrize("env_id", V0_CONTROL_IDS)
def test_disabled_autoreset_with_reset_mask(env_id):
    n = 3
    venv = make_vec(env_id, n, autoreset_mode=AutoresetMode.DISABLED, **FAST)
    obs, _ = venv.reset(seed=0)
    envs = [gym.make(env_id, **FAST) for _ in range(n)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    actions = action_sequence(env_id, 60, num_envs=n, seed=3)
    resets = 0
    for a in actions:
        obs, _, terminated, truncated, info = venv.step(a)
        for i, env in enumerate(envs):
            o, _, te, tr, _ = env.step(a[i])
            np.testing.assert_allclose(obs[i], o, rtol=1e-6, atol=1e-6)
            assert (terminated[i], truncated[i]) == (te, tr)
        done = terminated | truncated
        if done.any():
            obs, info = venv.reset(options={"reset_mask": done})
            assert np.array_equal(info["_time"], done)
            for i in np.flatnonzero(done):
                np.testing.assert_allclose(obs[i], envs[i].reset()[0], rtol=1e-6, atol=1e-6)
                resets += 1
    assert resets >= n


def test_vector_info_layout_and_fresh_arrays():
    env_id, n = BRAKING_ID, 4
    venv = make_vec(env_id, n, **FAST)
    obs0, info0 = venv.reset(seed=1)
    obs1, rew, term, trunc, info1 = venv.step(action_sequence(env_id, 1, num_envs=n)[0])
    assert obs1.shape == (n, *venv.single_observation_space.shape) and obs1.dtype == np.float32
    assert rew.shape == term.shape == trunc.shape == (n,)
    assert venv.observation_space.contains(obs1)
    for key in ("time", "position", "speed", "daf", "im", "lift_off", "reward_target"):
        assert info1[key].shape == (n,) and info1[f"_{key}"].all()
    assert info1["daf_monitors"].shape == (n, venv.unwrapped.task.model.n_monitor)
    for a, b in [(obs0, obs1)] + [(info0[k], info1[k]) for k in info0]:
        assert not np.shares_memory(a, b)
    obs2 = venv.step(action_sequence(env_id, 1, num_envs=n, seed=5)[0])[0]
    assert not np.shares_memory(obs1, obs2)
    np.testing.assert_array_equal(info1["time"], np.full(n, 0.2))


@pytest.mark.parametrize("env_id", IDS)
def test_vector_action_validation(env_id):
    venv = make_vec(env_id, 2, **FAST)
    venv.reset(seed=0)
    bad = [np.zeros((3,)), np.zeros((2, 2)), "x"]
    if env_id != CROSSING_ID:
        bad += [np.array([[np.nan], [0.0]]), np.array([np.inf, 0.0])]
    else:
        bad += [np.array([1, 0])]
    for a in bad:
        with pytest.raises(ValueError, match="actions"):
            venv.step(a)


def test_crossing_lock_step_batch_equals_simulate():
    """Crossing-v0's vector env is the Monte Carlo batch of vbi_env.simulate."""
    import vbi_env

    n = 4
    venv = make_vec(CROSSING_ID, n, road="B", approach_length=2.0)
    venv.reset(seed=100)
    while True:
        *_, terminated, truncated, info = venv.step(np.zeros(n, dtype=np.int64))
        if terminated.any():
            break
    assert terminated.all() and not truncated.any()
    ref = vbi_env.simulate(road="B", approach_length=2.0, seeds=range(100, 100 + n), record=())
    np.testing.assert_allclose(info["daf"], ref.daf, rtol=1e-12)
    np.testing.assert_allclose(
        info["max_dynamic_deflection"], ref.max_dynamic_deflection[:, 0], rtol=1e-12
    )


def test_time_limits_truncate():
    venv = make_vec(SPEED_CONTROL_ID, 2, max_episode_steps=3, **FAST)
    venv.reset(seed=0)
    flags = [venv.step(np.zeros((2, 1)))[3] for _ in range(4)]
    assert [f.tolist() for f in flags] == [
        [False, False],
        [False, False],
        [True, True],
        [False, False],
    ]
    env = gym.make(BRAKING_ID, max_episode_steps=2, **FAST)
    env.reset(seed=0)
    assert [env.step(np.zeros(1))[3] for _ in range(2)] == [False, True]
