"""A waypoint fit that keeps the polyline's verdict.

The least-squares fit (:func:`baselines.planners.base.fit_waypoints`) smooths the polyline's
corners, so the spline through its waypoints can cut a corner into an obstacle or climb steeper
than the polyline did: the path an optimizer or an env would fly is then infeasible while the
scored polyline is feasible. :func:`keep_verdict` searches for a feasible fit in that case: a short
CMA-ES repair from the least-squares fit, in the waypoints themselves (the free encoding, the map
box), ``sigma0`` :data:`REPAIR_SIGMA0` of the box, no restarts, at most :data:`REPAIR_EVALS`
evaluations of the cost, stopped at the first feasible fleet. It reports what it did; when no
feasible fit is found the least-squares fit is kept and the report says so (the fit's verdict is
always measured, never assumed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["REPAIR_EVALS", "REPAIR_SIGMA0", "fit_encoded", "keep_verdict", "spline_parameters"]

#: evaluations of the cost a repair may spend (about 0.1-0.3 s)
REPAIR_EVALS = 1500
#: the repair's CMA-ES step size, a fraction of the map box
REPAIR_SIGMA0 = 0.02


def keep_verdict(
    cost: Any, W: np.ndarray, fit_cost: Any, polyline_feasible: bool, seed: int = 0
) -> tuple[np.ndarray, Any, dict[str, Any]]:
    """(waypoints, their CostResult, report) for the least-squares fit ``W`` (n_uav, n_waypoints, 3)
    scored ``fit_cost`` (None: scored here): repaired when the polyline is feasible and the fit is not (module
    docstring). ``report``: ``method`` ("least-squares" | "least-squares + cmaes repair"),
    ``repair_evaluations``, ``kept_verdict`` (the fit is feasible exactly when the polyline is, or
    the polyline is infeasible)."""
    import optimizers

    report: dict[str, Any] = {"method": "least-squares", "repair_evaluations": 0}
    if fit_cost is None:
        fit_cost = cost(W[None])
    if not polyline_feasible or bool(fit_cost.feasible[0]):
        report["kept_verdict"] = not polyline_feasible or bool(fit_cost.feasible[0])
        return W, fit_cost, report
    sc = cost.scenario
    shape = W.shape
    lo = np.broadcast_to(sc.box[:, 0], shape).reshape(-1)
    hi = np.broadcast_to(sc.box[:, 1], shape).reshape(-1)
    found: list[np.ndarray] = []

    def objective(X: np.ndarray) -> np.ndarray:
        res = cost(X.reshape((-1, *shape)))
        ok = np.flatnonzero(res.feasible)
        if ok.size and not found:
            found.append(X[ok[int(np.argmin(res.total[ok]))]].copy())
        return res.total

    res = optimizers.minimize(
        objective,
        lo,
        hi,
        algorithm="cmaes",
        x0=np.clip(W.reshape(-1), lo, hi),
        seed=seed,
        max_evals=REPAIR_EVALS,
        sigma0=REPAIR_SIGMA0,
        restarts=0,
        callback=lambda opt: bool(found),  # stop at the first feasible fleet: the fit stays near the polyline
    )
    report["repair_evaluations"] = int(res.nfev)
    if not found:
        report["kept_verdict"] = False
        return W, fit_cost, report
    W2 = found[0].reshape(shape)
    report["method"] = "least-squares + cmaes repair"
    report["kept_verdict"] = True
    return W2, cost(W2[None]), report


def spline_parameters(problem: Any, polyline: np.ndarray, u: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) points equally spaced along UAV ``u``'s ``polyline`` (k, 3) and (m,) the spline parameter
    in [0, 1] at which ``problem``'s encoding places each: the chord-length fraction for ``"free"``;
    for ``"corridor"`` the point's fraction along the start-goal axis (horizontal projection), the
    spline's own parameter there (its stations are at the Greville abscissae, so the spline's axial
    position is exactly ``u |axis|``: linear precision)."""
    V = np.asarray(polyline, dtype=float)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(V, axis=0), axis=1))])
    s = np.linspace(0.0, cum[-1], m)
    Q = np.stack([np.interp(s, cum, V[:, k]) for k in range(3)], axis=1)
    sc = problem.scenario
    axis = (sc.goals[u] - sc.starts[u])[:2]
    if problem.encoding == "corridor" and float(axis @ axis) > 0:
        t = (Q[:, :2] - sc.starts[u][:2]) @ axis / float(axis @ axis)
    else:
        t = s / cum[-1] if cum[-1] > 0 else np.linspace(0.0, 1.0, m)
    return Q, np.clip(t, 0.0, 1.0)


def fit_encoded(problem: Any, polylines: list[np.ndarray]) -> np.ndarray:
    """(dim,) the decision vector of ``problem`` (a :class:`uavplan_env.PlanningProblem`) whose waypoint
    spline is closest in least squares to the ``polylines`` (one (k, 3) per UAV), within the box.

    The fit is made in the problem's own encoding, not by fitting waypoints and projecting them onto
    it: ``decode`` is affine (``W = D x + w0``), so the spline's points at the parameters
    :func:`spline_parameters` gives are affine in ``x`` and the fit is one bounded linear least-squares
    problem (``scipy.optimize.lsq_linear``, bounds ``[lower, upper]``) over ``8 n_samples`` points of
    every polyline. (The corridor projection of a free fit moves every waypoint along the axis to its
    station, and its spline can then leave a feasible polyline's corridor: on dense-threats such
    starts scored 1e4 while the fit scored 203-241, measured.)"""
    from scipy.optimize import lsq_linear

    from uavplan_env.world import spline

    sc = problem.scenario
    n_ctrl = sc.n_waypoints + 2
    m = 8 * sc.n_samples
    w0 = problem.decode(np.zeros(problem.dim))[0]  # (n_uav, n_waypoints, 3)
    D = problem.decode(np.eye(problem.dim))  # (dim, n_uav, n_waypoints, 3): decode is affine
    D = np.moveaxis(D - w0[None], 0, -1)  # (n_uav, n_waypoints, 3, dim)
    rows, rhs = [], []
    for u, V in enumerate(polylines):  # a loop over UAVs (few)
        Q, t = spline_parameters(problem, V, u, m)
        M = spline.design_matrix(n_ctrl, t)  # (m, n_ctrl)
        inner = M[:, 1:-1]
        rows.append(np.einsum("mk,kcd->mcd", inner, D[u]).reshape(-1, problem.dim))
        ends = np.outer(M[:, 0], sc.starts[u]) + np.outer(M[:, -1], sc.goals[u]) + inner @ w0[u]
        rhs.append((Q - ends).reshape(-1))
    lo, hi = np.asarray(problem.lower, dtype=float), np.asarray(problem.upper, dtype=float)
    res = lsq_linear(np.concatenate(rows), np.concatenate(rhs), bounds=(lo, hi), method="bvls")
    return np.clip(res.x, lo, hi)
