"""Baseline policies: every baseline on every env id, shapes, set points, bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agents.policies import (
    ConstantDeceleration,
    ConstantSpeed,
    RuleBased,
    TaskSpec,
)
from agents.registry import BASELINE_POLICIES, make_policy
from agents.rollout import run_episodes
from vbi_env.core.simulate import REPRODUCIBILITY_RTOL

CONTROL_IDS = ("vbi/SpeedControl-v0", "vbi/Braking-v0")
IDS = ("vbi/Crossing-v0", *CONTROL_IDS)


def _rollout(env, policy, seed=0):
    """One single-env episode; (positions, speeds, accelerations, last info)."""
    obs, info = env.reset(seed=seed)
    xs, vs, acc = [info["position"]], [info["speed"]], []
    while True:
        action = policy(obs)
        assert env.action_space.contains(action) or env.spec.id == "vbi/Crossing-v0"
        obs, _, terminated, truncated, info = env.step(action)
        xs.append(info["position"])
        vs.append(info["speed"])
        acc.append(info.get("acceleration", 0.0))
        if terminated or truncated:
            assert terminated and not truncated
            return np.array(xs), np.array(vs), np.array(acc), info


@pytest.mark.parametrize("env_id", CONTROL_IDS)
@pytest.mark.parametrize("name", [*BASELINE_POLICIES, "constant-speed-6.5"])
def test_every_baseline_runs_on_every_control_id(env_id, name):
    policy = make_policy(name, env_id)
    assert policy.name == name and policy.spec.env_id == env_id
    env = gym.make(env_id)
    xs, vs, _, info = _rollout(env, policy, seed=10_000)
    assert xs[-1] >= env.unwrapped.geometry.exit_position
    assert np.all(vs >= 2.0 - 1e-9)
    # batched through the native vector env: the single env's episode of the same seed (to
    # REPRODUCIBILITY_RTOL: a batch of 3; measured bitwise), all finite, none truncated
    eps = run_episodes(policy, env_id, [10_000, 10_001, 10_002])
    assert np.all(np.isfinite(eps["return"])) and not eps["truncated"].any()
    assert eps["daf"][0] == pytest.approx(info["daf"], rel=REPRODUCIBILITY_RTOL)
    assert eps["daf_max"][0] == pytest.approx(info["daf_monitors"].max(), rel=REPRODUCIBILITY_RTOL)
    assert eps["travel_time"][0] == pytest.approx(info["time"], abs=1e-9)
    # the primary monitor's DAF is one of the monitors'; measured over these policies and
    # seeds: 1.02 to 1.37 (a rough class-C road at 6.5 to 14 m/s)
    assert np.all(eps["daf_max"] >= eps["daf"]) and np.all((eps["daf"] > 0.95) & (eps["daf"] < 1.6))


@pytest.mark.parametrize("name", [*BASELINE_POLICIES, "ppo", "sac"])
def test_every_policy_is_the_no_op_on_crossing(name):
    policy = make_policy(name, "vbi/Crossing-v0", config={"approach_length": 0.0})
    env = gym.make("vbi/Crossing-v0")
    obs, _ = env.reset(seed=0)
    assert policy(obs) == 0 and policy(obs).shape == ()
    assert policy(np.stack([obs, obs])).tolist() == [0, 0]
    env.step(policy(obs))


@pytest.mark.parametrize("env_id", CONTROL_IDS)
def test_single_and_batched_observations_agree(env_id):
    venv = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=10_000)
    for name in BASELINE_POLICIES:
        policy = make_policy(name, venv)  # built from the env object
        batch = policy(obs)
        assert batch.shape == (4, 1) and batch.dtype == np.float32
        assert np.all(np.abs(batch) <= 1.0)
        for i in range(4):
            single = policy(obs[i])
            assert single.shape == (1,)
            np.testing.assert_array_equal(single, batch[i])


def test_the_spec_maps_accelerations_with_the_envs_action_map():
    sc = TaskSpec.from_env("vbi/SpeedControl-v0")
    assert sc.action_map == gym.make("vbi/SpeedControl-v0").unwrapped.action_map
    u = sc.action_map.to_action(np.array([-3.0, 0.0, 1.5, 10.0]))
    np.testing.assert_allclose(u, [-1.0, 1.0 / 3.0, 1.0, 1.0], atol=1e-7)
    # the env's own map (its command before the speed clip) takes the actions back
    np.testing.assert_allclose(sc.action_map.to_acceleration(u[:3]), [-3.0, 0.0, 1.5], atol=1e-6)
    br = TaskSpec.from_env("vbi/Braking-v0")
    u = br.action_map.to_action(np.array([-5.0, -2.5, 0.0, 1.0]))
    np.testing.assert_allclose(u, [1.0, 0.0, -1.0, -1.0])
    assert br.target_speed == 8.0 and br.target_position == pytest.approx(46.1)
    assert sc.speed_limit == pytest.approx(50 / 3.6) and sc.target_position is None


def test_the_spec_is_read_from_every_kind_of_env():
    config = {"approach_length": 12.0}
    ref = TaskSpec.from_env("vbi/Braking-v0", config)
    assert ref.geometry.start_position == -12.0 and ref.decision_interval == 0.1
    single = gym.make("vbi/Braking-v0", **config)
    venv = gym.make_vec(
        "vbi/Braking-v0", num_envs=2, vectorization_mode="vector_entry_point", **config
    )
    envs = [single, gym.wrappers.RecordEpisodeStatistics(single), venv]
    envs.append(gym.wrappers.vector.RecordEpisodeStatistics(venv))
    try:
        from stable_baselines3.common.vec_env import VecNormalize

        from vbi_env.envs.sb3 import make_sb3_vec_env

        envs.append(VecNormalize(make_sb3_vec_env("vbi/Braking-v0", n_envs=2, **config)))
    except ImportError:  # pragma: no cover - SB3 is optional
        pass
    for env in envs:
        assert TaskSpec.from_env(env) == ref, env


def test_constant_speed_reaches_and_holds_its_set_point():
    env = gym.make("vbi/SpeedControl-v0")
    for v_set in (8.0, 10.0, 14.0):
        _, vs, acc, _ = _rollout(env, ConstantSpeed(env, v_set), seed=1)
        reached = np.flatnonzero(np.abs(vs - v_set) < 1e-4)
        assert reached.size and reached[0] < 60  # within 6 s (1.5 m/s^2 up, 3 m/s^2 down)
        np.testing.assert_allclose(vs[reached[0] :], v_set, atol=1e-4)
    # Braking-v0: full braking from the arrival speed down to the set point, then coasting
    env = gym.make("vbi/Braking-v0")
    _xs, vs, acc, info = _rollout(env, ConstantSpeed(env, 8.0), seed=1)
    assert info["target_met"]
    braking = acc[: np.argmax(np.abs(vs[1:] - 8.0) < 1e-4)]
    assert braking.size > 5
    np.testing.assert_allclose(braking, -5.0)
    np.testing.assert_allclose(vs[-10:], 8.0, atol=1e-4)


def test_rule_based_slows_before_the_deck_holds_and_resumes():
    env = gym.make("vbi/SpeedControl-v0")
    policy = RuleBased(env)
    assert (policy.bridge_speed, policy.cruise_speed) == (10.0, pytest.approx(13.889, abs=1e-3))
    xs, vs, _acc, _ = _rollout(env, policy, seed=2)
    on_deck = (xs >= 0.0) & (xs < policy.resume_position)
    np.testing.assert_allclose(vs[on_deck], 10.0, atol=1e-3)
    assert vs[xs < -30].max() > 12.0  # cruising on the approach
    assert vs[-1] > 10.5  # resumed after the front axle left the deck
    env = gym.make("vbi/Braking-v0")
    xs, vs, _, info = _rollout(env, make_policy("rule-based", env), seed=2)
    assert info["target_met"] and vs[-1] == pytest.approx(8.0, abs=1e-3)


def test_constant_deceleration_brakes_uniformly_to_the_target():
    env = gym.make("vbi/Braking-v0")
    policy = ConstantDeceleration(env)
    for seed in range(4):
        xs, _vs, acc, info = _rollout(env, policy, seed=seed)
        assert info["target_met"] and info["speed_at_target"] == pytest.approx(8.0, abs=0.3)
        braking = acc[xs[1:] < policy.target_position - policy.margin - 1.0]
        braking = braking[braking < 0]
        assert braking.size > 20
        np.testing.assert_allclose(braking, braking.mean(), rtol=1e-3)  # one deceleration


def test_bad_names_and_values_raise_clear_errors():
    with pytest.raises(ValueError, match=r"unknown policy 'constant-sped-10'.*rule-based"):
        make_policy("constant-sped-10", "vbi/SpeedControl-v0")
    with pytest.raises(ValueError, match=r"unknown task 'brake'.*speed-control, braking"):
        make_policy("rule-based", "brake")
    with pytest.raises(ValueError, match=r"speed = 30 m/s is not allowed.*\[2, 25\]"):
        make_policy("constant-speed-30", "speed-control")
    with pytest.raises(ValueError, match="observation of shape"):
        make_policy("rule-based", "braking")(np.zeros((2, 3, 26)))
    with pytest.raises(ValueError, match=r"observation of 5 entries is not allowed.*26-entry"):
        make_policy("rule-based", "braking")(np.zeros(5))
    with pytest.raises(ValueError, match="not a vbi_env environment"):
        TaskSpec.from_env(gym.make("CartPole-v1"))
