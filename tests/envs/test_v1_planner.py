"""The compiled sub-interval planner (vbi_env.core.actuation) is the numpy path's twin: the
same v1 and v2 trajectories bit for bit, single and vector, payload levels mixed, episodes
ending, both speed-floor rules at the floor."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vbi_env  # noqa: F401
from vbi_env.core import actuation

pytestmark = pytest.mark.skipif(not actuation.AVAILABLE, reason="numba is not installed")


def rollout(
    env_id: str, num_envs: int, steps: int, seed: int, high: float = 1.0, **config
) -> list[np.ndarray]:
    venv = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **config
    )
    obs, _ = venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        action = rng.uniform(-1.0, high, (num_envs, 1)).astype(np.float32)
        obs, reward, terminated, truncated, info = venv.step(action)
        out += [obs, reward, terminated, truncated, info["acceleration"], info["drive_force"]]
        out += [info["brake_force"], info["daf_monitors"], info["position"], info["speed"]]
    venv.close()
    return out


@pytest.mark.parametrize(
    ("env_id", "num_envs"), [("vbi/SpeedControl-v1", 1), ("vbi/Braking-v1", 6)]
)
def test_compiled_planner_gives_the_numpy_paths_floats(env_id, num_envs, monkeypatch):
    compiled = rollout(env_id, num_envs, 120, seed=21)
    monkeypatch.setattr(actuation, "AVAILABLE", False)
    plain = rollout(env_id, num_envs, 120, seed=21)
    assert len(compiled) == len(plain)
    for a, b in zip(compiled, plain, strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize(
    ("env_id", "num_envs", "config"),
    [
        ("vbi/SpeedControl-v2", 3, {}),
        ("vbi/Braking-v2", 4, {"min_speed": 8.0}),
        ("vbi/Braking-v1", 2, {"speed_floor": "release", "min_speed": 8.0}),
        ("vbi/SpeedControl-v2", 2, {"speed_floor": "clip", "min_speed": 6.0}),
    ],
)
def test_compiled_planner_is_the_twin_at_the_speed_floor(env_id, num_envs, config, monkeypatch):
    """Mostly braking actions (u uniform in [-1, 0]), so that rows ride the floor (the
    governor's branch) and leave it again; a truck with drag on a slight downhill: the
    governor's net force reads R(v), and its brakes hold the truck at the floor."""
    actuator = {"drag_area": 6.0, "grade": -0.01}
    config = {**config, "vehicle": {"preset": "foton-dumper-rigid", "actuator": actuator}}
    compiled = rollout(env_id, num_envs, 200, seed=5, high=0.0, **config)
    speed = np.array(compiled[10::10])
    floor = gym.make(env_id, **config).unwrapped.config.min_speed
    assert (speed == floor).sum() > 40  # rows rode the floor
    monkeypatch.setattr(actuation, "AVAILABLE", False)
    plain = rollout(env_id, num_envs, 200, seed=5, high=0.0, **config)
    assert len(compiled) == len(plain)
    for a, b in zip(compiled, plain, strict=True):
        assert np.array_equal(a, b)
