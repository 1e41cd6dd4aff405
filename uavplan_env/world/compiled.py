"""A scenario compiled once into the immutable array struct both cost backends read.

:func:`compile_scenario` turns a validated :class:`~uavplan_env.scenario.Scenario` into a
:class:`CompiledScenario` (a ``NamedTuple`` of float64/int64 arrays and scalars, which numba
takes as one argument): the fleet's endpoints, the map box used by the checks, the threat tables,
the terrain data, the limits in the forms the kernels compare against, and the dense spline basis
behind arc-length sampling. Nothing in it is rebuilt per call.

Arc-length sampling (see :mod:`uavplan_env.cost`): each path's spline is first evaluated at
``n_dense = DENSE_PER_INTERVAL * (n_samples - 1) + 1`` parameter-uniform points (``dense_first``,
``dense_weights``: the banded basis), and the ``n_samples`` samples are the points of that dense
polyline at ``j / (n_samples - 1)`` of its length.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, DTypeLike

from uavplan_env.world import spline

if TYPE_CHECKING:
    from uavplan_env.scenario import Scenario

__all__ = [
    "DENSE_PER_INTERVAL",
    "LIMIT_TOL",
    "WAYPOINT_LIMIT",
    "CompiledScenario",
    "building_arrays",
    "building_grid",
    "compile_scenario",
]

#: Dense parameter-uniform points per final sample interval. 8 keeps the chord-length error of
#: the arc length below 0.1 % on the optimised paths of the built-ins (tests/test_cost.py checks
#: equal spacing to 1 %) at a cost below one terrain evaluation per dense point.
DENSE_PER_INTERVAL = 8
#: Waypoint coordinates beyond +-WAYPOINT_LIMIT are scored as if at that limit: a waypoint 1e200
#: units off the map stays a finite (huge) out-of-map penalty instead of overflowing to inf/NaN.
WAYPOINT_LIMIT = 1e12
#: Tolerance of the flight limits, radians: an interval within LIMIT_TOL of ``climb_max`` or a turn
#: within LIMIT_TOL of ``theta_max`` passes ("must not exceed"), so that an interval at exactly 45.000
#: degrees is not flagged because ``tan(45 deg)`` rounds to 0.9999999999999999. The limits in the
#: forms the checks compare against (``tan_climb_max``, ``cos_theta_max``) include it; the violation
#: depths are measured from the limits themselves.
LIMIT_TOL = 1e-9
#: Most cells per axis of the uniform grid of building ids (:func:`building_grid`).
BUILDING_GRID_MAX = 256


class CompiledScenario(NamedTuple):
    """The cost model's view of one scenario (all arrays read-only float64 unless noted)."""

    starts: np.ndarray  # (n_uav, 3)
    goals: np.ndarray  # (n_uav, 3)
    check_box: np.ndarray  # (3, 2) map box widened by 1e-9 of its span (rounding of the spline)
    radars: np.ndarray  # (n_radar, 3) x, y, R
    nofly: np.ndarray  # (n_nofly, 4) x, y, R, H
    # buildings (building_arrays): every ring edge, building by building, and each prism's box
    bldg_edges: np.ndarray  # (n_edges, 4) x0, y0, x1, y1
    bldg_start: np.ndarray  # (n_bldg + 1,) int64: building b's edges are rows bldg_start[b]:bldg_start[b + 1]
    bldg_box: np.ndarray  # (n_bldg, 5) xlo, xhi, ylo, yhi of the footprint, roof z
    bldg_max_edges: int  # the most edges of one building
    # the uniform grid of building ids over the buildings' union box (building_grid)
    bgrid_frame: (
        np.ndarray
    )  # (8,) xlo, xhi, ylo, yhi of the union box, nx / width, ny / height, highest roof, max |x|, |y| of it
    bgrid_top: np.ndarray  # (nx * ny,) the highest roof listed in each cell (-inf in an empty cell)
    bgrid_n: np.ndarray  # (2,) int64 nx, ny
    bgrid_start: np.ndarray  # (nx * ny + 1,) int64: cell (i, j)'s ids are bgrid_ids[start[j*nx+i]:start[j*nx+i+1]]
    bgrid_ids: np.ndarray  # (n_refs,) int64 building ids, ascending within a cell
    terrain_constants: np.ndarray  # (7,) a..g
    peaks: np.ndarray  # (n_peak, 5) x, y, h, xs, ys
    combine_max: bool  # terrain: max(baseline, peaks) (else sum)
    use_grid: bool  # terrain baseline from grid_z (else analytic)
    grid_z: np.ndarray  # (ny, nx) heights (a 2x2 dummy without a grid)
    grid_extent: np.ndarray  # (4,) x0, x1, y0, y1
    min_clearance: float
    # the flight limits and speeds, one entry per UAV (Scenario.uav_setting: its [[uav]] value, else
    # the fleet-wide path.* / fleet.* value)
    theta_max: np.ndarray  # (n_uav,) turn limit between consecutive sample intervals, rad
    cos_theta_max: np.ndarray  # (n_uav,) cos(theta_max + LIMIT_TOL): a turn is flagged when its cosine is below it
    climb_max: np.ndarray  # (n_uav,) flight-path angle limit of a sample interval, rad
    tan_climb_max: np.ndarray  # (n_uav,) tan(climb_max + LIMIT_TOL); inf when climb_max = 90 degrees (no limit)
    speed_ratio: np.ndarray  # (n_uav,) speed / the fleet's fastest speed, in (0, 1] (exactly 1 when all are equal)
    leg_eps: float  # intervals shorter than this carry no direction
    safe_separation: float
    synchronous: bool  # J_m timing: all UAVs arrive together (else constant speed)
    n_samples: int
    dense_first: np.ndarray  # (n_dense,) int64: first control index of each dense row
    dense_weights: np.ndarray  # (4, n_dense) its basis weights (parameters evenly spaced in [0, 1])
    dense_spans: np.ndarray  # (n_spans + 1,) int64: row ranges sharing one first control index


def _ro(a: ArrayLike, dtype: DTypeLike = np.float64) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=dtype)
    a = a.copy() if a.flags.writeable else a  # never freeze the caller's array
    a.setflags(write=False)
    return a


def _cells(v: np.ndarray, lo: float, scale: float, n: int) -> np.ndarray:
    """Cell index of coordinates v on one grid axis (clamped to [0, n - 1]); the kernel's
    ``_kernels.grid_cell`` is the same formula, so both sides agree on every rounding."""
    return np.minimum(np.maximum((v - lo) * scale, 0.0), n - 1.0).astype(np.int64)


def building_grid(box: np.ndarray, cells: int | None = None) -> dict[str, Any]:
    """The uniform grid of building ids over the union of the footprints' boxes ``box`` (n, 5):
    ``cells`` per axis (None: ``ceil(2 sqrt(n))``, at most ``BUILDING_GRID_MAX``, about one building
    per cell for a city), each building listed in every cell its box touches. A segment then tests
    only the buildings of the cells it passes through (``_kernels.seg_buildings``)."""
    n = box.shape[0]
    if cells is None:
        cells = min(max(int(math.ceil(2.0 * math.sqrt(n))), 1), BUILDING_GRID_MAX)
    if n:
        xlo, xhi, ylo, yhi = (
            float(box[:, 0].min()),
            float(box[:, 1].max()),
            float(box[:, 2].min()),
            float(box[:, 3].max()),
        )
    else:
        xlo, xhi, ylo, yhi = 0.0, 1.0, 0.0, 1.0
    sx, sy = cells / (xhi - xlo), cells / (yhi - ylo)
    i0, i1 = _cells(box[:, 0], xlo, sx, cells), _cells(box[:, 1], xlo, sx, cells)
    j0, j1 = _cells(box[:, 2], ylo, sy, cells), _cells(box[:, 3], ylo, sy, cells)
    refs = [
        (j * cells + i, b)
        for b in range(n)
        for j in range(int(j0[b]), int(j1[b]) + 1)
        for i in range(int(i0[b]), int(i1[b]) + 1)
    ]
    ref = np.array(refs, dtype=np.int64).reshape(-1, 2)
    ref = ref[np.lexsort((ref[:, 1], ref[:, 0]))]
    start = np.searchsorted(ref[:, 0], np.arange(cells * cells + 1)).astype(np.int64)
    top = np.full(cells * cells, -np.inf)
    np.maximum.at(top, ref[:, 0], box[ref[:, 1], 4])
    high = float(box[:, 4].max()) if n else -np.inf
    return dict(
        bgrid_frame=_ro([xlo, xhi, ylo, yhi, sx, sy, high, max(abs(xlo), abs(xhi), abs(ylo), abs(yhi))]),
        bgrid_top=_ro(top),
        bgrid_n=_ro([cells, cells], np.int64),
        bgrid_start=_ro(start, np.int64),
        bgrid_ids=_ro(ref[:, 1], np.int64),
    )


def building_arrays(edges: np.ndarray, start: np.ndarray, box: np.ndarray) -> dict[str, Any]:
    """The building fields of a :class:`CompiledScenario` from the ring edges (n_edges, 4), their
    offsets ``start`` (n + 1,) and the prisms' boxes (n, 5) (footprint box, roof): the arrays and
    the grid of ids (:func:`building_grid`)."""
    return dict(
        bldg_edges=_ro(np.asarray(edges).reshape(-1, 4)),
        bldg_start=_ro(start, np.int64),
        bldg_box=_ro(np.asarray(box).reshape(-1, 5)),
        bldg_max_edges=int(np.diff(start).max(initial=0)),
        **building_grid(np.asarray(box).reshape(-1, 5)),
    )


def compile_scenario(sc: Scenario) -> CompiledScenario:
    """The :class:`CompiledScenario` of ``sc`` (a validated Scenario)."""
    box = sc.box
    span = box[:, 1] - box[:, 0]
    n_control = sc.n_waypoints + 2
    n_dense = DENSE_PER_INTERVAL * (sc.n_samples - 1) + 1
    first, weights, spans = spline.banded_basis(n_control, n_dense)
    grid = sc.height_grid
    theta = [math.radians(d) for d in sc.uav_setting("theta_max_deg")]
    climb_deg = sc.uav_setting("climb_max_deg")
    climb = [math.radians(d) for d in climb_deg]
    tan_c = [
        math.inf if d >= 90.0 else math.tan(min(c + LIMIT_TOL, math.pi / 2))
        for d, c in zip(climb_deg, climb, strict=True)
    ]
    speed = sc.uav_setting("speed")
    edges, estart = sc.buildings.edges()
    bbox = np.concatenate([sc.buildings.bbox(), sc.building_roofs[:, None]], axis=1)
    return CompiledScenario(
        starts=_ro(sc.starts),
        goals=_ro(sc.goals),
        check_box=_ro(np.stack([box[:, 0] - 1e-9 * span, box[:, 1] + 1e-9 * span], axis=1)),
        radars=_ro(sc.radars),
        nofly=_ro(sc.nofly),
        **building_arrays(edges, estart, bbox),
        terrain_constants=_ro(sc.terrain_constants),
        peaks=_ro(sc.peaks),
        combine_max=sc.terrain_combine == "max",
        use_grid=grid is not None,
        grid_z=_ro(grid.z if grid is not None else np.zeros((2, 2))),
        grid_extent=_ro(grid.extent if grid is not None else (0.0, 1.0, 0.0, 1.0)),
        min_clearance=float(sc.min_clearance),
        theta_max=_ro(theta),
        cos_theta_max=_ro([math.cos(min(t + LIMIT_TOL, math.pi)) for t in theta]),
        climb_max=_ro(climb),
        tan_climb_max=_ro(tan_c),
        speed_ratio=_ro(speed / speed.max()),
        leg_eps=1e-9 * float(span.max()),
        safe_separation=float(sc.safe_separation),
        synchronous=sc.timing == "synchronous",
        n_samples=int(sc.n_samples),
        dense_first=_ro(first, np.int64),
        dense_weights=_ro(weights),
        dense_spans=_ro(spans, np.int64),
    )
