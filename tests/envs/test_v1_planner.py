"""The compiled sub-interval planner (vbi_env.core.actuation) is the numpy path's twin: the
same v1 trajectories bit for bit, single and vector, payload levels mixed, episodes ending."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vbi_env  # noqa: F401
from vbi_env.core import actuation

pytestmark = pytest.mark.skipif(not actuation.AVAILABLE, reason="numba is not installed")


def rollout(env_id: str, num_envs: int, steps: int, seed: int) -> list[np.ndarray]:
    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        action = rng.uniform(-1.0, 1.0, (num_envs, 1)).astype(np.float32)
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
