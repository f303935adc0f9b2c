"""Shared settings of the environment tests: short episodes that keep every check meaningful."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vbi_env  # noqa: F401  (registers the env ids)
from vbi_env.envs.spec import ENV_DEFINITIONS, V0_CONTROL_IDS, V0_IDS

IDS = V0_IDS
__all__ = [
    "FAST",
    "IDS",
    "UNBOUNDED_BOX",
    "V0_CONTROL_IDS",
    "action_sequence",
    "assert_info_equal",
    "fast",
]

#: one 22.35 m span, 5 m of approach, 0.2 s per step and a coarse (64-harmonic) class-A road:
#: episodes of 10-25 steps that still cross the whole bridge over a rough road
FAST: dict[str, Any] = {
    "bridge": "simply-supported",
    "approach_length": 5.0,
    "decision_interval": 0.2,
    "road": {"class": "A", "harmonics": 64},
}

#: the warnings gymnasium's checker gives for an unbounded observation Box (by design here)
UNBOUNDED_BOX = "ignore:.*Box observation space (minimum|maximum) value is.*infinity"


def fast(env_id: str, **overrides: Any) -> dict[str, Any]:
    """The FAST config for ``env_id`` with ``overrides``."""
    return {**FAST, **overrides}


def action_sequence(env_id: str, steps: int, num_envs: int | None = None, seed: int = 0):
    """Reproducible random actions (zeros for the no-op Crossing-v0)."""
    rng = np.random.default_rng(seed)
    shape = (steps,) if num_envs is None else (steps, num_envs)
    if not ENV_DEFINITIONS[env_id].controlled:
        return np.zeros(shape, dtype=np.int64)
    return rng.uniform(-1.0, 1.0, size=(*shape, 1)).astype(np.float32)


def assert_info_equal(a: dict, b: dict, exact: bool = True, rtol: float = 0.0) -> None:
    assert a.keys() == b.keys()
    for key in a:
        va, vb = a[key], b[key]
        if isinstance(va, str | bool | np.bool_):
            assert va == vb, key
        elif exact:
            assert np.array_equal(va, vb), (key, va, vb)
        else:
            np.testing.assert_allclose(va, vb, rtol=rtol, atol=1e-12, err_msg=key)


def check_env_and_renders(env_id: str, monkeypatch, **config: Any) -> None:
    """Run Gymnasium's env checker on ``gym.make(env_id, **config)``, every render mode included.

    Without a display ("human" warns and shows nothing) the warning is expected.
    """
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make(env_id, **config)
    with pytest.warns(UserWarning, match="needs a display"):
        check_env(env.unwrapped)
    env.close()
