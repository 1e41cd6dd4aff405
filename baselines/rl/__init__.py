"""RL baselines and metaheuristic agents on the uavplan environments.

Modules, in import order (each imports only modules above it; ``tests/test_rl_imports.py``
checks there is no cycle):

- :mod:`baselines.rl.zoo`: rl-zoo3 hyperparameter YAML keyed by env id.
- :mod:`baselines.rl.ledger`: the evaluation ledger and the env wrappers that charge it.
- :mod:`baselines.rl.rollout`: the one rollout loop (fly any env with any policy) and the re-score.
- :mod:`baselines.rl.supersuit_fleet`: the PettingZoo fleet as an SB3 vector env (shared policy).
- :mod:`baselines.rl.vec`: the one builder of SB3 vector envs and ``VecNormalize``.
- :mod:`baselines.rl.callbacks`: a tqdm bar and the exact budget stop.
- :mod:`baselines.rl.train`: one stable-baselines3 training run (Monitor, CSV, TensorBoard, model).
- :mod:`baselines.rl.evaluate`: fly a saved model, re-score the flown paths with ``PathCost``.
- :mod:`baselines.rl.arena`: the budgeted, evaluation-counting view of one planning task.
- :mod:`baselines.rl.agents`: the agent protocol, ``MetaheuristicAgent`` and ``SB3Agent``.
- :mod:`baselines.rl.cli_train`, :mod:`baselines.rl.cli_evaluate`: ``uavplan train`` / ``evaluate``.

The env families (which id is one-shot, which sequential, which is PettingZoo) are defined once,
in :mod:`uavplan_env.registration`. Nothing here imports torch or stable-baselines3 at module
import time except ``callbacks``, ``train``, ``evaluate`` and ``supersuit_fleet``' users; the
CLI modules import them inside ``run``.
"""
