# PPO hyperparameters in rl-zoo3's format: one entry per env id (see baselines/rl/zoo.py for the keys).
# The single-UAV entries run in rl-zoo3 as they are:
#   python -m rl_zoo3.train --algo ppo --env uavplan/UAVPath-v0 --gym-packages uavplan_env \
#       --conf-file baselines/hyperparams/ppo.yml
# (activation_fn is left out: SB3's MlpPolicy default, Tanh, is what we use).
# gamma = 1 everywhere: the undiscounted return of every uavplan env equals -(path cost).
# normalize: VecNormalize on observations and rewards (costs span ~1e2 feasible to ~1e4+ with
# penalties); Monitor sits inside it, so logged returns stay raw (= -cost).

uavplan/UAVPath-v0:            # sequential: one step per waypoint
  n_timesteps: 200000
  n_envs: 4
  policy: MlpPolicy
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  normalize: true
  policy_kwargs:
    net_arch: [64, 64]

uavplan/UAVPathOneShot-v0:     # one step = one whole path = one cost evaluation (a contextual bandit)
  n_timesteps: 100000
  n_envs: 4
  policy: MlpPolicy
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 1.0
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  normalize: true
  policy_kwargs:
    net_arch: [64, 64]

# ---- ours, NOT runnable by rl-zoo3: the fleet ids are PettingZoo ids (gym.make cannot build
# them). `uavplan train --algo ppo --env uavplan/MultiUAVPath-v0` reads these entries and trains
# one policy shared by the UAVs through SuperSuit (n_envs = fleet copies).
uavplan/MultiUAVPath-v0:       # three-UAV PettingZoo fleet, shared policy via SuperSuit; n_envs = fleet copies
  n_timesteps: 300000
  n_envs: 2
  policy: MlpPolicy
  n_steps: 256
  batch_size: 96
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  normalize: true
  policy_kwargs:
    net_arch: [64, 64]

uavplan/MultiUAVPathOneShot-v0:  # three-UAV fleet, one step: each UAV sends its whole waypoint block; shared policy
  n_timesteps: 100000
  n_envs: 2
  policy: MlpPolicy
  n_steps: 64
  batch_size: 96
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 1.0
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  normalize: true
  policy_kwargs:
    net_arch: [64, 64]
