"""The v1 observations: layouts, every block of order one, onboard sensing, sensor noise."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vbi_env  # noqa: F401
from vbi_env.envs.spec import V1_IDS

#: a short deck, 0.2 s decisions; the default road classes A-D and payloads 0, 0.5, 1
FAST_V1 = {
    "bridge": "simply-supported",
    "approach_length": 5.0,
    "decision_interval": 0.2,
    "road": {"class": "A", "harmonics": 64},
}


def rollout_blocks(env_id, observation, episodes=12, seed=500, **cfg):
    """Observations of ``episodes`` episodes (default config) under random actions."""
    venv = gym.make_vec(
        env_id,
        num_envs=episodes,
        vectorization_mode="vector_entry_point",
        autoreset_mode="Disabled",
        observation=observation,
        **cfg,
    )
    obs, _ = venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rows, done = [obs], np.zeros(episodes, dtype=bool)
    while not done.all():
        obs, _, term, trunc, _ = venv.step(rng.uniform(-1, 1, (episodes, 1)).astype(np.float32))
        rows.append(obs[~done])
        done |= term | trunc
    return venv.observation_layout, np.concatenate(rows)


@pytest.mark.parametrize("env_id", V1_IDS)
@pytest.mark.parametrize("observation", ["full", "onboard", "preview"])
def test_every_block_is_of_order_one(env_id, observation):
    """RMS of every block over rollouts of the default config within [0.1, 3].

    Measured (12 episodes each, seeds 500 and 100): 0.22-2.1 over every block, mode and task
    (the deflections' RMS is lowest because on the approach, a third of an episode, they are
    zero; the speed's highest on Braking-v1, 18-24 m/s / 10 m/s; the road preview's 2.0 and
    2.06, seed 500, classes A-D over 0.01 m).
    """
    layout, obs = rollout_blocks(env_id, observation)
    assert np.all(np.isfinite(obs))
    for name, start, stop in layout.blocks:
        rms = float(np.sqrt(np.mean(obs[:, start:stop] ** 2)))
        assert 0.1 <= rms <= 3.0, (name, rms)


def test_layouts_name_every_entry():
    full = gym.make("vbi/SpeedControl-v1").unwrapped.observation_layout
    assert full.size == 35 and len(set(full.names)) == full.size
    assert full.names[full.block("vehicle_displacement")][:2] == (
        "body_bounce_displacement",
        "body_pitch_displacement",
    )
    assert full.names[-2:] == ("position", "speed")
    assert full.names[full.block("actuator")] == ("actuator_command", "drive_force", "brake_force")
    onboard = gym.make("vbi/SpeedControl-v1", observation="onboard").unwrapped.observation_layout
    assert onboard.names == (
        "body_acceleration@axle1",
        "body_acceleration@axle2",
        "body_acceleration@axle3",
        "body_pitch_rate",
        "acceleration",
        "position",
        "speed",
    )
    articulated = gym.make(
        "vbi/SpeedControl-v1", vehicle="hs20-44", payload_levels=[1.0], observation="onboard"
    ).unwrapped.observation_layout
    assert "trailer_pitch_rate" in articulated.names
    with pytest.raises(KeyError, match="running_amplification"):
        onboard.block("running_amplification")


def test_reward_inputs_are_in_the_full_observation():
    """IM_ref (the daf term's state) is max(running amplification - 1, 0) over the points."""
    env = gym.make("vbi/SpeedControl-v1", **FAST_V1)
    layout = env.unwrapped.observation_layout
    obs, _ = env.reset(seed=3, options={"road": "D"})
    done, seen = False, 0.0
    while not done:
        obs, _, term, trunc, info = env.step(np.array([0.3], np.float32))
        done = term or trunc
        amp = layout.unscaled(obs)[layout.block("running_amplification")]
        assert info["im_reference"] == pytest.approx(max(amp.max() - 1.0, 0.0), abs=1e-6)
        seen = max(seen, info["im_reference"])
        np.testing.assert_allclose(
            layout.unscaled(obs)[layout.block("acceleration")], info["acceleration"], atol=1e-6
        )
    assert seen > 0.05  # the class-D road amplifies: the check saw non-zero values


def test_onboard_body_accelerations_are_the_derivative_of_the_body_velocities():
    """At 2 ms steps, the onboard body acceleration above each axle equals the central
    difference of the full observation's body-point velocity (z' + d_i theta').
    """
    cfg = {**FAST_V1, "decision_interval": 0.002, "actuator_interval": 0.002}
    full = gym.make("vbi/SpeedControl-v1", **cfg).unwrapped
    onboard = gym.make("vbi/SpeedControl-v1", observation="onboard", **cfg).unwrapped
    opts = {"road": "C", "payload": 0.5, "initial_speed": 10.0}
    full.reset(seed=1, options=opts)
    onboard.reset(seed=1, options=opts)
    lever = full.task.models[1].vehicle.lever_arms
    fl, ol = full.observation_layout, onboard.observation_layout
    velocity, acceleration = [], []
    for k in range(600):
        u = np.array([1.0 if (k // 100) % 2 == 0 else -1.0], np.float32)
        of = fl.unscaled(full.step(u)[0])
        oo = ol.unscaled(onboard.step(u)[0])
        zd = of[fl.block("vehicle_velocity")]
        velocity.append(zd[0] + lever * zd[1])
        acceleration.append(oo[ol.block("body_acceleration")])
    velocity, acceleration = np.array(velocity), np.array(acceleration)
    central = (velocity[2:] - velocity[:-2]) / (2 * 0.002)
    err = np.abs(central - acceleration[1:-1]).max()
    scale = np.abs(acceleration).max()
    assert scale > 0.5  # m/s^2: a rough road and a pulsing actuator
    assert err < 0.03 * scale, (err, scale)


def test_sensor_noise_is_drawn_from_the_episode_generator():
    clean = gym.make("vbi/SpeedControl-v1", observation="onboard", **FAST_V1)
    noisy = gym.make("vbi/SpeedControl-v1", observation="onboard", sensor_noise=0.2, **FAST_V1)
    again = gym.make("vbi/SpeedControl-v1", observation="onboard", sensor_noise=0.2, **FAST_V1)
    diffs = []
    oc, ic = clean.reset(seed=8)
    on, ino = noisy.reset(seed=8)
    oa, _ = again.reset(seed=8)
    np.testing.assert_array_equal(on, oa)
    assert ic["speed"] == ino["speed"] and ic["road_class_index"] == ino["road_class_index"]
    diffs.append(on - oc)
    for _ in range(10):
        u = np.array([0.5], np.float32)
        oc, _, _, _, ic = clean.step(u)
        on, _, _, _, ino = noisy.step(u)
        assert ic["speed"] == ino["speed"]  # the physics does not see the noise
        diffs.append(on - oc)
    diffs = np.array(diffs)
    assert diffs.std() == pytest.approx(0.2, rel=0.25)  # 77 draws
