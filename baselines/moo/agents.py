"""The multi-objective agents by name, and what a run returns.

Names: :data:`MOEAS` (pymoo's algorithms, :mod:`baselines.moo.pymoo_agents`) and ``<opt>-ws``
for every single-objective optimizer ``opt`` of :func:`optimizers.available`
(:mod:`baselines.moo.weighted`). :func:`solve` runs one of them on a
:class:`uavplan_env.PlanningProblem` at a budget of objective evaluations (never exceeded) with one
seed, and returns the run's non-dominated feasible set.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.errors import BenchError

__all__ = ["MOEAS", "WS_SUFFIX", "MOResult", "front_of", "is_mo_algorithm", "parse_mo_algorithms", "solve"]

#: pymoo's algorithms, by our name.
MOEAS = ("nsga2", "nsga3", "moead", "smsemoa", "agemoea")
#: ``sdscho-ws``: the weighted-sum sweep of ``sdscho``.
WS_SUFFIX = "-ws"


@dataclass
class MOResult:
    """One run. ``X`` (n, dim), ``F`` (n, k), ``G`` (n, m): its non-dominated feasible set
    (F in the problem's ``objective_names`` order); ``nfev`` evaluations spent (<= budget);
    ``curve`` (steps,) the hypervolume of the set found so far after each generation (MOEAs) or
    weight (sweeps); ``arrays`` more per-run data for the ``.npz`` (the sweeps' weights and bests)."""

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    nfev: int
    curve: np.ndarray
    arrays: dict[str, np.ndarray] = field(default_factory=dict)


def is_mo_algorithm(name: str) -> bool:
    """Whether ``name`` is a MOEA or ``<optimizer>-ws``."""
    import optimizers

    n = name.strip().lower()
    return n in MOEAS or (n.endswith(WS_SUFFIX) and n[: -len(WS_SUFFIX)] in optimizers.available())


def parse_mo_algorithms(text: str | None, default: tuple[str, ...] = ("nsga2", "moead", "sdscho-ws")) -> list[str]:
    """``--algorithms`` of ``bench pareto``: a comma list of MOEAs and ``<optimizer>-ws`` names."""
    import optimizers

    if text is None:
        return list(default)
    names: list[str] = []
    for raw in (s.strip().lower() for s in text.split(",")):
        if not raw:
            continue
        if not is_mo_algorithm(raw):
            raise BenchError(
                f"--algorithms: unknown multi-objective algorithm {raw!r}; valid: {', '.join(MOEAS)}, "
                f"or OPT{WS_SUFFIX} with OPT one of {', '.join(optimizers.available())}"
            )
        if raw not in names:
            names.append(raw)
    if not names:
        raise BenchError(f"--algorithms is empty; valid: {', '.join(MOEAS)}, OPT{WS_SUFFIX}")
    return names


def front_of(problem: Any, X: np.ndarray, F: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The feasible, non-dominated rows of (X, F, G) (of equal objective vectors, the first)."""
    from baselines.moo.indicators import nondominated

    ok = np.all(G <= 0.0, axis=1)
    X, F, G = X[ok], F[ok], G[ok]
    nd = nondominated(F)
    return X[nd], F[nd], G[nd]


def front_hypervolume(problem: Any, F: np.ndarray) -> float:
    """Hypervolume (scaled, :mod:`baselines.moo.indicators`) of the points of F inside the reference box."""
    from baselines.moo.indicators import hypervolume, in_box

    return hypervolume(F[in_box(F, problem.reference_point)], problem.reference_point) if len(F) else 0.0


def solve(name: str, problem: Any, budget: int, pop_size: int, seed: int, **options: Any) -> MOResult:
    """Run agent ``name`` on ``problem`` (a PlanningProblem) for at most ``budget`` evaluations."""
    n = name.strip().lower()
    if n in MOEAS:
        from baselines.moo.pymoo_agents import run_moea

        return run_moea(n, problem, budget, pop_size, seed)
    if is_mo_algorithm(n):
        from baselines.moo.weighted import run_weighted_sum

        return run_weighted_sum(n[: -len(WS_SUFFIX)], problem, budget, pop_size, seed, **options)
    raise BenchError(f"unknown multi-objective algorithm {name!r}; valid: {', '.join(MOEAS)}, OPT{WS_SUFFIX}")
