"""pymoo's MOEAs on the planning problem: ``nsga2``, ``nsga3``, ``moead``, ``smsemoa``, ``agemoea``.

Each is pymoo's own implementation with its default operators (SBX crossover, polynomial
mutation), driven by pymoo's ask/tell loop over :class:`PlanningPymooProblem`, a vectorised
pymoo ``Problem`` (``elementwise=False``): one call of
:meth:`uavplan_env.PlanningProblem.evaluate_objectives` per generation, whose ``F`` and ``G``
(violation depths, ``G <= 0`` feasible) pymoo reads directly, so feasibility is a constraint
(pymoo's constraint-domination), not a penalty. Seeds: pymoo draws every random number from
``numpy.random.default_rng(seed)`` (``Algorithm.random_state``), seeded with the run's seed.

* ``nsga2`` -- NSGA-II (Deb et al. 2002), ``pop_size`` individuals.
* ``nsga3`` -- NSGA-III (Deb and Jain 2014) on Das-Dennis reference directions: the most
  directions (partitions H) not above ``pop_size``; population ``pop_size``.
* ``moead`` -- MOEA/D (Zhang and Li 2007) as pymoo's ``ParallelMOEAD``, its batched form (the
  offspring of a generation evaluated in one call); one subproblem per Das-Dennis direction as for
  ``nsga3`` (so its population is the number of directions), default decomposition. pymoo's MOEA/D
  takes no constraints: it minimises ``F + penalty`` with the scalar cost's own penalty part
  (``Objectives.penalty``: >= 1e4 per violated category, growing with the depth), which leaves
  feasible points untouched; the front is taken from the unpenalised ``F`` and ``G``.
* ``smsemoa`` -- SMS-EMOA (Beume et al. 2007), pymoo's generational form (``pop_size``
  offspring per generation, least-hypervolume-contribution survival).
* ``agemoea`` -- AGE-MOEA (Panichella 2019).

Budget: generations run while the next one fits in ``budget`` evaluations (never exceeded; the
remainder, less than one generation, is left unspent and the row's ``evaluations`` says what was
spent). The run's front is the feasible non-dominated set of the final population.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.moo.agents import MOResult, front_hypervolume, front_of

__all__ = ["PlanningPymooProblem", "make_algorithm", "reference_directions", "run_moea"]


def reference_directions(k: int, at_most: int) -> np.ndarray:
    """Das-Dennis directions on the k-simplex with the most partitions H whose count is <= ``at_most``
    (at least H = 1: k directions)."""
    from math import comb

    from pymoo.util.ref_dirs import get_reference_directions

    H = 1
    while comb(H + 1 + k - 1, k - 1) <= at_most:
        H += 1
    return np.asarray(get_reference_directions("das-dennis", k, n_partitions=H))


def _problem_class() -> type:
    from pymoo.core.problem import Problem

    class PlanningPymooProblem(Problem):
        """A PlanningProblem as a vectorised pymoo Problem (``penalised``: no G, F + penalty)."""

        def __init__(self, planning: Any, penalised: bool = False) -> None:
            self.planning = planning
            self.penalised = penalised
            self.calls = 0
            super().__init__(
                n_var=planning.dim,
                n_obj=len(planning.objective_names),
                n_ieq_constr=0 if penalised else len(planning.constraint_names),
                xl=np.array(planning.lower),
                xu=np.array(planning.upper),
                elementwise=False,
            )

        def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            self.calls += 1
            r = self.planning.evaluate_objectives(X)
            if self.penalised:
                out["F"] = r.F + r.penalty[:, None]
            else:
                out["F"] = r.F
                out["G"] = r.G

    return PlanningPymooProblem


PlanningPymooProblem: Any = None  # the class, built on first use (pymoo imported then)


def make_algorithm(name: str, k: int, pop_size: int) -> Any:
    """The pymoo algorithm ``name`` for k objectives (module docstring)."""
    if name == "nsga2":
        from pymoo.algorithms.moo.nsga2 import NSGA2

        return NSGA2(pop_size=pop_size)
    if name == "nsga3":
        from pymoo.algorithms.moo.nsga3 import NSGA3

        return NSGA3(ref_dirs=reference_directions(k, pop_size), pop_size=pop_size)
    if name == "moead":
        from pymoo.algorithms.moo.moead import ParallelMOEAD

        dirs = reference_directions(k, pop_size)
        return ParallelMOEAD(ref_dirs=dirs, n_neighbors=min(20, len(dirs)))
    if name == "smsemoa":
        from pymoo.algorithms.moo.sms import SMSEMOA

        return SMSEMOA(pop_size=pop_size)
    if name == "agemoea":
        from pymoo.algorithms.moo.age import AGEMOEA

        return AGEMOEA(pop_size=pop_size)
    raise ValueError(f"algorithm: {name!r} is not a pymoo agent")


def run_moea(name: str, problem: Any, budget: int, pop_size: int, seed: int) -> MOResult:
    """One run of pymoo's ``name`` on ``problem`` (a PlanningProblem); see the module docstring."""
    from pymoo.termination.max_eval import MaximumFunctionCallTermination

    global PlanningPymooProblem
    if PlanningPymooProblem is None:
        PlanningPymooProblem = _problem_class()
    prob = PlanningPymooProblem(problem, penalised=name == "moead")
    alg = make_algorithm(name, len(problem.objective_names), pop_size)
    alg.setup(prob, termination=MaximumFunctionCallTermination(budget), seed=int(seed), verbose=False)
    nfev = 0
    curve: list[float] = []
    while alg.has_next():
        pop = alg.ask()
        if nfev + len(pop) > budget:
            break
        alg.evaluator.eval(prob, pop)
        nfev += len(pop)
        alg.tell(infills=pop)
        X = alg.pop.get("X")
        r = problem.evaluate_objectives(X) if prob.penalised else None
        F = r.F if r is not None else alg.pop.get("F")
        G = r.G if r is not None else alg.pop.get("G")
        curve.append(front_hypervolume(problem, front_of(problem, X, F, G)[1]))
    X = np.asarray(alg.pop.get("X"), dtype=np.float64)
    r = problem.evaluate_objectives(X)  # the final population's own F and G (moead's are penalised)
    Xf, Ff, Gf = front_of(problem, X, r.F, r.G)
    return MOResult(Xf, Ff, Gf, nfev, np.asarray(curve if curve else [0.0]))
