"""Hybrid agents ``PLANNER+OPTIMIZER`` (``rrtstar+cmaes``, ``bitstar+cmaes``, ``astar+cmaes``, any
planner of :data:`baselines.planners.PLANNERS` with any name of ``optimizers.available()``): plan,
fit, encode, refine.

1. The planner plans the fleet for its wall-time budget (``time_limit`` seconds per UAV).
2. Its polylines are fitted in the problem's own encoding (:func:`plan_start`,
   :func:`baselines.planners.fit.fit_encoded`): the planner's start.
3. CMA-ES and pycma race that start against the straight segment (:func:`race`, :func:`hybrid_starts`):
   each is refined for its probe (:data:`PROBE_SHARES` of ``max_evals``: 0.15 for the planner's path,
   0.25 for the straight segment), then the better run continues for the rest, its state kept. They
   default to a local search around each start: ``sigma0 = 0.05`` of the box and ``restarts = 0`` (a
   restart would draw a uniform mean and forget the start, :mod:`optimizers.cmaes`); the population
   algorithms take both starts as the first rows of their first population.

The result is the best decision vector (never worse than a start: every start is evaluated), scored
as the waypoint spline it decodes to. The charge is honest and kept apart: ``planner_seconds`` of
wall time for step 1, ``evaluations`` of the cost for step 3 (every run of the race counted; the
starts are the runs' first rows).

``sigma0 = 0.05`` and the probes are measured (docs/planners.md, "Hybrids"; ``scripts/hybrid_starts.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

__all__ = [
    "CMA_FAMILY",
    "DEFAULT_SIGMA0",
    "HybridResult",
    "RefineOptions",
    "check_hybrid",
    "hybrid_starts",
    "is_hybrid",
    "plan_hybrid",
    "plan_start",
    "race",
    "refine",
    "refine_starts",
    "split_hybrid",
    "straight_start",
]

#: the step size (fraction of the box) of a CMA-ES refinement, unless the caller sets ``sigma0``
DEFAULT_SIGMA0 = 0.05
#: the optimizers whose search has a mean and a step size (refinement defaults apply)
CMA_FAMILY = ("cmaes", "pycma")
#: the probes of a hybrid's two starts, shares of the budget: the planner's path (a feasible path, whose
#: run tells its basin early) and the straight segment (infeasible at first: its run needs longer)
PROBE_SHARES = (0.15, 0.25)


@dataclass(frozen=True)
class RefineOptions:
    """How a refinement runs (written once for :func:`race`, :func:`refine_starts`, :func:`refine` and
    :func:`plan_hybrid`): ``seed`` of the optimizer (and of the planner in :func:`plan_hybrid`),
    ``max_evals`` its evaluation budget, ``pop_size``, ``max_iter`` (generations; with it CMA-ES does
    not race), ``callback`` (called after every generation with the run, or the race's view of its
    runs; True stops), ``params`` (the optimizer's own; :func:`refine_params` adds the
    refinement defaults) and ``probe_shares`` (a race's probe per start, shares of ``max_evals``:
    :data:`PROBE_SHARES` for a hybrid's two starts, the planner's path then the straight segment;
    None: equal shares ``1 / (k + 1)``)."""

    seed: int = 0
    max_evals: int | None = None
    pop_size: int | None = None
    max_iter: int | None = None
    callback: Any = None
    params: dict[str, Any] | None = None
    probe_shares: tuple[float, ...] | None = PROBE_SHARES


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


def plan_start(problem: Any, planned: Any) -> np.ndarray:
    """(dim,) the planner's path as ``problem``'s decision vector: in the corridor encoding the
    polylines fitted in that encoding (:func:`baselines.planners.fit.fit_encoded`; the projection of
    the free fit moved each waypoint to its station and broke feasible fits), in the free encoding
    the planner's waypoint fit (repaired when it broke the polyline's verdict, :mod:`baselines.planners.fit`)."""
    from baselines.planners import fit

    if problem.encoding == "free":
        return start_vector(problem, planned.waypoints)
    return fit.fit_encoded(problem, planned.polylines)


def straight_start(problem: Any) -> np.ndarray:
    """(dim,) the straight start-goal segment of every UAV as ``problem``'s decision vector."""
    return start_vector(problem, problem.straight_line())


def hybrid_starts(problem: Any, planned: Any) -> np.ndarray:
    """(k, dim) the starts a hybrid races: the planner's path (:func:`plan_start`) and the straight
    segment (dropped when it is the same vector: a planner that found no path flies it)."""
    a, b = plan_start(problem, planned), straight_start(problem)
    same = np.allclose(a, b, rtol=0.0, atol=1e-9 * float(np.max(problem.upper - problem.lower)))
    return a[None] if same else np.stack([a, b])


class _RaceView:
    """What ``callback`` sees during a race: ``nfev`` and ``nit`` over every candidate, ``best_f`` and
    ``best_x`` the best of all, ``runs`` the candidates' optimizers."""

    def __init__(self, runs: list[Any]) -> None:
        self.runs = runs

    @property
    def nfev(self) -> int:
        return sum(o.nfev for o in self.runs)

    @property
    def nit(self) -> int:
        return sum(o.nit for o in self.runs)

    @property
    def best_f(self) -> float:
        return min(o.best_f for o in self.runs)

    @property
    def best_x(self) -> np.ndarray | None:
        return min(self.runs, key=lambda o: o.best_f).best_x


def race(
    objective: Any,
    lower: np.ndarray,
    upper: np.ndarray,
    starts: np.ndarray,
    optimizer: str,
    options: RefineOptions,
    *,
    probe_share: float | Sequence[float] | None = None,
) -> Any:
    """Refine each row of ``starts`` (k, dim) with its own ``optimizer`` run for its probe, a share of
    ``max_evals`` (``probe_share``: one share per start, one for all, or None: ``options.probe_shares``,
    and when that is None too equal shares ``1 / (k + 1)``; a run stops at its last whole generation
    within its probe), then continue only the run with the lowest value (its state kept: mean, step
    size, covariance) for the rest of the budget. Exactly ``max_evals`` evaluations in all (unless the
    winner ends on its own criteria); one start is a plain run, and so is a budget too small to give
    every start's probe one evaluation (the first start alone). -> an ``optimizers.minimize``-style
    result (``x``, ``fun`` the best of every run, ``nfev``, ``nit``, ``history``, ``history_nfev``,
    ``seconds``, ``stop``, ``message``) with ``race``: per start its ``start_cost``, ``probe`` (its
    evaluation limit), ``probe_best`` and ``evaluations``, and ``winner`` (the row index). ``options``: seed, max_evals (required),
    pop_size, callback, params and probe_shares (``max_iter`` is not used: the budget ends the race)."""
    import time

    from scipy.optimize import OptimizeResult

    import optimizers

    if options.max_evals is None:
        raise ValueError("max_evals: a race needs an evaluation budget, got None")
    max_evals, callback = int(options.max_evals), options.callback
    starts = np.clip(np.atleast_2d(np.asarray(starts, dtype=float)), lower, upper)
    k = len(starts)
    shares = options.probe_shares if probe_share is None else probe_share
    if shares is None:
        shares = [1.0 / (k + 1)] * k
    elif np.ndim(shares) == 0:
        shares = [float(shares)] * k  # type: ignore[arg-type]
    shares = [float(v) for v in shares]  # type: ignore[union-attr]
    if k > 1 and len(shares) != k:
        raise ValueError(f"probe_share: {len(shares)} shares for {k} starts; allowed: one per start, or one for all")
    probes = [int(v * max_evals) for v in shares[:k]]
    if k > 1 and min(probes) < 1:
        starts, k, probes = starts[:1], 1, [0]  # too small a budget to share: the first start alone
    if k > 1 and sum(probes) >= max_evals:
        raise ValueError(f"probe_share: {shares!r} leaves no budget to race {k} starts in {max_evals} evaluations")
    t0 = time.perf_counter()
    runs = [
        optimizers.create(
            optimizer,
            lower,
            upper,
            pop_size=options.pop_size,
            seed=options.seed,
            max_evals=max_evals - sum(probes) + probes[i] if k > 1 else max_evals,
            init=x,
            **dict(options.params or {}),
        )
        for i, x in enumerate(starts)
    ]
    view = _RaceView(runs)
    start_cost = [np.inf] * k
    probe_best = [np.inf] * k
    history: list[float] = []
    history_nfev: list[int] = []
    stopped = False

    def step(i: int, limit: int | None) -> bool:
        """One ask/tell of run ``i``; False (nothing evaluated) when ``limit``, its own evaluations, would be passed."""
        nonlocal stopped
        opt = runs[i]
        X = opt.ask()
        if limit is not None and opt.nfev + len(X) > limit:
            return False
        first, nit = opt.nfev == 0, opt.nit
        f = np.asarray(objective(X), dtype=float)
        if first:  # the start is the first row every optimizer evaluates (optimizers.base, "Starts")
            start_cost[i] = float(f[0])
        opt.tell(f)
        if opt.nit > nit:
            history.append(view.best_f)
            history_nfev.append(view.nfev)
            if callback is not None and callback(view):
                stopped = True
        return True

    for i in range(k if k > 1 else 0):
        while not stopped and not runs[i].done and step(i, probes[i]):
            pass
        probe_best[i] = runs[i].best_f
    winner = int(np.argmin(probe_best)) if k > 1 else 0
    best = runs[winner]
    # the losers' unspent probe evaluations go to the winner, so the race spends max_evals in all
    best.max_evals = max_evals - sum(o.nfev for i, o in enumerate(runs) if i != winner)
    while not stopped and not best.done:
        step(winner, None)
    top = min(runs, key=lambda o: o.best_f)
    stop = "callback" if stopped else (best.stop or "max_iter")
    message = {"callback": "stopped by callback", "max_evals": "evaluation budget spent"}.get(
        stop, str(best.stop_reason)
    )
    return OptimizeResult(
        x=None if top.best_x is None else top.best_x.copy(),
        fun=float(top.best_f),
        nfev=view.nfev,
        nit=view.nit,
        history=np.asarray(history, dtype=float),
        history_nfev=np.asarray(history_nfev, dtype=np.int64),
        seconds=time.perf_counter() - t0,
        algorithm=best.name,
        success=bool(np.isfinite(top.best_f)),
        stop=stop,
        message=message,
        race=[
            {
                "start_cost": start_cost[i],
                "probe": probes[i] if k > 1 else None,
                "probe_best": probe_best[i] if k > 1 else None,
                "evaluations": int(o.nfev),
            }
            for i, o in enumerate(runs)
        ],
        winner=winner,
    )


def refine_starts(
    objective: Any, lower: np.ndarray, upper: np.ndarray, starts: np.ndarray, optimizer: str, options: RefineOptions
) -> Any:
    """Refine the starts (k, dim) with ``optimizer`` on ``objective``, with the refinement defaults
    (:func:`refine_params`): CMA-ES/pycma with a budget and no ``max_iter`` :func:`race` them; any other
    optimizer (or a ``max_iter``) takes them as the first rows of its first population. Returns
    ``optimizers.minimize``'s result (``fun <= objective`` of every start)."""
    import optimizers

    starts = np.clip(np.atleast_2d(np.asarray(starts, dtype=float)), lower, upper)
    o = replace(options, params=refine_params(optimizer, options.params))
    if optimizer in CMA_FAMILY and o.max_evals is not None and o.max_iter is None:
        return race(objective, lower, upper, starts, optimizer, o)
    return optimizers.minimize(
        objective,
        lower,
        upper,
        algorithm=optimizer,
        pop_size=o.pop_size,
        max_iter=o.max_iter,
        seed=o.seed,
        max_evals=o.max_evals,
        callback=o.callback,
        init=starts,
        **(o.params or {}),
    )


def refine(problem: Any, x0: np.ndarray, optimizer: str, options: RefineOptions | None = None) -> Any:
    """Refine the start ``x0`` (dim,), or the starts (k, dim), with ``optimizer`` on
    ``problem.objective`` (:func:`refine_starts`)."""
    return refine_starts(problem.objective, problem.lower, problem.upper, x0, optimizer, options or RefineOptions())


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
    options: RefineOptions | None = None,
) -> HybridResult:
    """Run hybrid ``name`` (``PLANNER+OPTIMIZER``) on ``problem`` (a :class:`uavplan_env.PlanningProblem`):
    plan for ``time_limit`` s per UAV (seeded by ``options.seed``), fit, encode, refine with ``options``
    (:class:`RefineOptions`, e.g. ``max_evals`` evaluations; module docstring)."""
    from baselines import planners

    planner, optimizer = check_hybrid(name)
    options = options or RefineOptions()
    planned = planners.plan(
        planner,
        problem.scenario,
        time_limit=time_limit,
        objective=objective,
        resolution=resolution,
        margin=margin,
        seed=options.seed,
    )
    starts = hybrid_starts(problem, planned)
    x0 = starts[0]
    res = refine(problem, starts, optimizer, options)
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
