"""Reference paths for calibration: the straight start-goal path and a few hand-made detours.

A detour is a polyline ``start -> via points -> goal``; its waypoints are placed along the
polyline at the spline's Greville fractions of arc length, so the smoothed path follows the
polyline closely (cutting its corners). errata E6 asks that on ``paper-single`` the straight path
and such detours cost about 150-250; ``uavplan plan`` prints them before planning.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uavplan_env.scenario import Scenario
from uavplan_env.world import spline

__all__ = ["PAPER_SINGLE_DETOURS", "reference_paths", "via_waypoints"]

#: Hand-made detours of paper-single (one via point each: x, y, z), chosen from the map: they
#: pass west of the (50, 50) peak and the (62, 62) no-fly zone, over radar 0's hemisphere rim,
#: climbing at most 42 degrees (the built-in climb limit is 45).
PAPER_SINGLE_DETOURS = {
    "detour west low (20, 40, 40)": [(20.0, 40.0, 40.0)],
    "detour west (30, 50, 50)": [(30.0, 50.0, 50.0)],
    "detour north-west (40, 60, 60)": [(40.0, 60.0, 60.0)],
    "detour west high (25, 45, 55)": [(25.0, 45.0, 55.0)],
}


def via_waypoints(sc: Scenario, vias_per_uav: Sequence[Sequence[Sequence[float]]]) -> np.ndarray:
    """(n_uav, n_waypoints, 3) waypoints along ``start -> vias -> goal`` of each UAV.

    ``vias_per_uav``: a list (one entry per UAV) of lists of (x, y, z) via points (may be empty).
    """
    if len(vias_per_uav) != sc.n_uav:
        raise ValueError(f"vias_per_uav: expected {sc.n_uav} lists of via points, got {len(vias_per_uav)}")
    g = spline.greville(sc.n_waypoints + 2)[1:-1]
    out = np.empty((sc.n_uav, sc.n_waypoints, 3))
    for u, vias in enumerate(vias_per_uav):
        pts = np.array([sc.starts[u], *[np.asarray(v, dtype=float) for v in vias], sc.goals[u]], dtype=float)
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        s = g * cum[-1]
        out[u] = np.stack([np.interp(s, cum, pts[:, k]) for k in range(3)], axis=-1)
    return out


def _generic_detours(sc: Scenario) -> dict[str, np.ndarray]:
    """Lateral (+-15 units) and climbing (+15) via points at each UAV's route midpoint."""
    res = {}
    mid = 0.5 * (sc.starts + sc.goals)
    d = sc.goals - sc.starts
    side = np.stack([-d[:, 1], d[:, 0], np.zeros(sc.n_uav)], axis=1)
    side /= np.maximum(np.linalg.norm(side, axis=1, keepdims=True), 1e-12)
    lo, hi = sc.box[:, 0], sc.box[:, 1]
    for label, off in (
        ("left 15", 15 * side),
        ("right 15", -15 * side),
        ("climb 15", np.tile([0.0, 0.0, 15.0], (sc.n_uav, 1))),
    ):
        via = np.clip(mid + off, lo, hi)
        res[f"detour {label}"] = via_waypoints(sc, [[v] for v in via])
    return res


def reference_paths(sc: Scenario) -> dict[str, np.ndarray]:
    """Name -> (n_uav, n_waypoints, 3): the straight path first, then hand-made detours."""
    from uavplan_env.cost.problem import PlanningProblem

    paths = {"straight": PlanningProblem(sc, backend="numpy").straight_line()}
    if sc.name == "paper-single" and sc.n_uav == 1:
        for k, v in PAPER_SINGLE_DETOURS.items():
            paths[k] = via_waypoints(sc, [v])
    else:
        paths.update(_generic_detours(sc))
    return paths
