"""Gymnasium's and stable-baselines3's environment checkers on every id."""

from __future__ import annotations

import gymnasium as gym
import pytest
from envs_support import FAST, IDS, UNBOUNDED_BOX, check_env_and_renders
from gymnasium.utils.env_checker import check_env

pytestmark = pytest.mark.filterwarnings(UNBOUNDED_BOX)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id, monkeypatch):
    check_env_and_renders(env_id, monkeypatch, **FAST)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_with_defaults(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, **FAST)
    sb3_check_env(env, warn=True)
    sb3_check_env(env.unwrapped, warn=True)
