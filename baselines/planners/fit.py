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

__all__ = ["REPAIR_EVALS", "REPAIR_SIGMA0", "keep_verdict"]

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
