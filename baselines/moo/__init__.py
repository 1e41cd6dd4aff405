"""Multi-objective agents on the planning problem: pymoo's MOEAs and weighted-sum sweeps of our
single-objective optimizers, with the indicators that compare their fronts (extra ``moo``).

* :mod:`.indicators` -- non-dominated filtering, hypervolume and IGD+ (moocore), checked inputs.
* :mod:`.pymoo_agents` -- ``nsga2``, ``nsga3``, ``moead``, ``smsemoa``, ``agemoea``: pymoo's
  algorithms on :meth:`uavplan_env.PlanningProblem.evaluate_objectives` (one call per generation).
* :mod:`.weighted` -- ``<optimizer>-ws`` (``sdscho-ws``, ``pso-ws``, ``cmaes-ws``, ...): one
  single-objective run per weight vector of a documented grid, the budget split between them.
* :func:`solve` -- any of them by name: ``solve(name, problem, budget, pop_size, seed)``.

pymoo and moocore are imported inside the functions that need them, so ``uavplan --help`` does not.
"""

from __future__ import annotations

from baselines.moo.agents import MOEAS, MOResult, is_mo_algorithm, parse_mo_algorithms, solve

__all__ = ["MOEAS", "MOResult", "is_mo_algorithm", "parse_mo_algorithms", "solve"]
