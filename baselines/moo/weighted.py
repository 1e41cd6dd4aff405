"""Weighted-sum sweeps of the single-objective optimizers: ``sdscho-ws``, ``pso-ws``, ``cmaes-ws``, ...

The baseline the paper implies: its scalar cost is one weighted sum, so a front of single-objective
plans is one run per weight vector. The weight grid is Das-Dennis' simplex lattice on the k
objectives with ``partitions`` H (default :data:`DEFAULT_PARTITIONS`): every ``lambda`` with entries in
``{0, 1/H, ..., 1}`` summing to 1 (``C(H + k - 1, k - 1)`` vectors: 20 for k = 4, H = 3). For
weight ``lambda`` the optimizer minimises

    f_lambda(X) = sum_i lambda_i F_i(X) / r_i + penalty(X)

with ``r`` the scenario's reference point (so the weights are scale-free: each objective counts
in units of its reference) and ``penalty`` the scalar cost's own penalty part
(``Objectives.penalty``, >= 1e4 per violated category, growing with the violation depth): the same
constraint handling the single-objective tables use. Budget: the run's ``budget`` split as evenly
as possible over the weights (the first ``budget % n`` weights get one more evaluation), each
weight's optimizer spends its share exactly (``max_evals``); each weight has its own seed,
``SeedSequence(seed).spawn(n)``. The run's front: the feasible non-dominated set of the weights'
best plans. The ``.npz`` keeps ``ws_weights`` (n, k), ``ws_best`` (n,) (best f_lambda) and
``ws_feasible`` (n,) per weight (what the report's weight-grid rankings read).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.moo.agents import MOResult, front_hypervolume, front_of

__all__ = ["DEFAULT_PARTITIONS", "run_weighted_sum", "weight_grid"]

#: Das-Dennis partitions of the default weight grid.
DEFAULT_PARTITIONS = 3


def weight_grid(k: int, partitions: int = DEFAULT_PARTITIONS) -> np.ndarray:
    """(n, k) the simplex lattice: every vector with entries in {0, 1/H, ..., 1} summing to 1."""
    from pymoo.util.ref_dirs import get_reference_directions

    return np.asarray(get_reference_directions("das-dennis", k, n_partitions=int(partitions)), dtype=np.float64)


def run_weighted_sum(
    optimizer: str, problem: Any, budget: int, pop_size: int, seed: int, partitions: int = DEFAULT_PARTITIONS
) -> MOResult:
    """One sweep of ``optimizer`` over the weight grid at a total of ``budget`` evaluations."""
    import optimizers

    W = weight_grid(len(problem.objective_names), partitions)
    n = W.shape[0]
    shares = np.full(n, budget // n, dtype=np.int64)
    shares[: budget % n] += 1
    if shares.min() < 1:
        raise ValueError(f"budget: {budget} evaluations cannot cover the {n} weights of the grid; allowed: >= {n}")
    scale = 1.0 / problem.reference_point
    seeds = [int(s.generate_state(1, np.uint64)[0]) for s in np.random.SeedSequence(int(seed)).spawn(n)]
    best_x = np.empty((n, problem.dim))
    best_f = np.empty(n)
    nfev = 0
    for j in range(n):  # one optimizer run per weight (each batched over its population)
        lam = W[j] * scale

        def f(X: np.ndarray, lam: np.ndarray = lam) -> np.ndarray:
            r = problem.evaluate_objectives(X)
            return r.F @ lam + r.penalty

        res = optimizers.minimize(
            f,
            problem.lower,
            problem.upper,
            algorithm=optimizer,
            pop_size=pop_size,
            seed=seeds[j],
            max_evals=int(shares[j]),
        )
        best_x[j], best_f[j] = res.x, res.fun
        nfev += int(res.nfev)
    r = problem.evaluate_objectives(best_x)
    curve = np.array(
        [
            front_hypervolume(problem, front_of(problem, best_x[: j + 1], r.F[: j + 1], r.G[: j + 1])[1])
            for j in range(n)
        ]
    )
    Xf, Ff, Gf = front_of(problem, best_x, r.F, r.G)
    arrays = {"ws_weights": W, "ws_best": best_f, "ws_feasible": r.feasible.astype(np.float64)}
    return MOResult(Xf, Ff, Gf, nfev, curve, arrays)
