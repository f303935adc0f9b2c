"""Seeded determinism, reseeding, pickle and deepcopy of the single and vector envs."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST, IDS, action_sequence, assert_info_equal

from vbi_env.envs.spec import SPEED_CONTROL_ID


def run(env, seed, actions):
    """Observations, rewards, flags and infos of a rollout that resets after each episode."""
    obs, info = env.reset(seed=seed)
    trace = [(obs, info)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        trace.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            trace.append(env.reset())
    return trace


def assert_same(t1, t2):
    assert len(t1) == len(t2)
    for a, b in zip(t1, t2, strict=True):
        assert len(a) == len(b)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[0].dtype == np.float32
        assert_info_equal(a[-1], b[-1], exact=True)
        if len(a) == 5:
            assert a[1:4] == b[1:4]


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_gives_bit_identical_trajectories(env_id):
    actions = action_sequence(env_id, 40)
    t1 = run(gym.make(env_id, **FAST), 11, actions)
    t2 = run(gym.make(env_id, **FAST), 11, actions)
    assert_same(t1, t2)
    assert sum(1 for step in t1 if len(step) == 5 and (step[2] or step[3])) >= 1


@pytest.mark.parametrize("env_id", IDS)
def test_reseeding_reproduces_and_other_seeds_differ(env_id):
    env = gym.make(env_id, **FAST)
    actions = action_sequence(env_id, 12)
    first = run(env, 5, actions)
    again = run(env, 5, actions)
    assert_same(first, again)
    other = run(env, 6, actions)
    last = -1
    assert not np.array_equal(first[last][0], other[last][0])


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_pickle_and_deepcopy_continue_identically(env_id, how):
    env = gym.make(env_id, **FAST, render_mode="rgb_array")
    actions = action_sequence(env_id, 20)
    env.reset(seed=2)
    for a in actions[:6]:
        env.step(a)
    env.render()  # a renderer exists; copies rebuild it on demand
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    for a in actions[6:]:
        s1, s2 = env.step(a), clone.step(a)
        np.testing.assert_array_equal(s1[0], s2[0])
        assert s1[1:4] == s2[1:4]
        assert_info_equal(s1[4], s2[4])
        if s1[2] or s1[3]:
            break
    assert clone.render().shape == env.render().shape


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_vector_env_pickle_and_deepcopy(how):
    env_id = SPEED_CONTROL_ID
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **FAST)
    actions = action_sequence(env_id, 30, num_envs=3)
    venv.reset(seed=4)
    for a in actions[:5]:
        venv.step(a)
    clone = pickle.loads(pickle.dumps(venv)) if how == "pickle" else copy.deepcopy(venv)
    for a in actions[5:]:
        s1, s2 = venv.step(a), clone.step(a)
        for x, y in zip(s1[:4], s2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        assert_info_equal(s1[4], s2[4])  # every info entry (and its mask), bit for bit
