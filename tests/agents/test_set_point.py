"""agents.set_point: the set-point action holds at the current speed, is the oracle's speed-hold
controller, and a constant set point is the benchmark's constant-speed reference."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agents.experts import hold_action
from agents.oracle import HOLD_TIME, SpeedProfiles
from agents.rollout_v1 import policy_controller, run_batch
from agents.set_point import (
    SET_POINT_RANGES,
    SetPointController,
    action_of_set_point,
    set_point_of_action,
    set_point_policy,
    set_point_range,
    set_point_vec_env,
)
from agents.suite_v1 import episode_seeds, task_id
from vbi_env.envs.observation import SPEED_SCALE
from vbi_env.envs.sb3 import make_sb3_vec_env

TASKS = [("speed-control", "full"), ("braking", "onboard")]


def _env(task: str, observation: str, n: int = 3):
    return gym.make_vec(
        task_id(task), num_envs=n, vectorization_mode="vector_entry_point", observation=observation
    )


def _controller(task: str, observation: str) -> SetPointController:
    env = _env(task, observation, 1)
    try:
        return SetPointController.of_env(env, set_point_range(task))
    finally:
        env.close()


@pytest.mark.parametrize(("task", "observation"), TASKS)
def test_the_speed_is_read_from_the_observation(task, observation):
    env = _env(task, observation)
    try:
        obs, info = env.reset(seed=[1, 2, 3])
        c = SetPointController.of_env(env, set_point_range(task))
        assert c.speed_index == obs.shape[1] - 1 and c.speed_scale == SPEED_SCALE
        np.testing.assert_allclose(c.speed(obs), info["speed"], rtol=1e-6)
    finally:
        env.close()


@pytest.mark.parametrize(("task", "observation"), TASKS)
def test_a_set_point_at_the_current_speed_holds(task, observation):
    c = _controller(task, observation)
    lo, hi = set_point_range(task)
    speeds = np.linspace(lo + 0.5, hi - 0.5, 7)
    obs = np.zeros((7, c.speed_index + 1), dtype=np.float32)
    obs[:, c.speed_index] = speeds / SPEED_SCALE
    observed = c.speed(obs)  # the float32 observation's speed
    u = c(action_of_set_point(observed, (lo, hi)).reshape(-1, 1), obs)
    assert u.shape == (7, 1) and u.dtype == np.float32
    np.testing.assert_allclose(u, 0.0, atol=1e-12)


@pytest.mark.parametrize(("task", "observation"), TASKS)
def test_the_action_is_the_oracle_controller_output(task, observation):
    """SetPointController at the exact speed = SpeedProfiles' control (same float operations)."""
    env = _env(task, observation, 5)
    try:
        obs, info = env.reset(seed=[4, 5, 6, 7, 8])
        lo, hi = set_point_range(task)
        v_set = np.array([lo, 0.3 * lo + 0.7 * hi, 9.0, 12.5, hi])
        oracle = SpeedProfiles(v_set[:, None])(env)
        mine = SetPointController.of_env(env, (lo, hi))
        exact = obs.astype(np.float64)
        exact[:, mine.speed_index] = info["speed"] / SPEED_SCALE
        for _ in range(3):
            expected = oracle(obs, info)
            got = mine(action_of_set_point(v_set, (lo, hi)), exact)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-7)  # float32 output
            manual = env.action_map.to_action((v_set - info["speed"]) / HOLD_TIME)
            np.testing.assert_allclose(got[:, 0], manual, atol=1e-7)
            obs, _, _, _, info = env.step(expected.astype(np.float32))
            exact = obs.astype(np.float64)
            exact[:, mine.speed_index] = info["speed"] / SPEED_SCALE
        assert np.any(np.abs(expected) > 0.05)  # the controller acted
    finally:
        env.close()


@pytest.mark.parametrize(("task", "observation"), TASKS)
def test_a_constant_set_point_is_the_constant_speed_reference(task, observation):
    seeds = episode_seeds("validation", "A", 2) + episode_seeds("validation", "D", 2)
    roads = ["A", "A", "D", "D"]
    bounds = set_point_range(task)
    v = {"speed-control": 11.0, "braking": 7.0}[task]
    s = float(action_of_set_point(v, bounds))
    config = {"observation": observation}
    reference = run_batch(task, seeds, roads, SpeedProfiles(np.full((4, 1), v)), config=config)

    class ExactSpeed:  # the set-point controller fed the exact speed of info (no float32 obs)
        needs_env = True

        def __call__(self, venv):
            c = SetPointController.of_env(venv, bounds)

            def control(obs, info):
                x = obs.astype(np.float64)
                x[:, c.speed_index] = info["speed"] / c.speed_scale
                return c(np.full((len(x), 1), s), x)

            return control

    exact = run_batch(task, seeds, roads, ExactSpeed(), config=config)
    np.testing.assert_allclose(exact["return"], reference["return"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(exact["steps"], reference["steps"])
    # the causal policy (speed from the float32 observation): the same up to its rounding
    policy = set_point_policy(lambda o: np.full((o.shape[0], 1), s), task, observation)
    observed = run_batch(task, seeds, roads, policy_controller(policy), config=config)
    np.testing.assert_allclose(observed["return"], reference["return"], rtol=0, atol=1e-5)
    np.testing.assert_array_equal(observed["steps"], reference["steps"])


def test_the_sb3_wrapper_steps_as_the_controller():
    task, n = "speed-control", 4
    plain = make_sb3_vec_env(task_id(task), n_envs=n, seed=11)
    wrapped = set_point_vec_env(make_sb3_vec_env(task_id(task), n_envs=n, seed=11), task)
    try:
        assert wrapped.action_space.shape == (1,)
        c = wrapped.controller
        obs_p, obs_w = plain.reset(), wrapped.reset()
        np.testing.assert_array_equal(obs_p, obs_w)
        rng = np.random.default_rng(0)
        for k in range(40):
            if k < 5:  # the set point at the observed speed: action 0
                s = action_of_set_point(c.speed(obs_w), c.bounds).reshape(-1, 1)
                np.testing.assert_allclose(c(s, obs_w), 0.0, atol=1e-12)
            else:
                s = rng.uniform(-1, 1, (n, 1))
            u = hold_action(
                set_point_of_action(s[:, 0], c.bounds), c.speed(obs_p), c.action_map
            ).reshape(-1, 1)
            obs_p, r_p, d_p, _ = plain.step(u.astype(np.float32))
            obs_w, r_w, d_w, _ = wrapped.step(s)
            np.testing.assert_array_equal(obs_p, obs_w)
            np.testing.assert_array_equal(r_p, r_w)
            np.testing.assert_array_equal(d_p, d_w)
    finally:
        plain.close()
        wrapped.close()


def test_the_ranges_and_bad_input():
    assert SET_POINT_RANGES == {"speed-control": (3.0, 20.0), "braking": (2.0, 16.0)}
    assert set_point_range("vbi/Braking-v1") == (2.0, 16.0)
    np.testing.assert_allclose(set_point_of_action([-1, 0, 1, 5], (3.0, 20.0)), [3, 11.5, 20, 20])
    np.testing.assert_allclose(action_of_set_point([3.0, 20.0], (3.0, 20.0)), [-1, 1])
    with pytest.raises(ValueError, match="task 'walk' is not a v1 task"):
        set_point_range("walk")
    with pytest.raises(ValueError, match=r"bounds = \(5, 4\) is not allowed"):
        set_point_range("braking", (5, 4))
    with pytest.raises(ValueError, match=r"speed = 21.0 is not allowed: .*\[3.0, 20.0\]"):
        action_of_set_point(21.0, (3.0, 20.0))
    c = _controller("braking", "onboard")
    with pytest.raises(ValueError, match=r"shape \(2, 2\) .* must be \(3, 1\)"):
        c(np.zeros((2, 2)), np.zeros((3, 9), dtype=np.float32))


def test_a_held_set_point_is_asked_every_hold_decisions():
    calls = []

    def policy(obs):
        calls.append(len(obs))
        return np.full((len(obs), 1), 0.5)

    p = set_point_policy(policy, "braking", "onboard", hold=3)
    obs = np.zeros((2, 9), dtype=np.float32)
    obs[:, -1] = 1.2  # 12 m/s
    for _ in range(7):
        p(obs)
    assert len(calls) == 3  # decisions 0, 3, 6
    p.reset(2)
    p(obs)
    p(obs[:1])  # another batch size: a new block
    assert len(calls) == 5
    with pytest.raises(ValueError, match="hold = 0 is not allowed"):
        set_point_policy(policy, "braking", "onboard", hold=0)


def test_the_sb3_wrapper_holds_a_set_point_over_a_block():
    """hold = 5: one wrapper step is five decisions of the controller, rewards summed."""
    task, n, hold = "braking", 3, 5
    plain = make_sb3_vec_env(task_id(task), n_envs=n, seed=21)
    wrapped = set_point_vec_env(make_sb3_vec_env(task_id(task), n_envs=n, seed=21), task, hold=hold)
    try:
        c = wrapped.controller
        obs_p, obs_w = plain.reset(), wrapped.reset()
        s = np.array([[-0.6], [0.0], [0.4]])
        ended = np.zeros(n, dtype=bool)
        for _ in range(40):
            total = np.zeros(n)
            block_end = np.zeros(n, dtype=bool)
            for _ in range(hold):
                u = c(s, obs_p)
                u[block_end] = 0.0
                obs_p, r, d, _ = plain.step(u)
                total[~block_end] += r[~block_end]
                block_end |= d
            obs_w, r_w, d_w, infos = wrapped.step(s)
            np.testing.assert_array_equal(obs_p, obs_w)
            np.testing.assert_allclose(r_w, total, rtol=1e-6)
            np.testing.assert_array_equal(d_w, block_end)
            for i in np.flatnonzero(d_w):
                assert "terminal_observation" in infos[i]
            ended |= d_w
        assert ended.all()  # every sub-env crossed within the 200 decisions
    finally:
        plain.close()
        wrapped.close()
