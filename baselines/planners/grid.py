"""``astar``: a 3-D grid minimum-cost path (scikit-image's ``MCP_Geometric``), then shortcutting.

The map box is gridded at ``settings.resolution`` (isotropic cells, so grid moves keep their
angles); a cell is blocked when ``World.points_free`` (the cost's rules, obstacles inflated by
the margin) rejects its centre or it lies in a conflict sphere. Moves are the 26-neighbourhood
without the purely vertical ones; every kept move climbs at most 45 degrees, and moves steeper
than the scenario's ``climb_max`` are dropped (a 45-degree diagonal is kept at a 45-degree limit:
the limits pass at the limit). ``MCP_Geometric`` is Dijkstra's algorithm (A* with a zero
heuristic: the same optimal grid path) with each move's cost its length times the mean of its
two cells' costs: 1 for ``objective="length"``, ``w1 + (w2 / L0) (z - z_ref)^2`` for
``"cost"`` (the additive terms, as for the OMPL objective, :mod:`baselines.planners.sampling`).
The grid path is joined to the exact start and goal and shortcut with ``World.segments_free``
(exact threat tests, terrain every ``resolution``, the climb limit); for ``"cost"`` a shortcut
is taken only where it costs no more than the grid path it replaces (the same additive cost).
Its corners are then rounded to the turn limit (:mod:`baselines.planners.corners`).

In a metric scenario (``units = "m"``) the layers are ``resolution * tan(climb_max)`` apart
instead (at most ``resolution``), so that a face-diagonal move climbs just under the UAV's limit:
with isotropic cells no move climbs under 35.3 degrees (the cube diagonal), and a real UAV's limit
(the metric built-ins: 25 degrees) would leave the grid flat.

Deterministic: no randomness (the seed is unused); the time limit is not used either (the grid
search runs to completion; its time grows with the number of cells, (span / resolution)^3).
"""

from __future__ import annotations

import itertools
import math
from functools import partial
from typing import Any

import numpy as np

from baselines.planners.base import PlannerSettings, additive_cost, shortcut
from baselines.planners.corners import round_corners
from uavplan_env.world import World

__all__ = ["MAX_GRID_NODES", "check_grid", "grid_nodes", "plan_one"]

#: Most nodes of the grid (the map box at ``resolution``): each costs ~170 bytes in the search
#: (~0.7 GB at the cap); ``--resolution 0.05`` on the paper's 100^3 map asked for 59.7 GiB.
MAX_GRID_NODES = 4_000_000


def grid_nodes(box: np.ndarray, resolution: float, layer: float = 1.0) -> float:
    """Nodes of the grid of ``box`` (3, 2) at ``resolution`` (z steps ``resolution * layer``):
    prod(floor(span / step) + 1), as a float (no integer overflow for a tiny resolution)."""
    step = resolution * np.array([1.0, 1.0, layer])
    return float(np.prod(np.floor((box[:, 1] - box[:, 0]) / step) + 1.0))


def check_grid(box: np.ndarray, resolution: float, layer: float = 1.0) -> None:
    """``ValueError`` naming ``resolution`` when the grid of ``box`` would exceed :data:`MAX_GRID_NODES`
    (checked before anything is allocated), with the finest resolution the cap allows."""
    nodes = grid_nodes(box, resolution, layer)
    if nodes <= MAX_GRID_NODES:
        return
    lo, hi = resolution, float((box[:, 1] - box[:, 0]).max()) / min(layer, 1.0) + 1.0  # nodes fall as r grows
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if grid_nodes(box, mid, layer) > MAX_GRID_NODES else (lo, mid)
    raise ValueError(
        f"resolution: {resolution:g} world units grids the map box into {nodes:.3g} nodes; allowed: at most "
        f"{MAX_GRID_NODES} nodes (MAX_GRID_NODES), a resolution >= {hi:.4g} for this map"
    )


def _offsets(tan_climb_max: float, layer: float = 1.0) -> np.ndarray:
    """The grid moves whose climb passes the cost's check ``|dz| <= tan_climb_max * horizontal``
    (``World.tan_climb_max``, the planned UAV's entry of ``CompiledScenario.tan_climb_max``: the one
    place the limit is read, tolerance included); ``layer``: the z step over the x, y step."""
    out = []
    for d in itertools.product((-1, 0, 1), repeat=3):
        h = math.hypot(d[0], d[1])
        if h > 0 and abs(d[2]) * layer <= tan_climb_max * h:
            out.append(d)
    return np.array(out, dtype=np.intp)


def plan_one(
    world: World, start: np.ndarray, goal: np.ndarray, settings: PlannerSettings, avoid: np.ndarray, seed: int
) -> tuple[np.ndarray | None, dict[str, Any]]:
    """One UAV's polyline (k, 3) from ``start`` to ``goal`` on the grid, or None when the grid
    has no path; and details (cells, grid vertices)."""
    from skimage.graph import MCP_Geometric

    sc = world.scenario
    r = settings.scale()[0]
    layer = min(1.0, world.tan_climb_max * (1.0 - 1e-9)) if sc.units == "m" else 1.0  # module docstring
    step = np.array([r, r, r * layer])
    box = sc.box
    check_grid(box, r, layer)
    n = np.floor((box[:, 1] - box[:, 0]) / step).astype(int) + 1
    axes = [box[i, 0] + step[i] * np.arange(n[i]) for i in range(3)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    P = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    free = world.points_free(P).free
    if len(avoid):
        d2 = ((P[:, None, :] - avoid[None, :, :3]) ** 2).sum(axis=-1)
        free &= (d2 >= avoid[None, :, 3] ** 2).all(axis=1)
    w1, w2, _ = sc.weights
    z_ref = 0.5 * (start[2] + goal[2])
    k = w2 / float(np.linalg.norm(goal - start))
    if settings.objective == "length":
        cell = np.ones(P.shape[0])
    else:
        cell = w1 + k * (P[:, 2] - z_ref) ** 2
    costs = np.where(free, cell, np.inf).reshape(tuple(n))

    def nearest_free(p: np.ndarray) -> tuple[int, ...] | None:
        """The free cell nearest to p that p reaches by a free segment (within 3 cells), else None."""
        lo = np.maximum(np.floor((p - box[:, 0]) / step).astype(int) - 3, 0)
        hi = np.minimum(lo + 8, n)
        block = np.ravel_multi_index(
            np.stack(np.meshgrid(*[np.arange(lo[i], hi[i]) for i in range(3)], indexing="ij")).reshape(3, -1), tuple(n)
        )
        idx = block[free[block]]
        if not len(idx):
            return None
        ok = world.segments_free(np.repeat(p[None], len(idx), axis=0), P[idx], r).free
        if not ok.any():
            return None
        cand = idx[ok]
        k = cand[np.argmin(np.linalg.norm(P[cand] - p, axis=1))]
        return tuple(int(v) for v in np.unravel_index(k, tuple(n)))

    a, b = nearest_free(start), nearest_free(goal)
    info: dict[str, Any] = {"cells": int(P.shape[0]), "free_cells": int(free.sum())}
    if a is None or b is None:
        return None, info
    sampling = None if layer == 1.0 else (1.0, 1.0, layer)  # move lengths in x, y steps
    mcp = MCP_Geometric(costs, offsets=_offsets(world.tan_climb_max, layer), sampling=sampling)
    cum, _ = mcp.find_costs([a], [b])
    if not np.isfinite(cum[b]):
        return None, info
    cells = np.array(mcp.traceback(b), dtype=float)
    V = np.concatenate([start[None], box[:, 0] + step * cells, goal[None]])
    info["grid_vertices"] = int(len(cells))
    # "cost": a shortcut must not cost more than the grid path it replaces (a plain shortcut turned
    # the objective's level stretch at z_ref into a straight climb: docs/planners.md, "A* and the cost")
    V = shortcut(
        world, V, r, avoid, None if settings.objective == "length" else partial(additive_cost, w1=w1, k=k, z_ref=z_ref)
    )
    V, corner_info = round_corners(world, V, r, avoid)  # the turn limit, which no grid move sees
    info.update(corner_info)
    info["vertices"] = int(V.shape[0])
    return V, info
