"""The SB3 adapter: VecEnv semantics over the native vector env, VecNormalize, short PPO runs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST, IDS, V0_CONTROL_IDS

sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize  # noqa: E402

from vbi_env.envs.sb3 import VBIVecEnv, make_sb3_vec_env  # noqa: E402
from vbi_env.envs.spec import CROSSING_ID, SPEED_CONTROL_ID  # noqa: E402


@pytest.mark.parametrize("env_id", IDS)
def test_adapter_follows_the_vec_env_protocol(env_id):
    venv = make_sb3_vec_env(env_id, n_envs=3, seed=5, monitor=False, **FAST)
    assert isinstance(venv, VecEnv) and isinstance(venv, VBIVecEnv)
    obs = venv.reset()
    ref = gym.make_vec(env_id, 3, vectorization_mode="vector_entry_point", **FAST)
    np.testing.assert_array_equal(obs, ref.reset(seed=5)[0])  # seeds 5, 6, 7
    assert venv.get_attr("render_mode") == [None] * 3
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 3
    # sub-env 0 is the single env of seed 5 until its first episode ends (to rounding: a
    # batch of 3 against a batch of 1 in the kernel)
    single = gym.make(env_id, **FAST)
    np.testing.assert_array_equal(single.reset(seed=5)[0], obs[0])
    single_running = True
    done_seen = False
    for _ in range(40):
        actions = np.stack([venv.action_space.sample() for _ in range(3)])
        if env_id == CROSSING_ID:
            actions = np.zeros(3, dtype=np.int64)
        obs, rewards, dones, infos = venv.step(actions)
        assert rewards.dtype == np.float32 and dones.dtype == bool and len(infos) == 3
        assert np.all(np.isfinite(obs))
        if single_running:
            s_obs, s_reward, s_term, s_trunc, _ = single.step(actions[0])
            assert bool(dones[0]) == (s_term or s_trunc)
            mine = infos[0]["terminal_observation"] if dones[0] else obs[0]
            np.testing.assert_allclose(mine, s_obs, rtol=1e-5, atol=1e-6)
            assert rewards[0] == pytest.approx(s_reward, rel=1e-5, abs=1e-6)
            single_running = not dones[0]
        for i in np.flatnonzero(dones):
            done_seen = True
            term = infos[i]["terminal_observation"]
            assert term.shape == obs[i].shape and not np.array_equal(term, obs[i])
            assert infos[i]["TimeLimit.truncated"] is False
            assert infos[i]["position"] >= venv.vector_env.unwrapped.task.exit_position
            assert venv.reset_infos[i]["time"] == 0.0  # the new episode's reset info
            assert obs[i][-2] == pytest.approx(-5.0 / 22.35)
    assert done_seen


def test_truncation_is_reported_to_sb3():
    venv = make_sb3_vec_env(
        SPEED_CONTROL_ID, 2, seed=0, monitor=False, **FAST, max_episode_time=0.6
    )
    venv.reset()
    for _ in range(3):
        _, _, dones, infos = venv.step(np.zeros((2, 1), dtype=np.float32))
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)


@pytest.mark.parametrize("env_id", V0_CONTROL_IDS)
def test_short_ppo_run_through_the_adapter_with_vec_normalize(env_id):
    from stable_baselines3 import PPO

    venv = make_sb3_vec_env(env_id, n_envs=4, seed=0, **FAST)
    assert isinstance(venv, VecMonitor)
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=64,
        batch_size=64,
        n_epochs=2,
        learning_rate=3e-4,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [32, 32]},
    )
    model.learn(total_timesteps=512)
    assert model.num_timesteps >= 512
    assert all(np.all(np.isfinite(p.detach().numpy())) for p in model.policy.parameters())
    episodes = list(model.ep_info_buffer)
    assert episodes and all(np.isfinite(e["r"]) and e["l"] > 0 for e in episodes)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (4, 1)
    venv.close()


def test_adapter_rejects_other_autoreset_modes():
    vector = gym.make_vec(CROSSING_ID, 2, vectorization_mode="vector_entry_point", **FAST)
    with pytest.raises(ValueError, match="SAME_STEP"):
        VBIVecEnv(vector)
