"""The observation vector of every env, computed for a batch of UAVs at once.

Layout of one UAV's observation (float32, every entry inside finite bounds; values are clipped to
them). ``span = map_upper - map_lower`` per axis, ``p`` the UAV's position (its start, or its last
placed waypoint), ``g`` its goal, ``G = terrain_grid``, ``T = n_threats``, ``M`` the fleet size:

====================  =====================================================  ============
index                 field                                                  range
====================  =====================================================  ============
0..2                  position ``2 (p - map_lower) / span - 1``              [-1, 1]
3..5                  goal offset ``(g - p) / span``                         [-1, 1]
6                     fraction of waypoints placed ``k / K``                 [0, 1]
7                     clearance ``(p_z - h(p_x, p_y)) / span_z``             [-1, 1]
8 .. 8+G*G-1          local terrain ``(h(p_x + dx, p_y + dy) - p_z) / span_z``  [-1, 1]
                      on a G x G grid centred on the UAV, spacing
                      ``terrain_spacing * span_x`` (row-major, x slowest)
next 5*T              the T nearest threats by horizontal clearance           see below
                      (distance to the centre minus the radius), each
                      ``[dx / span_x, dy / span_y, (top - p_z) / span_z,
                      radius / span_x, kind]``; ``kind`` = 1 radar, -1 no-fly
                      zone, 0 empty slot (all zeros when fewer than T exist)  [-1, 1]
next 3*(M-1)          offsets of the other UAVs' positions ``(q - p) / span`` [-1, 1]
                      in agent order (fleet env only)
====================  =====================================================  ============

``h`` is the height of the world's top, ``max(ground, buildings)`` (a roof where a building stands,
else the ground), interpolated bilinearly from a raster of exact ``PathCost.surface_height``
values computed once per scenario (without buildings: ``PathCost.terrain_height``), with square cells of at most
``span_x / raster_cells`` (1 unit on a 100-unit map) chosen to divide the grid spacing, so one set
of bilinear weights serves the whole grid: no terrain evaluation per step; on ``paper-single`` the
interpolation error is below one unit at the steepest peaks and about 0.09 on average
(``tests/test_env_single.py``). Grid points off the map are clamped to its edge. A radar's
``top`` is the height of its dome above its centre; a no-fly zone's is the height of its cylinder.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from uavplan_env.envs.core import map_box

if TYPE_CHECKING:
    from uavplan_env.cost import PathCost
    from uavplan_env.scenario import Scenario

N_BASE = 8
RASTER_CELLS = 100
#: caps on the observation layout (the error text names each): G x G terrain samples, T threats,
#: and the terrain raster the samples are read from (nodes, float64)
MAX_TERRAIN_GRID = 101
TERRAIN_SPACING_RANGE = (1e-3, 1.0)
MAX_THREATS = 1000
MAX_RASTER_NODES = 4096 * 4096
N_THREAT_FEATURES = 5


def observation_size(terrain_grid: int, n_threats: int, n_uav: int = 1) -> int:
    """Length of one UAV's observation vector."""
    return N_BASE + terrain_grid * terrain_grid + N_THREAT_FEATURES * n_threats + 3 * (n_uav - 1)


def observation_bounds(terrain_grid: int, n_threats: int, n_uav: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` float32 arrays of the observation box."""
    n = observation_size(terrain_grid, n_threats, n_uav)
    low = np.full(n, -1.0, dtype=np.float32)
    high = np.ones(n, dtype=np.float32)
    low[6] = 0.0  # the fraction of waypoints placed
    return low, high


class ObservationBuilder:
    """Observation vectors for one scenario; threat tables and grid offsets precomputed.

    Args:
        scenario: the ``Scenario`` in use.
        cost: its ``PathCost`` (for the terrain height).
        terrain_grid: ``G``, odd, >= 1: the local terrain is sampled on a G x G grid.
        terrain_spacing: grid spacing as a fraction of the map's x span, > 0.
        n_threats: ``T`` >= 0, how many nearest threats are described.
        n_uav: ``M``, the fleet size (offsets to the other M - 1 UAVs are appended).
        raster_cells: cells per side of the terrain raster the heights are interpolated from.
    """

    def __init__(
        self,
        scenario: Scenario,
        cost: PathCost,
        terrain_grid: int,
        terrain_spacing: float,
        n_threats: int,
        n_uav: int = 1,
        raster_cells: int = RASTER_CELLS,
    ) -> None:
        check_layout(terrain_grid, terrain_spacing, n_threats)
        self.lo, self.hi = map_box(scenario)
        self.span = self.hi - self.lo
        self.inv_span = 1.0 / self.span
        self.pos_scale, self.pos_offset = 2.0 * self.inv_span, -2.0 * self.lo * self.inv_span - 1.0
        self.G, self.T, self.M = terrain_grid, n_threats, n_uav
        self._init_raster(cost, terrain_spacing * self.span[0], raster_cells)
        self.low, self.high = observation_bounds(terrain_grid, n_threats, n_uav)
        self.size = self.low.size
        t = np.concatenate(threat_table(scenario), axis=0)  # rows [x, y, radius, top, kind]
        self.threat_xy, self.threat_r = t[:, 0:2], t[:, 2]
        self.threat_rows = t[:, [0, 1, 3, 2, 4]]  # in feature order: x, y, top, radius, kind
        self.threat_scale = np.array([self.inv_span[0], self.inv_span[1], self.inv_span[2], self.inv_span[0], 1.0])

    def _init_raster(self, cost: PathCost, spacing: float, raster_cells: int) -> None:
        """Exact terrain heights on a square-celled raster whose cell divides the grid spacing.

        Every grid point around a UAV then sits at the same fractional position inside its cell,
        so one set of bilinear weights serves the whole G x G grid (and its centre, ``h(p)``).
        The raster is padded by edge values, which is clamping the coordinates to the map.
        """
        per = max(1, int(np.ceil(spacing / (self.span[0] / raster_cells) - 1e-9)))
        self.cell = spacing / per
        half = (self.G - 1) // 2
        self.pad = half * per + 1
        side = np.ceil(self.span[:2] / self.cell - 1e-9)  # cells in x, y (floats: a thin map's y may be huge)
        if float(side[0] + 1 + 2 * self.pad) * float(side[1] + 1 + 2 * self.pad) > MAX_RASTER_NODES:
            raise ValueError(
                f"terrain_grid {self.G} with terrain_spacing {spacing / self.span[0]:g} on a map of "
                f"{self.span[0]:g} x {self.span[1]:g} needs a terrain raster of more than "
                f"{MAX_RASTER_NODES} nodes (MAX_RASTER_NODES); allowed: a smaller terrain_grid or spacing"
            )
        n = side.astype(int) + 1 + 2 * self.pad  # nodes in x, y
        self.nx = int(n[0])
        gx = np.minimum(np.maximum(self.lo[0] + (np.arange(n[0]) - self.pad) * self.cell, self.lo[0]), self.hi[0])
        gy = np.minimum(np.maximum(self.lo[1] + (np.arange(n[1]) - self.pad) * self.cell, self.lo[1]), self.hi[1])
        # the top of the world: max(ground, roofs) where buildings stand (PathCost.surface_height)
        z = np.asarray(cost.surface_height(gx[None, :], gy[:, None]), dtype=np.float64)  # z[j, i] at (x_i, y_j)
        self.raster = z.ravel()
        self.max_ij = n - 2
        self._scalar = (float(self.lo[0]), float(self.lo[1]), 1.0 / self.cell, self.pad, int(n[0] - 2), int(n[1] - 2))
        ticks = (np.arange(self.G) - half) * per
        da, db = np.meshgrid(ticks, ticks, indexing="ij")  # a: x offset (slowest), b: y offset
        offsets = (db * self.nx + da).ravel()  # (G*G,) flat raster offsets of the grid points
        # ... and of the four corners of each point's cell: (x0, y0), (x1, y0), (x0, y1), (x1, y1)
        self.corner_offsets = offsets[:, None] + np.array([0, 1, self.nx, self.nx + 1])  # (G*G, 4)
        self.centre = half * self.G + half

    def terrain_heights(self, pos: np.ndarray) -> np.ndarray:
        """Bilinear terrain heights ``(R, G*G)`` on each UAV's grid (world units)."""
        if pos.shape[0] == 1:  # the single-UAV env's every step: the cell in Python scalars
            x0, y0, inv_cell, pad, max_i, max_j = self._scalar
            fx = (float(pos[0, 0]) - x0) * inv_cell + pad
            fy = (float(pos[0, 1]) - y0) * inv_cell + pad
            i, j = min(int(fx), max_i), min(int(fy), max_j)
            tx, ty = fx - i, fy - j
            w = np.array([(1.0 - tx) * (1.0 - ty), tx * (1.0 - ty), (1.0 - tx) * ty, tx * ty])
            return (self.raster[self.corner_offsets + (j * self.nx + i)] @ w)[None]
        f = (pos[:, 0:2] - self.lo[:2]) / self.cell + self.pad
        ij = np.minimum(f.astype(np.int64), self.max_ij)  # positions are inside the map: f >= pad
        t = f - ij  # (R, 2) the shared fractional position inside the cell
        s = 1.0 - t
        w = np.stack([s[:, 0] * s[:, 1], t[:, 0] * s[:, 1], s[:, 0] * t[:, 1], t[:, 0] * t[:, 1]], axis=1)  # (R, 4)
        corners = self.raster[(ij[:, 1] * self.nx + ij[:, 0])[:, None, None] + self.corner_offsets]  # (R, G*G, 4)
        return (corners @ w[:, :, None])[..., 0]

    def build(
        self, pos: np.ndarray, goal: np.ndarray, frac: np.ndarray | float, others: np.ndarray | None = None
    ) -> np.ndarray:
        """Observations ``(R, size)`` float32 for ``R`` UAVs.

        Args:
            pos, goal: ``(R, 3)`` world units, inside the map box.
            frac: ``(R,)`` (or a float for all) fraction of waypoints placed, in [0, 1].
            others: ``(R, M - 1, 3)`` positions of the other UAVs (fleet env), or None when M = 1.
        """
        r = pos.shape[0]
        out = np.empty((r, self.size))
        out[:, 0:3] = pos * self.pos_scale + self.pos_offset
        out[:, 3:6] = (goal - pos) * self.inv_span
        out[:, 6] = frac
        gg = self.G * self.G
        h = self.terrain_heights(pos)
        z = pos[:, 2:3]
        out[:, 8 : 8 + gg] = (h - z) * self.inv_span[2]
        out[:, 7] = -out[:, 8 + self.centre]
        col = 8 + gg
        if self.T:
            out[:, col : col + N_THREAT_FEATURES * self.T] = self._threat_features(pos)
            col += N_THREAT_FEATURES * self.T
        if self.M > 1:
            out[:, col:] = ((others - pos[:, None, :]) * self.inv_span).reshape(r, -1)
        # positions and offsets between points of the map box are in range by construction
        tail = out[:, 7:]
        np.minimum(np.maximum(tail, self.low[7:], out=tail), self.high[7:], out=tail)
        return out.astype(np.float32)

    def _threat_features(self, pos: np.ndarray) -> np.ndarray:
        r = pos.shape[0]
        feats = np.zeros((r, self.T, N_THREAT_FEATURES))
        n = self.threat_rows.shape[0]
        if n:
            d = self.threat_xy - pos[:, None, 0:2]  # (R, n, 2)
            clearance = np.hypot(d[..., 0], d[..., 1]) - self.threat_r
            take = min(n, self.T)
            order = np.argsort(clearance, axis=1, kind="stable")[:, :take]  # (R, take)
            origin = np.zeros((r, 1, N_THREAT_FEATURES))
            origin[:, 0, 0:3] = pos  # offsets of x, y and top; radius and kind as they are
            feats[:, :take] = (self.threat_rows[order] - origin) * self.threat_scale
        return feats.reshape(r, -1)


def check_layout(terrain_grid: object, terrain_spacing: object, n_threats: object) -> None:
    """Validate the observation-layout arguments."""
    if (
        isinstance(terrain_grid, bool)
        or not isinstance(terrain_grid, (int, np.integer))
        or terrain_grid < 1
        or terrain_grid % 2 == 0
        or terrain_grid > MAX_TERRAIN_GRID
    ):
        raise ValueError(
            f"terrain_grid must be an odd int in [1, {MAX_TERRAIN_GRID}] (MAX_TERRAIN_GRID), got {terrain_grid!r}"
        )
    lo, hi = TERRAIN_SPACING_RANGE
    if not (
        isinstance(terrain_spacing, (int, float, np.floating))
        and not isinstance(terrain_spacing, bool)
        and lo <= terrain_spacing <= hi
    ):  # NaN and inf fail the range, a huge int compares
        raise ValueError(
            f"terrain_spacing must be a number in [{lo:g}, {hi:g}] (a fraction of the map's x span), "
            f"got {terrain_spacing!r}"
        )
    if isinstance(n_threats, bool) or not isinstance(n_threats, (int, np.integer)) or not 0 <= n_threats <= MAX_THREATS:
        raise ValueError(f"n_threats must be an int in [0, {MAX_THREATS}] (MAX_THREATS), got {n_threats!r}")


def threat_table(scenario: Scenario) -> list[np.ndarray]:
    """The scenario's threats as ``[x, y, radius, top, kind]`` rows (radars kind 1, no-fly -1).

    Radars are ground-centred hemispheres ``(x, y, R)``: top ``R``; no-fly zones are cylinders
    ``(x, y, R, H)`` from the ground: top ``H``.
    """
    radars = np.asarray(scenario.radars, dtype=np.float64).reshape(-1, 3)
    nofly = np.asarray(scenario.nofly, dtype=np.float64).reshape(-1, 4)
    r = np.column_stack([radars[:, 0], radars[:, 1], radars[:, 2], radars[:, 2], np.ones(len(radars))])
    n = np.column_stack([nofly[:, 0], nofly[:, 1], nofly[:, 2], nofly[:, 3], -np.ones(len(nofly))])
    return [r.reshape(-1, 5), n.reshape(-1, 5)]
