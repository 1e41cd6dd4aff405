# Shared-policy PPO on uavplan/MultiUAVPath-v0 (paper-three), tuned by `.venv/bin/python scripts/fleet_study.py search --trials 6 --search-steps 10000`
# (random search, seed 0; best of 6 trials by the median fleet cost of the last fifth of the training episodes: trial 4, see docs/data/rl-fleet/ppo_search.csv). Ours: a PettingZoo id, not for rl-zoo3.
uavplan/MultiUAVPath-v0:
  n_timesteps: 300000
  n_envs: 2
  policy: MlpPolicy
  n_steps: 256
  batch_size: 96
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 0.9
  learning_rate: 0.0001
  ent_coef: 0.0
  clip_range: 0.2
  normalize: true
  policy_kwargs:
    net_arch:
    - 128
    - 128
