# rl-zoo3 hyperparameters of SAC on the v1 ids and their v2 ids: the tuned settings of the
# v1 benchmark
# (agents/train_v1.py: HYPERPARAMETERS["sac"], N_ENVS["sac"], BUDGETS["sac"]; the runs there
# normalise observations, clipped at 10, not rewards). tests/envs/test_rl_clients.py checks that
# this file stays equal to them.
#
#   python -m rl_zoo3.train --algo sac --env vbi/SpeedControl-v1 --gym-packages vbi_env \
#       --conf-file benchmarks/rl_zoo3/sac.yml
#
# rl-zoo3 runs n_envs single envs in a DummyVecEnv (not the native vector env), so it is
# slower per env step than agents/train_v1.py.
vbi/SpeedControl-v1: &sac_v1
  n_envs: 64
  n_timesteps: 25000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=False, clip_obs=10.0)"
  learning_rate: 0.0003
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: "dict(net_arch=[64, 64])"

vbi/Braking-v1:
  <<: *sac_v1

# the v2 ids (v1 with the speed-floor governor): the v1 settings
vbi/SpeedControl-v2:
  <<: *sac_v1

vbi/Braking-v2:
  <<: *sac_v1
