"""Hybrid agents ``PLANNER+OPTIMIZER`` (``rrtstar+cmaes``, ``bitstar+cmaes``, ``astar+cmaes``, any
planner of :data:`baselines.planners.PLANNERS` with any name of ``optimizers.available()``): plan,
fit, encode, refine.

1. The planner plans the fleet for its wall-time budget (``time_limit`` seconds per UAV).
2. Its polylines are fitted to the scenario's waypoints (:func:`baselines.planners.base.fit_waypoints`).
3. The fit is encoded as the problem's decision vector (:meth:`uavplan_env.PlanningProblem.encode`,
   clipped to the box: the corridor projection of a waypoint near a map corner can fall just
   outside its offset range) and handed to the optimizer as its start (``x0``).
4. The optimizer refines it for its evaluation budget (``max_evals``). CMA-ES and pycma default to
   a local search around the start: ``sigma0 = 0.05`` of the box and ``restarts = 0`` (a restart
   would draw a uniform mean and forget the start, :mod:`optimizers.cmaes`); the population
   algorithms take the start as one row of their first population.

The result is the optimizer's best decision vector (never worse than the start: the start is
evaluated), scored as the waypoint spline it decodes to. The charge is honest and kept apart:
``planner_seconds`` of wall time for step 1, ``evaluations`` of the cost for step 4 (the fit and
its encoding cost one evaluation, counted in it: the start is the optimizer's first row).

``sigma0 = 0.05`` is measured (docs/planners.md, "Hybrids": 0.02, 0.05 and 0.1 on paper-single
and dense-threats).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "CMA_FAMILY",
    "DEFAULT_SIGMA0",
    "HybridResult",
    "check_hybrid",
    "is_hybrid",
    "plan_hybrid",
    "refine",
    "split_hybrid",
]

#: the step size (fraction of the box) of a CMA-ES refinement, unless the caller sets ``sigma0``
DEFAULT_SIGMA0 = 0.05
#: the optimizers whose search has a mean and a step size (refinement defaults apply)
CMA_FAMILY = ("cmaes", "pycma")


def split_hybrid(name: str) -> tuple[str, str] | None:
    """``"rrtstar+cmaes"`` -> ``("rrtstar", "cmaes")``; None for a name without ``+``."""
    if not isinstance(name, str) or "+" not in name:
        return None
    planner, _, optimizer = name.lower().partition("+")
    return planner.strip(), optimizer.strip()


def is_hybrid(name: str) -> bool:
    return split_hybrid(name) is not None


def check_hybrid(name: str) -> tuple[str, str]:
    """(planner, optimizer) of a hybrid name; ValueError naming the bad half and what is allowed
    (a planner of :data:`baselines.planners.PLANNERS` whose library is installed, then an
    optimizer of ``optimizers.available()``)."""
    import optimizers
    from baselines import planners

    parts = split_hybrid(name)
    if parts is None:
        raise ValueError(f"algorithm: {name!r} is not PLANNER+OPTIMIZER")
    planner, optimizer = parts
    if planner not in planners.PLANNERS:
        raise ValueError(
            f"algorithm: {name!r} starts with {planner!r}; allowed planners: {' | '.join(planners.PLANNERS)}"
        )
    if planner not in planners.available():
        raise ValueError(f"algorithm: {name!r} needs {planners.PLANNERS[planner]}: pip install 'uavplan[ompl]'")
    if optimizer not in optimizers.available():
        raise ValueError(
            f"algorithm: {name!r} ends with {optimizer!r}; allowed optimizers: {', '.join(optimizers.available())}"
        )
    return planner, optimizer


def refine_params(optimizer: str, params: dict[str, Any] | None = None) -> dict[str, Any]:
    """The optimizer's parameters for a refinement: CMA-ES/pycma get ``sigma0`` and ``restarts=0``
    unless ``params`` sets them."""
    out = dict(params or {})
    if optimizer in CMA_FAMILY:
        out.setdefault("sigma0", DEFAULT_SIGMA0)
        out.setdefault("restarts", 0)
    return out


def start_vector(problem: Any, waypoints: np.ndarray) -> np.ndarray:
    """(dim,) the encoding of ``waypoints`` (n_uav, n_waypoints, 3), clipped to the problem's box."""
    x = problem.encode(np.asarray(waypoints, dtype=float))[0]
    return np.clip(x, problem.lower, problem.upper)


def refine(
    problem: Any,
    x0: np.ndarray,
    optimizer: str,
    *,
    seed: int = 0,
    max_evals: int | None = None,
    pop_size: int | None = None,
    max_iter: int | None = None,
    callback: Any = None,
    params: dict[str, Any] | None = None,
) -> Any:
    """Refine the start ``x0`` (dim,) with ``optimizer`` on ``problem.objective``; returns
    ``optimizers.minimize``'s result (``fun <= objective(x0)``)."""
    import optimizers

    return optimizers.minimize(
        problem.objective,
        problem.lower,
        problem.upper,
        algorithm=optimizer,
        pop_size=pop_size,
        max_iter=max_iter,
        seed=seed,
        max_evals=max_evals,
        callback=callback,
        x0=np.clip(np.asarray(x0, dtype=float), problem.lower, problem.upper),
        **refine_params(optimizer, params),
    )


@dataclass
class HybridResult:
    """A hybrid's run: ``planned`` (the planner's :class:`PlanResult`), ``start`` (dim,) the encoded
    fit, ``start_cost`` its total, ``refined`` (``optimizers.minimize``'s result), ``x`` (dim,) the
    best vector, ``waypoints`` (n_uav, n_waypoints, 3) and ``cost`` (its :class:`CostResult`),
    ``planner_seconds`` (wall time of planning), ``optimizer_seconds``, ``evaluations``."""

    name: str
    planned: Any
    start: np.ndarray
    start_cost: float
    refined: Any
    x: np.ndarray
    waypoints: np.ndarray
    cost: Any
    planner_seconds: float
    optimizer_seconds: float
    evaluations: int

    @property
    def feasible(self) -> bool:
        return bool(self.cost.feasible[0])


def plan_hybrid(
    name: str,
    problem: Any,
    *,
    time_limit: float = 1.0,
    objective: str = "length",
    resolution: float | None = None,
    margin: float | None = None,
    seed: int = 0,
    max_evals: int | None = None,
    pop_size: int | None = None,
    max_iter: int | None = None,
    callback: Any = None,
    params: dict[str, Any] | None = None,
) -> HybridResult:
    """Run hybrid ``name`` (``PLANNER+OPTIMIZER``) on ``problem`` (a :class:`uavplan_env.PlanningProblem`):
    plan for ``time_limit`` s per UAV, fit, encode, refine for ``max_evals`` evaluations (module docstring)."""
    from baselines import planners

    planner, optimizer = check_hybrid(name)
    planned = planners.plan(
        planner,
        problem.scenario,
        time_limit=time_limit,
        objective=objective,
        resolution=resolution,
        margin=margin,
        seed=seed,
    )
    x0 = start_vector(problem, planned.waypoints)
    res = refine(
        problem,
        x0,
        optimizer,
        seed=seed,
        max_evals=max_evals,
        pop_size=pop_size,
        max_iter=max_iter,
        callback=callback,
        params=params,
    )
    W = problem.decode(res.x)[0]
    return HybridResult(
        name=name,
        planned=planned,
        start=x0,
        start_cost=float(problem.objective(x0[None])[0]),
        refined=res,
        x=np.asarray(res.x, dtype=float),
        waypoints=W,
        cost=problem.cost(W[None]),
        planner_seconds=float(planned.seconds),
        optimizer_seconds=float(res.seconds),
        evaluations=int(res.nfev),
    )
