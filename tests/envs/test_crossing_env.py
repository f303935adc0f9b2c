"""vbi/Crossing-v0: equals vbi_env.simulate; episode end; observation layout; bad input."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST

import vbi_env
from vbi_env.core import Simulator, plan_crossing
from vbi_env.envs.spec import BRAKING_ID, CROSSING_ID, SPEED_CONTROL_ID


def run_to_end(env, seed):
    obs, info = env.reset(seed=seed)
    steps = [(obs, 0.0, False, False, info)]
    while True:
        obs, reward, terminated, truncated, info = env.step(0)
        steps.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            return steps


@pytest.mark.parametrize(
    "cfg",
    [
        {},
        {"road": "B", "approach_length": 4.0, "tail_time": 0.35, "decision_interval": 0.07},
        {"road": {"class": "C", "harmonics": 200}, "speed": 17.0, "monitor": [11.175, 30.0]},
    ],
)
def test_final_daf_equals_simulate(cfg):
    seed = 8
    steps = run_to_end(gym.make(CROSSING_ID, **cfg), seed)
    final = steps[-1][4]
    sim_kw = {k: v for k, v in cfg.items() if k != "decision_interval"}
    ref = vbi_env.simulate(seeds=[seed], record=(), **sim_kw)
    assert final["daf"] == ref.daf[0]  # the same physics, bit for bit
    assert final["im"] == ref.im[0]
    assert final["max_dynamic_deflection"] == ref.max_dynamic_deflection[0, 0]
    assert final["max_static_deflection"] == ref.max_static_deflection[0, 0]
    assert final["lift_off"] == bool(ref.lift_off[0])
    np.testing.assert_array_equal(final["daf_monitors"], ref.daf_all[0])
    assert all(r == 0.0 for _, r, *_ in steps)
    assert steps[-1][2] and not steps[-1][3]
    assert not any(s[2] or s[3] for s in steps[:-1])


def test_last_step_is_shortened_to_end_exactly_at_the_crossings_end():
    cfg = {**FAST, "tail_time": 0.13, "decision_interval": 0.3}
    env = gym.make(CROSSING_ID, **cfg)
    steps = run_to_end(env, 0)
    model = env.unwrapped.task.model
    road = env.unwrapped.task.road_model
    n = plan_crossing(model, road, speed=10.0, approach_length=5.0, tail_time=0.13).steps
    times = [s[4]["time"] for s in steps]
    assert len(steps) - 1 == math.ceil(n / 300)
    assert times[-1] == pytest.approx(n * 1e-3, abs=1e-12)
    assert np.allclose(np.diff(times)[:-1], 0.3)
    assert 0 < times[-1] - times[-2] < 0.3
    # the last axle has left the deck: front axle beyond deck length + truck length
    assert steps[-1][4]["position"] >= model.bridge.length + model.vehicle.length


def test_observation_layout_and_info_before_the_bridge():
    env = gym.make(CROSSING_ID, **FAST)
    obs, info = env.reset(seed=1)
    task = env.unwrapped.task
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
    assert obs[-2] == pytest.approx(-5.0 / 22.35) and obs[-1] == pytest.approx(1.0)
    assert info["daf"] == 1.0 and info["im"] == 0.0  # no static response yet
    obs, _, _, _, info = env.step(0)  # front axle at -3 m, still off the deck
    assert info["position"] == pytest.approx(-3.0) and info["daf"] == 1.0
    for _ in range(5):
        obs, _, _, _, info = env.step(0)
    defl, _ = task.sim.deck_state()
    n_mon = task.model.n_monitor
    np.testing.assert_allclose(obs[:n_mon], defl[0] / task.deflection_scale, rtol=1e-6)
    assert np.max(np.abs(obs)) < 20  # scaled to order one
    assert info["daf"] != 1.0 and info["max_static_deflection"] > 0


@pytest.mark.parametrize("good", [0, np.int64(0), np.array(0), np.array([0]), None])
def test_the_noop_action(good):
    env = gym.make(CROSSING_ID, **FAST).unwrapped
    env.reset(seed=0)
    assert env.step(good)[4]["time"] == pytest.approx(0.2)


@pytest.mark.parametrize("bad", [1, -1, 0.5, np.nan, np.inf, [0, 0], "0", np.zeros((1, 1))])
def test_bad_actions_raise_value_error(bad):
    env = gym.make(CROSSING_ID, **FAST).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(bad)


def test_max_episode_time_truncates():
    env = gym.make(CROSSING_ID, **FAST, max_episode_time=1.0)
    steps = run_to_end(env, 0)
    assert steps[-1][3] and not steps[-1][2]
    assert steps[-1][4]["time"] == pytest.approx(1.0)


def test_stepping_after_the_end_warns_and_stays_put():
    env = gym.make(CROSSING_ID, **FAST).unwrapped
    steps = run_to_end(env, 0)
    with pytest.warns(UserWarning, match="after the episode ended"):
        obs, _, terminated, _, info = env.step(0)
    np.testing.assert_array_equal(obs, steps[-1][0])
    assert terminated and info["time"] == steps[-1][4]["time"]


def _failing_advance(monkeypatch, rows, on_call):
    """Corrupt the core's carried state of ``rows`` just before the ``on_call``-th advance, so
    that the core itself detects the blow-up and raises NonFiniteStateError."""
    original = Simulator.advance
    calls = {"n": 0}

    def advance(self, m_steps, accel=None, record=frozenset(), rows_=None, **kw):
        calls["n"] += 1
        if calls["n"] == on_call:
            self.w_prev[rows, 0] = np.nan
        return original(self, m_steps, accel=accel, record=record, **kw)

    monkeypatch.setattr(Simulator, "advance", advance)


def test_numerical_failure_truncates_with_the_last_finite_observation(monkeypatch):
    env = gym.make(SPEED_CONTROL_ID, **FAST).unwrapped
    env.reset(seed=0)
    for _ in range(3):
        obs_before, *_ = env.step(np.array([0.5]))
    _failing_advance(monkeypatch, [0], on_call=1)
    obs, reward, terminated, truncated, info = env.step(np.array([0.5]))
    assert truncated and not terminated and reward == 0.0
    assert "NonFiniteStateError" in info["numerical_error"]
    np.testing.assert_array_equal(obs, obs_before)
    assert np.all(np.isfinite(obs))


def test_numerical_failure_in_a_vector_env_spares_the_other_rows(monkeypatch):
    env_id, n = SPEED_CONTROL_ID, 3
    actions = np.full((6, n, 1), 0.5, dtype=np.float32)
    ref = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **FAST)
    ref.reset(seed=0)
    ref_steps = [ref.step(a) for a in actions]
    venv = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **FAST)
    venv.reset(seed=0)
    for a in actions[:3]:
        venv.step(a)
    _failing_advance(monkeypatch, [1], on_call=1)
    obs, _, _, truncated, info = venv.step(actions[3])
    assert truncated.tolist() == [False, True, False]
    assert info["_numerical_error"].tolist() == [False, True, False]
    np.testing.assert_array_equal(obs[1], ref_steps[2][0][1])  # frozen at the last finite state
    for i in (0, 2):  # the others are unaffected
        np.testing.assert_allclose(obs[i], ref_steps[3][0][i], rtol=1e-6)
    obs, *_ = venv.step(actions[4])  # NEXT_STEP: row 1 starts a new episode
    assert obs[1][-2] == pytest.approx(-5.0 / 22.35)


def test_numerical_failure_in_same_step_mode_goes_to_final_info(monkeypatch):
    n = 2
    venv = gym.make_vec(
        BRAKING_ID,
        n,
        vectorization_mode="vector_entry_point",
        autoreset_mode="SameStep",
        **FAST,
    )
    venv.reset(seed=0)
    venv.step(np.zeros((n, 1)))
    _failing_advance(monkeypatch, [0], on_call=1)
    obs, _, _, truncated, info = venv.step(np.zeros((n, 1)))
    assert truncated.tolist() == [True, False]
    assert info["_final_info"].tolist() == [True, False]
    assert info["final_info"]["_numerical_error"].tolist() == [True, False]
    assert "NonFiniteStateError" in info["final_info"]["numerical_error"][0]
    assert "numerical_error" not in info  # the returned info is the new episode's (healthy)
    assert obs[0][-2] == pytest.approx(-5.0 / 22.35) and info["time"][0] == 0.0
