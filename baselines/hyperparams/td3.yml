# TD3 hyperparameters, in rl-zoo3's format (see baselines/rl/zoo.py); rl-zoo3 runs them as they are. gamma = 1: return = -cost.

uavplan/UAVPath-v0:
  n_timesteps: 50000
  n_envs: 1
  policy: MlpPolicy
  buffer_size: 100000
  batch_size: 256
  learning_starts: 200
  learning_rate: 1.0e-3
  gamma: 1.0
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.1
  normalize: true
  policy_kwargs:
    net_arch: [64, 64]

uavplan/UAVPathOneShot-v0:
  n_timesteps: 30000
  n_envs: 1
  policy: MlpPolicy
  buffer_size: 100000
  batch_size: 256
  learning_starts: 200
  learning_rate: 1.0e-3
  gamma: 1.0
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.2
  normalize: true
  policy_kwargs:
    net_arch: [64, 64]
