"""Everything that uses the environments and the optimizers: agents, planners, RL, benchmarks, the CLI.

Subpackages and modules (imports flow one way: ``baselines`` -> ``uavplan_env``, ``optimizers``):

- :mod:`baselines.planners`: classical planners (OMPL's RRT*, Informed RRT*, BIT*, PRM*; grid A*).
- :mod:`baselines.rl`: RL baselines (SB3, BenchMARL, RLlib), the arena and the agent protocol.
- :mod:`baselines.bench`: the benchmark sweeps (``uavplan bench ...``), their store and reports.
- :mod:`baselines.moo`: multi-objective agents (pymoo's MOEAs, weighted-sum sweeps) and indicators.
- :mod:`baselines.scenario_cli`: ``uavplan scenario from-dem``, a scenario TOML from an elevation raster.
- :mod:`baselines.plan`: ``uavplan plan``, one optimizer or planner on one scenario.
- :mod:`baselines.cli`, :mod:`baselines.cliargs`: the ``uavplan`` command line and its argument types.
- :mod:`baselines.extras`: which optional extra installs what, and the one-line error without it.
- :mod:`baselines.errors`: the errors ``baselines`` raises on purpose.
- :mod:`baselines.progress`: the progress bars of the long commands.

Nothing heavy (torch, stable-baselines3, ray, OMPL) is imported with the package itself.
"""
