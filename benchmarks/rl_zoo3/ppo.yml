# rl-zoo3 hyperparameters of PPO on the v1 ids and their v2 ids: the tuned settings of the
# v1 benchmark
# (agents/train_v1.py: HYPERPARAMETERS["ppo"], N_ENVS["ppo"], BUDGETS["ppo"]; the runs there
# normalise observations, clipped at 10, and rewards). tests/envs/test_rl_clients.py checks that
# this file stays equal to them.
#
#   python -m rl_zoo3.train --algo ppo --env vbi/SpeedControl-v1 --gym-packages vbi_env \
#       --conf-file benchmarks/rl_zoo3/ppo.yml
#
# rl-zoo3 runs n_envs single envs in a DummyVecEnv (not the native vector env), so it is
# slower per env step than agents/train_v1.py; env_kwargs (e.g. observation: onboard) go through
# --env-kwargs observation:"'onboard'".
vbi/SpeedControl-v1: &ppo_v1
  n_envs: 64
  n_timesteps: 50000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=True, clip_obs=10.0)"
  n_steps: 64
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"

vbi/Braking-v1:
  <<: *ppo_v1

# the v2 ids (v1 with the speed-floor governor): the v1 settings
vbi/SpeedControl-v2:
  <<: *ppo_v1

vbi/Braking-v2:
  <<: *ppo_v1
