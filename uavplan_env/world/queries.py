"""The world of a scenario as public, batched validity queries, and the rules the cost model uses.

``World(scenario, margin=0.0)`` answers, for arrays of points and straight segments:

* ``points_free(P)`` -> :class:`Verdict`: is each point free, and if not, why ("terrain": less
  than ``min_clearance`` above the ground; "radar": inside a radar's sphere (ground-centred, so
  its upper half is the hemisphere); "no-fly": inside a no-fly cylinder (z from 0 to H);
  "building": inside a building's prism (footprint by the even-odd rule, z at most the roof);
  "out-of-map": outside the map box);
* ``segments_free(A, B, resolution=...)`` -> :class:`Verdict`: is each straight segment A->B
  free: exact against the radar spheres, the no-fly cylinders (closest approach of the
  segment, not samples) and the buildings (:func:`building_hits`: the segment clipped to z <= roof,
  split at its crossings of the footprint's edges, each piece's midpoint tested), inside the box iff
  both ends are (the box is convex), terrain clearance
  at both ends and at points at most ``resolution`` world units apart in between (``None``:
  ends only, which is what the cost checks on its sample intervals), and the flight-path angle
  against ``climb_max`` ("climb", when ``limits=True``) of the World's UAV (``World(sc, uav=u)``
  or ``world.for_uav(u)``; default UAV 0: in a scenario without per-UAV limits, the fleet-wide one);
* ``clearance(P)`` -> (N,): the signed distance of each point to the nearest constraint
  (terrain: vertical height above ``min_clearance``; radars and no-fly zones: Euclidean
  distance to the sphere / solid cylinder / building prism; the box: distance to its nearest face); negative
  inside a constraint, so ``clearance(P) > 0`` implies ``points_free(P).free``.

One set of rules. The functions below (:func:`terrain_gap`, :func:`box_excess`,
:func:`radar_d2`, :func:`nofly_d2`, :func:`climb_excess`, :func:`turn_cos`) are the rules:
:func:`uavplan_env.cost.raw_from_samples`, the numpy reference of the cost model, computes
its verdicts by calling them on the arc-length samples and their intervals, and the numba kernel
of :mod:`uavplan_env._kernels` is the compiled twin of that reference, reading the same
:class:`~uavplan_env.world.compiled.CompiledScenario` limits (tests/test_cost.py compares them to
float rounding; tests/test_world.py checks the cost's verdicts against these queries on
thousands of random paths per built-in scenario). A planner that checks its motions with a
``World`` of the scenario therefore uses the cost's own rules.

``margin`` (world units, >= 0) inflates the obstacles for a planner: radar and no-fly radii
(and no-fly heights) grow by ``margin``, building footprints are buffered by it (shapely, mitred
corners: they contain the exact offset) and their roofs raised by it, and the terrain clearance
grows by ``margin``; the map box
is not shrunk (starts and goals may sit on it). ``World(sc)`` (margin 0) is the cost's world.

Limits at the limit: an interval within :data:`~uavplan_env.world.compiled.LIMIT_TOL` radians of
``climb_max`` or ``theta_max`` passes ("must not exceed"), so a 45.000-degree climb is not
flagged through the rounding of ``tan(45 deg)``.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uavplan_env._arrays import float_array, short
from uavplan_env._backend import select_backend
from uavplan_env.errors import ArgumentError, ArgumentTypeError
from uavplan_env.scenario import Scenario, load_scenario
from uavplan_env.scenario.buildings import inside_rings
from uavplan_env.scenario.terrain import ground_height
from uavplan_env.terms import BUILDING, CATEGORIES, CLIMB, NOFLY, OUT_OF_MAP, RADAR, TERRAIN
from uavplan_env.world.compiled import CompiledScenario, building_arrays, compile_scenario

__all__ = [
    "Verdict",
    "World",
    "box_excess",
    "building_hits",
    "building_top",
    "climb_excess",
    "nofly_d2",
    "radar_d2",
    "seg_point_d2",
    "terrain_gap",
    "turn_cos",
]

#: The categories a World query can name, in CATEGORIES order (the reason strings join them).
WORLD_CATEGORIES = (TERRAIN, RADAR, NOFLY, BUILDING, OUT_OF_MAP, CLIMB)
#: Segment-building pairs per block of the candidate search and of the exact test of
#: :func:`building_hits` (bounds its temporaries to a few tens of MiB whatever the query).
_PAIR_BLOCK = 1 << 22
#: Most terrain samples one ``segments_free`` / ``segment_ok`` call may test (the sum over its
#: segments of ``ceil(length / resolution) + 1``): a segment 1e15 long, or ``resolution=1e-9``,
#: would otherwise run for minutes (numba) or ask for terabytes (numpy); the cap is about a second of work.
MAX_SEGMENT_SAMPLES = 1 << 20


# ---------------------------------------------------------------------- the rules (numpy, batched)
def ground(cs: CompiledScenario, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Ground height at (x, y) (any broadcast shape), world units."""
    return ground_height(
        x,
        y,
        cs.terrain_constants,
        cs.peaks,
        "max" if cs.combine_max else "sum",
        cs.grid_z if cs.use_grid else None,
        cs.grid_extent,
    )


def terrain_gap(cs: CompiledScenario, P: np.ndarray) -> np.ndarray:
    """(...,) ``min_clearance - (z - ground)`` of points P (..., 3): > 0 is a terrain violation."""
    return cs.min_clearance - (P[..., 2] - ground(cs, P[..., 0], P[..., 1]))


def box_excess(cs: CompiledScenario, P: np.ndarray) -> np.ndarray:
    """(...,) summed distance of points P (..., 3) outside the check box per axis (0 inside)."""
    box = cs.check_box
    return (np.maximum(box[:, 0] - P, 0.0) + np.maximum(P - box[:, 1], 0.0)).sum(axis=-1)


def seg_point_d2(p0: np.ndarray, d: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Squared distance from points ``c`` to segments ``p0 + t d``, t in [0, 1] (broadcast)."""
    w = c - p0
    dd = np.einsum("...k,...k->...", d, d)
    t = np.einsum("...k,...k->...", w, d) / np.where(dd > 0, dd, 1.0)
    t = np.clip(t, 0.0, 1.0)
    q = w - t[..., None] * d
    return np.einsum("...k,...k->...", q, q)


def radar_d2(cs: CompiledScenario, p0: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(..., n_radar) squared closest distance of segments ``p0 + t d`` (t in [0, 1]; p0, d
    (..., 3)) to each radar's ground centre; inside iff ``< R^2`` (R = ``cs.radars[:, 2]``)."""
    c = np.zeros((cs.radars.shape[0], 3))
    c[:, :2] = cs.radars[:, :2]
    return seg_point_d2(p0[..., None, :], d[..., None, :], c)


def nofly_d2(cs: CompiledScenario, p0: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(..., n_nofly) squared closest horizontal distance to each no-fly axis of the part of
    segment ``p0 + t d`` inside the zone's height slab [0, H] (inf when it misses the slab);
    inside iff ``< R^2``."""
    cx, cy, h = cs.nofly[:, 0], cs.nofly[:, 1], cs.nofly[:, 3]
    z0 = p0[..., 2][..., None]
    dz = d[..., 2][..., None]
    flat = dz == 0
    dzs = np.where(flat, 1.0, dz)
    ta = (0.0 - z0) / dzs
    tb = (h - z0) / dzs
    lo = np.where(flat, np.where((z0 >= 0) & (z0 <= h), 0.0, 2.0), np.maximum(0.0, np.minimum(ta, tb)))
    hi = np.where(flat, 1.0, np.minimum(1.0, np.maximum(ta, tb)))
    ok = lo <= hi
    wx = cx - p0[..., 0][..., None]
    wy = cy - p0[..., 1][..., None]
    dx = d[..., 0][..., None]
    dy = d[..., 1][..., None]
    dd = dx * dx + dy * dy
    t = np.where(dd > 0, (wx * dx + wy * dy) / np.where(dd > 0, dd, 1.0), 0.0)
    t = np.clip(t, lo, np.maximum(lo, hi))
    qx = wx - t * dx
    qy = wy - t * dy
    return np.where(ok, qx * qx + qy * qy, np.inf)


def _building_pairs(
    cs: CompiledScenario, p0: np.ndarray, d: np.ndarray, seg: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The exact test of segments ``p0[seg] + t d[seg]`` against buildings ``b`` (M pairs):
    (inside (M,) bool, the fraction of t in [0, 1] inside the prism (M,)). The rule: clip t to the
    roof's half-space z <= roof, split [lo, hi] at the segment's crossings of the ring edges,
    and test each piece's midpoint by the even-odd rule (:func:`~uavplan_env.scenario.buildings.inside_rings`);
    a degenerate piece (lo = hi, or a point) tests its one point. The numba kernel's
    ``seg_building`` is the same arithmetic, step by step."""
    x0, y0, z0 = p0[seg, 0], p0[seg, 1], p0[seg, 2]
    dx, dy, dz = d[seg, 0], d[seg, 1], d[seg, 2]
    roof = cs.bldg_box[b, 4]
    flat = dz == 0.0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        tr = (roof - z0) / np.where(flat, 1.0, dz)
    lo = np.where(flat | (dz > 0.0), 0.0, np.maximum(0.0, tr))
    hi = np.where(flat, 1.0, np.where(dz > 0.0, np.minimum(1.0, tr), 1.0))
    ok = np.where(flat, z0 <= roof, lo <= hi)
    k = cs.bldg_max_edges
    first, count = cs.bldg_start[b], cs.bldg_start[b + 1] - cs.bldg_start[b]
    rows = first[:, None] + np.arange(k)
    E = np.where(
        (np.arange(k) < count[:, None])[..., None], cs.bldg_edges[np.minimum(rows, len(cs.bldg_edges) - 1)], np.nan
    )
    ax, ay, bx, by = (E[..., i] for i in range(4))
    ex, ey = bx - ax, by - ay
    den = dx[:, None] * ey - dy[:, None] * ex
    wx, wy = ax - x0[:, None], ay - y0[:, None]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = (wx * ey - wy * ex) / den
        sp = (wx * dy[:, None] - wy * dx[:, None]) / den
    cross = (den != 0.0) & (sp >= 0.0) & (sp <= 1.0) & (t > lo[:, None]) & (t < hi[:, None])
    c = np.sort(np.where(cross, t, np.inf), axis=1)
    nv = cross.sum(axis=1)
    c = np.where(np.isinf(c), hi[:, None], c)
    ts = np.concatenate([lo[:, None], c, hi[:, None]], axis=1)  # (M, k + 2)
    mid = 0.5 * (ts[:, :-1] + ts[:, 1:])  # (M, k + 1)
    px = x0[:, None] + mid * dx[:, None]
    py = y0[:, None] + mid * dy[:, None]
    piece = (np.arange(k + 1) <= nv[:, None]) & ok[:, None]
    inside = piece & inside_rings(px, py, E[:, None, :, :])
    return inside.any(axis=1), np.where(inside, ts[:, 1:] - ts[:, :-1], 0.0).sum(axis=1)


def building_hits(cs: CompiledScenario, p0: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segments ``p0 + t d`` (t in [0, 1]; p0, d (N, 3)) against every building: (inside any
    prism (N,) bool, summed length inside the prisms (N,), world units). Candidates are the
    buildings whose box (footprint box, z <= roof) meets the segment's box; each candidate pair gets
    the exact test (:func:`_building_pairs`). A point (d = 0) is inside iff it is in a prism."""
    N = p0.shape[0]
    hit = np.zeros(N, dtype=bool)
    inside = np.zeros(N)
    nb = cs.bldg_box.shape[0]
    if not nb or not N:
        return hit, inside
    p1 = p0 + d
    lo, hi = np.minimum(p0, p1), np.maximum(p0, p1)
    bb = cs.bldg_box
    step = max(1, _PAIR_BLOCK // (8 * nb))
    segs, blds = [], []
    for a in range(0, N, step):  # the candidate search in blocks of segments (memory, not speed)
        sl = slice(a, a + step)
        near = (
            (lo[sl, 0, None] <= bb[:, 1])
            & (hi[sl, 0, None] >= bb[:, 0])
            & (lo[sl, 1, None] <= bb[:, 3])
            & (hi[sl, 1, None] >= bb[:, 2])
            & (lo[sl, 2, None] <= bb[:, 4])
        )
        i, j = np.nonzero(near)
        segs.append(i + a)
        blds.append(j)
    seg, b = np.concatenate(segs), np.concatenate(blds)
    block = max(1, _PAIR_BLOCK // (4 * (cs.bldg_max_edges + 2) ** 2))
    for a in range(0, seg.shape[0], block):
        s, q = seg[a : a + block], b[a : a + block]
        h, frac = _building_pairs(cs, p0, d, s, q)
        hit[s[h]] = True
        # summed per segment in building order (pairs are sorted by segment, then building), as the kernel
        inside += np.bincount(s, weights=np.where(h, frac, 0.0), minlength=N)
    return hit, inside * np.linalg.norm(d, axis=-1)


def building_top(cs: CompiledScenario, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N,) the highest roof of the buildings whose footprint holds each point (x, y) (N,) by the
    even-odd rule (-inf where none does): with the ground, the surface a UAV sees from above."""
    N = x.shape[0]
    top = np.full(N, -np.inf)
    bb = cs.bldg_box
    if not bb.shape[0] or not N:
        return top
    step = max(1, _PAIR_BLOCK // (8 * bb.shape[0]))
    k = cs.bldg_max_edges
    for a in range(0, N, step):
        xs, ys = x[a : a + step], y[a : a + step]
        i, b = np.nonzero(
            (bb[:, 0] <= xs[:, None])
            & (xs[:, None] <= bb[:, 1])
            & (bb[:, 2] <= ys[:, None])
            & (ys[:, None] <= bb[:, 3])
        )
        if not i.size:
            continue
        rows = cs.bldg_start[b][:, None] + np.arange(k)
        valid = (np.arange(k) < (cs.bldg_start[b + 1] - cs.bldg_start[b])[:, None])[..., None]
        E = np.where(valid, cs.bldg_edges[np.minimum(rows, len(cs.bldg_edges) - 1)], np.nan)
        inside = inside_rings(xs[i], ys[i], E)
        np.maximum.at(top, a + i[inside], bb[b[inside], 4])
    return top


def uav_limit(values: np.ndarray, uav: int | None) -> np.ndarray:
    """One per-UAV limit of the CompiledScenario (``values`` (n_uav,)) for a rule: UAV ``uav``'s
    value (a 0-d array), or with ``uav=None`` every UAV's, shaped (n_uav, 1) to broadcast over
    per-interval arrays (..., n_uav, n_intervals) (the cost's layout)."""
    return values[:, None] if uav is None else values[uav]


def climb_excess(cs: CompiledScenario, d: np.ndarray, uav: int | None = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flight-path angle check of intervals d (..., 3) against the climb limit of UAV ``uav``
    (``None``: d is (..., n_uav, n_intervals, 3), each UAV against its own, :func:`uav_limit`):
    (bad, depth = (angle - climb_max)+ in rad, slope |dz| / horizontal (inf for a vertical
    interval, 0 for a degenerate one)). Intervals no longer than ``cs.leg_eps`` carry no direction
    and pass."""
    valid = np.linalg.norm(d, axis=-1) > cs.leg_eps
    h = np.hypot(d[..., 0], d[..., 1])
    adz = np.abs(d[..., 2])
    bad = valid & (adz > uav_limit(cs.tan_climb_max, uav) * h)
    depth = np.where(bad, np.maximum(np.arctan2(adz, h) - uav_limit(cs.climb_max, uav), 0.0), 0.0)
    slope = np.where(h > 0, adz / np.where(h > 0, h, 1.0), np.where(adz > 0, np.inf, 0.0))
    return bad, depth, np.where(valid, slope, 0.0)


def turn_cos(cs: CompiledScenario, S: np.ndarray, uav: int | None = 0) -> tuple[np.ndarray, np.ndarray]:
    """Turning cosines of the polylines S (..., n, 3) between consecutive non-degenerate
    intervals (each interval against the last non-degenerate one before it): (cos (..., n - 1)
    with 1 where no turn is defined, bad = ``cos < cos_theta_max`` of UAV ``uav``; ``None``: S is
    (..., n_uav, n, 3), each UAV against its own limit, :func:`uav_limit`)."""
    a = np.diff(S, axis=-2)
    n = np.linalg.norm(a, axis=-1)
    valid = n > cs.leg_eps
    idx = np.arange(a.shape[-2])
    last = np.maximum.accumulate(np.where(valid, idx, -1), axis=-1)  # last valid leg <= j
    prev = np.concatenate([np.full(last.shape[:-1] + (1,), -1), last[..., :-1]], axis=-1)  # last valid < j
    use = valid & (prev >= 0)
    pidx = np.maximum(prev, 0)
    ap = np.take_along_axis(a, pidx[..., None], axis=-2)
    npv = np.take_along_axis(n, pidx, axis=-1)
    dot = np.einsum("...k,...k->...", ap, a)
    cos = np.where(use, np.clip(dot / np.where(use, npv * n, 1.0), -1.0, 1.0), 1.0)
    return cos, cos < uav_limit(cs.cos_theta_max, uav)


def _reasons(flags: np.ndarray) -> np.ndarray:
    """(N,) reason strings of flags (N, len(CATEGORIES)) bool, categories "+"-joined."""
    out = np.full(flags.shape[0], "", dtype=object)
    for c in WORLD_CATEGORIES:
        hit = flags[:, c]
        out[hit] = np.where(out[hit] == "", CATEGORIES[c], out[hit] + "+" + CATEGORIES[c])
    return out.astype(str)


@dataclass
class Verdict:
    """Answer of a World query on N points or segments: ``free`` (N,) bool; ``reason`` (N,) str
    ("" when free, else the violated categories "+"-joined in CATEGORIES order); ``flags``
    (N, len(CATEGORIES)) bool, one column per category (``uavplan_env.terms`` codes)."""

    free: np.ndarray
    reason: np.ndarray
    flags: np.ndarray

    def __len__(self) -> int:
        return int(self.free.shape[0])


def _rings_of(poly: Any) -> list[np.ndarray]:
    """The rings of a shapely polygon as (k, 2) arrays without the closing repeat."""
    return [np.asarray(r.coords)[:-1, :2] for r in (poly.exterior, *poly.interiors)]


def _edges_of(rings: list[list[np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    rows = [np.concatenate([r, np.roll(r, -1, axis=0)], axis=1) for rr in rings for r in rr]
    start = np.concatenate([[0], np.cumsum([sum(len(r) for r in rr) for rr in rings])])
    return np.concatenate(rows), start.astype(np.int64)


def _footprint_polygons(sc: Scenario, margin: float) -> np.ndarray:
    """The footprints as shapely polygons (an object array), buffered by ``margin`` when > 0
    (mitred corners, which contain the exact offset)."""
    import shapely

    polys = [shapely.Polygon(r[0], holes=list(r[1:]) or None) for r in sc.buildings.footprints]
    if margin:
        polys = [shapely.buffer(p, margin, join_style="mitre") for p in polys]
    out = np.empty(len(polys), dtype=object)
    out[:] = polys
    return out


def _inflated_buildings(sc: Scenario, margin: float) -> dict[str, Any]:
    """The building fields of a CompiledScenario with every footprint buffered by ``margin``
    (:func:`_footprint_polygons`) and every roof raised by it."""
    grown = _footprint_polygons(sc, margin)
    rings = [_rings_of(g) for g in grown]
    edges, start = _edges_of(rings)
    box = np.array([[*g.bounds[0::2], *g.bounds[1::2]] for g in grown]).reshape(-1, 4)
    box = np.concatenate([box, (sc.building_roofs + margin)[:, None]], axis=1)
    return building_arrays(edges, start, box)


class World:
    """Batched validity queries of one scenario (module docstring). ``scenario``: a Scenario or
    a built-in name / TOML path; ``margin``: obstacle inflation in world units (>= 0);
    ``backend``: "auto" (numba when installed), "numba" (the cost kernel's own segment tests,
    :func:`uavplan_env._kernels.world_segments`) or "numpy" (the rule functions above); the two
    give identical verdicts (tests/test_world.py). ``uav``: the UAV whose flight limits the
    segment queries check (its climb limit, ``Scenario.uav_setting("climb_max_deg")``), an index in
    [0, n_uav); default 0, which is the fleet-wide ``path.climb_max_deg`` unless UAV 0's [[uav]]
    table gives its own. A planner of a heterogeneous fleet asks ``world.for_uav(u)`` for UAV u."""

    def __init__(self, scenario: Scenario | str, margin: float = 0.0, backend: str = "auto", uav: int = 0):
        if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not np.isfinite(margin) or margin < 0:
            raise ArgumentError(f"margin: got {short(margin)}; allowed: a finite number >= 0 (world units)")
        self.backend = select_backend("World", backend)
        self.scenario = load_scenario(scenario)
        self.uav = self._uav(uav)
        self.margin = float(margin)
        cs = compile_scenario(self.scenario)
        if margin:
            radars = cs.radars.copy()
            radars[:, 2] += margin
            nofly = cs.nofly.copy()
            nofly[:, 2:4] += margin
            for a in (radars, nofly):  # read-only like every CompiledScenario array: one kernel signature
                a.setflags(write=False)
            cs = cs._replace(radars=radars, nofly=nofly, min_clearance=cs.min_clearance + margin)
            if len(self.scenario.buildings):
                cs = cs._replace(**_inflated_buildings(self.scenario, margin))
        self.compiled = cs
        self._footprints: Any = None  # shapely polygons of cs's buildings, built by the first clearance query

    def _uav(self, uav: Any) -> int:
        n = self.scenario.n_uav
        if isinstance(uav, bool) or not isinstance(uav, (int, np.integer)) or not 0 <= uav < n:
            raise ArgumentError(f"uav: got {short(uav)}; allowed: a UAV index, an integer in [0, {n})")
        return int(uav)

    def for_uav(self, uav: int) -> World:
        """This World checking the flight limits of UAV ``uav`` instead (the compiled scenario is
        shared, nothing is recompiled)."""
        other = copy.copy(self)
        other.uav = self._uav(uav)
        return other

    @property
    def tan_climb_max(self) -> float:
        """The climb check's limit of this World's UAV: a segment is flagged "climb" when
        ``|dz| > tan_climb_max * horizontal`` (tolerance included, ``CompiledScenario``)."""
        return float(self.compiled.tan_climb_max[self.uav])

    @staticmethod
    def _points(P: ArrayLike, name: str) -> np.ndarray:
        A = float_array(P, name, "points (N, 3) or (3,) of finite real coordinates")
        if A.ndim == 1:
            A = A[None]
        if A.ndim != 2 or A.shape[1] != 3:
            raise ArgumentError(f"{name}: expected shape (N, 3) or (3,), got {A.shape}")
        if not np.all(np.isfinite(A)):
            raise ArgumentError(f"{name}: contains NaN or inf; allowed: finite coordinates")
        return A

    @staticmethod
    def _resolution(resolution: Any) -> float | None:
        allowed = "a finite number > 0 (world units) or None"
        if resolution is None:
            return None
        if isinstance(resolution, (bool, np.bool_)) or not isinstance(
            resolution, (int, float, np.integer, np.floating)
        ):
            raise ArgumentTypeError(f"resolution: got {short(resolution)}; allowed: {allowed}")
        if not (np.isfinite(resolution) and resolution > 0):
            raise ArgumentError(f"resolution: got {resolution!r}; allowed: {allowed}")
        return float(resolution)

    @staticmethod
    def _pieces(d: np.ndarray, resolution: float | None) -> np.ndarray:
        """(N,) int64 pieces ``ceil(length / resolution)`` (>= 1) of the segments d (N, 3) the terrain
        is tested on; ``ArgumentError`` when their samples would exceed MAX_SEGMENT_SAMPLES."""
        if resolution is None:
            return np.ones(d.shape[0], dtype=np.int64)
        k = np.maximum(np.ceil(np.linalg.norm(d, axis=1) / resolution), 1.0)  # float: 1e24 does not wrap
        total = float(k.sum()) + k.shape[0]
        if total > MAX_SEGMENT_SAMPLES:
            raise ArgumentError(
                f"resolution: {resolution!r} world units on segments {float(np.linalg.norm(d, axis=1).sum()):.6g} "
                f"units long in all would test {total:.3g} terrain samples; allowed: at most {MAX_SEGMENT_SAMPLES} "
                "per call (MAX_SEGMENT_SAMPLES): a coarser resolution, shorter segments or fewer per call"
            )
        return k.astype(np.int64)

    def ground(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height at (x, y) (broadcast arrays), world units."""
        allowed = "real numbers (arrays broadcasting together)"
        return ground(self.compiled, float_array(x, "x", allowed), float_array(y, "y", allowed))

    def _kernel_flags(self, A: np.ndarray, B: np.ndarray, resolution: float | None, limits: bool) -> np.ndarray:
        from uavplan_env import _kernels

        flags = np.zeros((A.shape[0], len(CATEGORIES)), dtype=bool)
        # writable C arrays always: numba compiles a read-only array (a Scenario's starts) as
        # another type, i.e. a second compile of the kernel (uavplan_env.warmup warms this one)
        _kernels.world_segments(
            self.compiled,
            np.require(A, np.float64, ("C", "W")),
            np.require(B, np.float64, ("C", "W")),
            0.0 if resolution is None else float(resolution),
            limits,
            self.uav,
            flags,
        )
        return flags

    def segment_ok(self, a: ArrayLike, b: ArrayLike, resolution: float | None = 1.0) -> bool:
        """``segments_free`` of one segment a -> b (each (3,)) as a plain bool, with the least
        overhead (what a sampling planner's motion validator calls thousands of times)."""
        A, B = self._points(a, "a"), self._points(b, "b")
        if A.shape != (1, 3) or B.shape != (1, 3):
            raise ArgumentError(f"a, b: expected one point (3,) each, got {A.shape} and {B.shape}")
        resolution = self._resolution(resolution)
        if self.backend == "numba":
            self._pieces(B - A, resolution)
            return not self._kernel_flags(A, B, resolution, True).any()
        return bool(self.segments_free(A, B, resolution).free[0])

    def points_free(self, P: ArrayLike) -> Verdict:
        """Verdict on points P (N, 3): terrain, radar, no-fly, out-of-map."""
        cs = self.compiled
        P = self._points(P, "P")
        if self.backend == "numba":
            flags = self._kernel_flags(P, P, None, False)
            return Verdict(np.asarray(~flags.any(axis=1)), _reasons(flags), flags)
        flags = np.zeros((P.shape[0], len(CATEGORIES)), dtype=bool)
        flags[:, TERRAIN] = terrain_gap(cs, P) > 0
        zero = np.zeros_like(P)
        if cs.radars.shape[0]:
            flags[:, RADAR] = (radar_d2(cs, P, zero) < cs.radars[:, 2] ** 2).any(axis=-1)
        if cs.nofly.shape[0]:
            flags[:, NOFLY] = (nofly_d2(cs, P, zero) < cs.nofly[:, 2] ** 2).any(axis=-1)
        flags[:, BUILDING] = building_hits(cs, P, zero)[0]
        flags[:, OUT_OF_MAP] = box_excess(cs, P) > 0
        return Verdict(np.asarray(~flags.any(axis=1)), _reasons(flags), flags)

    def segments_free(self, A: ArrayLike, B: ArrayLike, resolution: float | None = 1.0, limits: bool = True) -> Verdict:
        """Verdict on straight segments A -> B (each (N, 3)): exact radar and no-fly tests, box by
        the ends, terrain at the ends and at most ``resolution`` apart between them (``None``:
        ends only), and with ``limits`` the climb angle ("climb")."""
        cs = self.compiled
        A = self._points(A, "A")
        B = self._points(B, "B")
        if A.shape != B.shape:
            raise ArgumentError(f"A, B: expected equal shapes (N, 3), got {A.shape} and {B.shape}")
        resolution = self._resolution(resolution)
        k = self._pieces(B - A, resolution)
        if self.backend == "numba":
            flags = self._kernel_flags(A, B, resolution, limits)
            return Verdict(np.asarray(~flags.any(axis=1)), _reasons(flags), flags)
        d = B - A
        N = A.shape[0]
        flags = np.zeros((N, len(CATEGORIES)), dtype=bool)
        if cs.radars.shape[0]:
            flags[:, RADAR] = (radar_d2(cs, A, d) < cs.radars[:, 2] ** 2).any(axis=-1)
        if cs.nofly.shape[0]:
            flags[:, NOFLY] = (nofly_d2(cs, A, d) < cs.nofly[:, 2] ** 2).any(axis=-1)
        flags[:, BUILDING] = building_hits(cs, A, d)[0]
        flags[:, OUT_OF_MAP] = (box_excess(cs, A) > 0) | (box_excess(cs, B) > 0)
        terr = (terrain_gap(cs, A) > 0) | (terrain_gap(cs, B) > 0)
        if resolution is not None and N:
            # the interior samples j / k (j = 1..k-1) of every segment, flat (no (N, max k) padding)
            seg = np.repeat(np.arange(N), k - 1)
            j = np.arange(seg.shape[0]) - np.repeat(np.cumsum(k - 1) - (k - 1), k - 1) + 1
            for lo in range(0, seg.shape[0], 1 << 16):  # bounded temporaries
                s, t = seg[lo : lo + (1 << 16)], j[lo : lo + (1 << 16)] / k[seg[lo : lo + (1 << 16)]]
                hit = terrain_gap(cs, A[s] + t[:, None] * d[s]) > 0
                terr[s[hit]] = True
        flags[:, TERRAIN] = terr
        if limits:
            flags[:, CLIMB] = climb_excess(cs, d, self.uav)[0]
        return Verdict(np.asarray(~flags.any(axis=1)), _reasons(flags), flags)

    def clearance(self, P: ArrayLike) -> np.ndarray:
        """(N,) signed clearance of points P (N, 3), world units (module docstring)."""
        P = self._points(P, "P")
        # far outside the map (|x| > ~1e154) the terrain formula is undefined (cos of inf): such a
        # point's clearance is the box's (finite, negative) distance (np.fmin skips the NaN)
        with np.errstate(over="ignore", invalid="ignore"):
            return self._clearance(P)

    def _clearance(self, P: np.ndarray) -> np.ndarray:
        cs = self.compiled
        out = -terrain_gap(cs, P)
        if cs.radars.shape[0]:
            c = np.zeros((cs.radars.shape[0], 3))
            c[:, :2] = cs.radars[:, :2]
            dist = np.linalg.norm(P[:, None, :] - c, axis=-1) - cs.radars[:, 2]
            out = np.minimum(out, dist.min(axis=1))
        if cs.nofly.shape[0]:
            cx, cy, r, h = (cs.nofly[:, i] for i in range(4))
            rho = np.hypot(P[:, :1] - cx, P[:, 1:2] - cy)  # (N, n_nofly) horizontal distance to the axis
            z = P[:, 2:3]
            dr = rho - r
            dz = np.maximum(-z, z - h)  # > 0 above or below the slab
            outside = np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0))
            inside = np.maximum(dr, dz)  # both <= 0: minus the depth to the nearest face
            dist = np.where((dr <= 0) & (dz <= 0), inside, outside)
            out = np.minimum(out, dist.min(axis=1))
        if cs.bldg_box.shape[0]:
            out = np.minimum(out, self._building_clearance(P))
        box = self.scenario.box
        face = np.minimum(P - box[:, 0], box[:, 1] - P).min(axis=1)
        return np.fmin(out, face)

    def _building_clearance(self, P: np.ndarray) -> np.ndarray:
        """(N,) signed distance of points P (N, 3) to the nearest building prism: outside, the
        Euclidean distance (horizontal distance to the footprint by shapely, height above the roof);
        inside (the even-odd rule and z <= roof, as the verdicts), minus the distance to the nearest
        wall or to the roof, whichever is closer."""
        import shapely

        cs = self.compiled
        if self._footprints is None:
            self._footprints = _footprint_polygons(self.scenario, self.margin)
        polys = self._footprints
        bb = cs.bldg_box
        out = np.full(P.shape[0], np.inf)
        step = max(1, _PAIR_BLOCK // (8 * bb.shape[0]))
        zero = np.zeros_like(P)
        for a in range(0, P.shape[0], step):  # blocks of points (memory)
            Q = P[a : a + step]
            dh = shapely.distance(shapely.points(Q[:, :2])[:, None], polys[None, :])  # (n, n_bldg), 0 inside
            dz = Q[:, 2:3] - bb[:, 4]
            dist = np.hypot(dh, np.maximum(dz, 0.0))
            near = (
                (bb[:, 0] <= Q[:, :1]) & (Q[:, :1] <= bb[:, 1]) & (bb[:, 2] <= Q[:, 1:2]) & (Q[:, 1:2] <= bb[:, 3])
            ) & (dz <= 0.0)
            i, j = np.nonzero(near)
            if i.size:  # the verdicts' own rule decides inside; then minus the nearest wall or the roof
                h = _building_pairs(cs, Q, zero[a : a + step], i, j)[0]
                i, j = i[h], j[h]
                wall = shapely.distance(shapely.points(Q[i, :2]), shapely.boundary(polys[j]))
                dist[i, j] = -np.minimum(wall, -dz[i, j])
            out[a : a + step] = dist.min(axis=1)
        return out
