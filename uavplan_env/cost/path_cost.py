"""The batched path cost ``f = w1*J_path + w2*J_height + w3*J_curve + J_o + J_m`` and its verdicts.

One call scores a whole population of fleets ``(pop, n_uav, n_waypoints, 3)``: each UAV's control
points ``[start, waypoints..., goal]`` define a clamped cubic B-spline, which is sampled at
``n_samples`` points **equally spaced along its length** (arc-length sampling), and every term and
check reads those samples.

Arc-length sampling. A spline sampled at even parameter steps is not sampled evenly along its
length: its speed ``|dC/du|`` follows the spacing of the control points, so an optimiser could
bunch waypoints to crowd samples where it pays (a loop at mid-altitude lowered the height
variance) and stretch one interval over a steep climb. Each path is therefore evaluated at
``DENSE_PER_INTERVAL * (n_samples - 1) + 1`` parameter-uniform points (one banded matrix
product), and the samples are the points at arc lengths ``s_j = j/(n_samples - 1) * L`` along that
dense polyline. Collinear control points however spaced along a segment give exactly the same
samples, so the cost depends on the flown geometry only; on a curve the samples sit on the dense
chords, within ``delta^2 kappa / 8`` of the spline (delta the dense spacing: far below 0.1 %).

Terms (per UAV, "before weights"; the fleet's term is the sum over its UAVs):

* ``path``   J_path: length of the sampled (flown) path, world units.
* ``height`` J_height (errata E3): the variance (ddof 0) of z over the samples, i.e. of the altitude
  along the path's length, times ``L / L0`` (the path's length over its start-goal distance):
  ``J_height = (1/L0) * integral of (z - z_mean)^2 ds``. For a straight path ``L = L0`` and this is
  the plain variance (a climb from 10 to 70 gives ``60^2 (n+1)/(12(n-1))``, 306.06 for 100
  samples). The factor is what makes the term un-gameable: a plain variance along the path is
  diluted by flying extra length at the mean altitude (measured: optimisers then looped at
  mid-altitude, 320 units of path for a 154-unit route); the integral is not, so extra length
  only costs length.
* ``curve``  J_curve (errata E1): ``sum_k (1 - cos theta_k)`` over the turning angles theta_k
  between consecutive sample intervals: 0 for a straight path, growing with each turn. The flight
  limits are checked on the same intervals and their penalties are carried by this term:

  Each UAV is held to its own limits (its [[uav]] ``theta_max_deg`` / ``climb_max_deg``, else the
  fleet-wide ``path.*`` value: ``Scenario.uav_setting``).

  - turn ("turn"): ``theta_k > theta_max`` is infeasible. Samples are ``ds = L/(n_samples-1)``
    apart, so this is a minimum turning radius ``R_min = ds / (2 sin(theta_max/2))`` (for
    paper-single, L ~ 150, theta_max = 60 degrees: R_min ~ 1.5 units);
  - climb ("climb"): the flight-path angle ``atan(|dz| / horizontal distance)`` of every sample
    interval must not exceed ``climb_max`` (climbs and dives alike).

  Both limits accept an interval exactly at the limit (to ``compiled.LIMIT_TOL`` = 1e-9 rad, so
  ``tan(45 deg)`` rounding below 1 does not flag a 45.000-degree climb).

  A degenerate interval (length <= 1e-9 of the map span, only when a whole path collapses onto a
  point) has no direction and is skipped.
* ``threat`` J_o: 0 when clear, else the penalties below. Checked along the sampled path:

  - terrain ("terrain"): every sample at least ``min_clearance`` above the ground;
  - radars ("radar", ground-centred hemispheres) and no-fly zones ("no-fly", cylinders from
    z = 0 to H): exact segment tests between consecutive samples (closest point of the segment to
    the radar centre; the segment clipped to the cylinder's height slab, then its closest
    horizontal approach to the axis), so a thin obstacle cannot slip between two samples; the
    radar test uses the whole sphere, whose lower half is underground anyway;
  - buildings ("building", prisms of a footprint polygon up to the roof): exact segment tests too
    (:func:`~uavplan_env.world.building_hits`: the interval clipped to z <= roof, split where it
    crosses the footprint's edges, each piece's midpoint tested by the even-odd rule); the depth is
    the length flown inside, so a path that cuts a corner ranks better than one through the middle;
  - map box ("out-of-map"): every sample inside the box (up to 1e-9 of its span, so that
    waypoints on the boundary are not flagged through float rounding of the spline).
* ``collision`` J_m (errata E2): UAVs fly their sampled paths, each at its own constant speed v_u
  (``Scenario.uav_setting("speed")``), on a shared clock that runs until the last arrival,
  ``T = max_u L_u / v_u``, so at clock tick j UAV u is at arc length
  ``s_j = min(j/(n_samples-1) * T * v_u, L_u)`` (one common speed: ``min(j/(n_samples-1) * max_u L_u, L_u)``);
  a UAV that has arrived hovers at its goal ("hover at goal": conservative, and why goals must be
  separated). With ``timing = "synchronous"`` UAV u is at ``s_j = j/(n_samples-1) * L_u`` instead
  (all arrive together, speeds unused). Between ticks the relative motion of each pair is linear, and the pair's
  exact closest approach over each tick interval is tested: closer than ``safe_separation`` is
  infeasible ("separation"). One-UAV: always 0.

One set of rules. The per-point and per-interval checks (terrain, radar, no-fly, map box, climb,
turn) are the functions of :mod:`uavplan_env.world`, which the numpy reference calls and which
``uavplan_env.World`` answers public queries with (the numba kernel is their compiled twin, tested
equal), so a planner's validity checker and the cost never disagree. :meth:`PathCost.score_polylines`
scores any polyline (a planner's output) through the same samples-to-verdicts path.

Penalties (errata E4). The verdicts ``feasible`` / ``reason`` are exact; the scalar stays finite in
``penalty_mode = "finite"``: each violated category c (per UAV; per pair for separation) adds
``penalty + penalty_slope * depth_c`` where depth_c is the violation depth in world units
(radians for the flight limits), so a less-violating path ranks better:

==============  ===============  ============================================================
category        goes into term   depth_c
==============  ===============  ============================================================
terrain         threat           mean over samples of (min_clearance - clearance)+
radar, no-fly   threat           sum over zones of the mean over segments of (R - distance)+
out-of-map      threat           mean over samples of the distance outside the box
turn            curve (÷ w3)     sum over turns of (theta_k - theta_max)+, radians
climb           curve (÷ w3)     sum over intervals of (flight-path angle - climb_max)+, radians
separation      collision        mean over tick intervals of (safe_separation - distance)+,
                                 the pair's penalty split equally between its two UAVs
==============  ===============  ============================================================

The flight-limit penalties are stored as ``(penalty + slope*depth) / w3`` inside ``curve`` so the
weighted total carries the same constant as any other violation (hence ``w3 > 0`` is required).
In ``penalty_mode = "strict"`` the term holding a violation is ``inf`` instead.

Verdicts never lie: a fleet whose total is not finite is never feasible (reason "non-finite" if
no constraint is violated). Scenarios are bounded at load time so that this cannot happen in
finite mode, and waypoint coordinates beyond ``WAYPOINT_LIMIT`` (1e12) are scored at that limit.

Memory: populations are scored in chunks of ``CHUNK_PATHS`` paths (fleets x UAVs), so the extra
memory of a call is bounded by one chunk's temporaries (about 40 MiB with the numba kernel and
300 MiB with the numpy reference at 100 samples) plus the (pop, n_uav)-sized results, whatever
the population; the results are identical to one unchunked call.

The ``active`` mask (:meth:`PathCost.__call__`): an inactive UAV scores nothing and is in no pair;
the fleet costs what the sub-scenario of its active UAVs costs (``Scenario.subfleet``).

Identity (exact by construction, up to float rounding):
``total == w1*path + w2*height + w3*curve + threat + collision``, fleet-wide and per UAV, and
``per_uav_total.sum(axis=1) == total``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uavplan_env._arrays import float_array
from uavplan_env._backend import numba_available, select_backend
from uavplan_env.cost.raw import RawTerms
from uavplan_env.errors import ArgumentError
from uavplan_env.scenario import Scenario, load_scenario
from uavplan_env.scenario.fields import shorten
from uavplan_env.scenario.terrain import Terrain
from uavplan_env.terms import (
    BUILDING,
    CATEGORIES,
    CATEGORY_TERM,
    CLIMB,
    NOFLY,
    NON_FINITE,
    OUT_OF_MAP,
    PATH_CATEGORIES,
    RADAR,
    SEPARATION,
    TERMS,
    TERRAIN,
    TURN,
)
from uavplan_env.world import (
    box_excess,
    building_hits,
    building_top,
    climb_excess,
    nofly_d2,
    radar_d2,
    seg_point_d2,
    spline,
    terrain_gap,
    turn_cos,
)
from uavplan_env.world.compiled import WAYPOINT_LIMIT, CompiledScenario, compile_scenario

__all__ = [
    "CATEGORIES",
    "CHUNK_PATHS",
    "CostResult",
    "PathCost",
    "RawTerms",
    "TERMS",
    "clock_positions",
    "numba_available",
    "arc_length_samples",
    "building_terms",
    "raw_from_samples",
    "raw_numpy",
    "sample_terms",
    "segment_terms",
    "separation_terms",
    "turn_terms",
]

#: Paths (fleets x UAVs) scored per chunk: bounds the memory of one call (module docstring).
CHUNK_PATHS = 4096


@dataclass
class CostResult:
    """Cost of a population of fleets. Shapes: pop = number of fleets, n_uav = UAVs per fleet.

    ``total`` (pop,); ``terms`` name -> (pop,) before weights; ``feasible`` (pop,) bool;
    ``reason`` (pop,) str ("" when feasible); ``per_uav_total`` (pop, n_uav);
    ``per_uav_terms`` name -> (pop, n_uav); ``per_uav_feasible`` (pop, n_uav);
    ``per_uav_reason`` (pop, n_uav); ``depth`` category -> (pop, n_uav) violation depth
    (separation: the UAV's summed pair depths); ``violated`` category -> (pop, n_uav) bool, the
    verdict's flags (a fleet is feasible iff none is set and its total is finite);
    ``plain_terms`` name -> (pop,) the terms without their penalties (path, height, the turning
    sum of J_curve; threat and collision are pure penalties, so 0): on a feasible fleet they equal
    ``terms``; ``samples`` (pop, n_uav, n_samples, 3) sampled paths when asked for, else None.

    Flight diagnostics, per path (pop, n_uav): ``path_length`` (world units, = J_path per UAV),
    ``max_climb_deg`` (steepest flight-path angle of any sample interval, climb or dive, degrees in
    [0, 90]) and ``max_turn_deg`` (largest heading change between consecutive sample intervals,
    degrees in [0, 180]).
    """

    total: np.ndarray
    terms: dict[str, np.ndarray]
    feasible: np.ndarray
    reason: np.ndarray
    per_uav_total: np.ndarray
    per_uav_terms: dict[str, np.ndarray]
    per_uav_feasible: np.ndarray
    per_uav_reason: np.ndarray
    path_length: np.ndarray
    max_climb_deg: np.ndarray
    max_turn_deg: np.ndarray
    depth: dict[str, np.ndarray] = field(default_factory=dict)
    samples: np.ndarray | None = None
    violated: dict[str, np.ndarray] = field(default_factory=dict)
    plain_terms: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.total.shape[0])


def _reason_table() -> np.ndarray:
    names = ["+".join(c for b, c in enumerate(CATEGORIES) if m >> b & 1) for m in range(1 << len(CATEGORIES))]
    return np.array(names, dtype=object).astype(str)


_REASONS = _reason_table()
_THREAT_IDX = [i for i, c in enumerate(PATH_CATEGORIES) if CATEGORY_TERM[c] == "threat"]
_CURVE_IDX = [i for i, c in enumerate(PATH_CATEGORIES) if CATEGORY_TERM[c] == "curve"]
# the compiled assembly (uavplan_env._assembly) adds each term's penalties in order, as numpy sums
# fewer than 8 items; its reason codes index this table, whose extra last row is NON_FINITE
assert len(_THREAT_IDX) < 8 and len(_CURVE_IDX) < 8 and len(CATEGORIES) == 8
_IN_CURVE = np.array([CATEGORY_TERM[c] == "curve" for c in PATH_CATEGORIES])
_REASONS_CODED = np.append(_REASONS, NON_FINITE)
#: RawTerms' fields in the order the compiled assembly takes them: (name, dtype, shape kind), the
#: kind 0: (pop, n_uav), 1: (pop, n_uav, len(PATH_CATEGORIES)), 2: (pop, n_uav, n_uav).
_RAW_FIELDS = [
    (name, np.dtype(np.bool_ if name in ("viol", "pair_viol") else np.float64), kind)
    for name, kind in (
        ("length", 0),
        ("height", 0),
        ("curve", 0),
        ("viol", 1),
        ("depth", 1),
        ("pair_viol", 2),
        ("pair_depth", 2),
        ("max_climb", 0),
        ("max_turn", 0),
    )
]
_ASSEMBLY: Any = None  # uavplan_env._assembly once imported (numba: only when the numba backend assembles)
_KERNELS: Any = None  # uavplan_env._kernels once imported (by the first numba-backend call: not a lookup per call)


def _nesting(x: Any) -> int:
    """Array depth of ``x`` (an array's ndim; a list: 1 + its first item's), without building a
    ragged array."""
    if isinstance(x, np.ndarray):
        return x.ndim
    if isinstance(x, (list, tuple)):
        return 1 + (_nesting(x[0]) if len(x) else 0)
    return 0


class PathCost:
    """The batched cost model of one scenario.

    ``PathCost(sc)`` compiles the scenario once (:func:`~uavplan_env.world.compiled.compile_scenario`:
    threat tables, terrain data, limits, the dense spline basis); ``cost(waypoints)`` returns a
    :class:`CostResult`. ``waypoints`` is (pop, n_uav, n_waypoints, 3) or (n_uav, n_waypoints, 3)
    (then pop = 1), world units.

    ``backend``: "auto" (numba when installed and ``UAVPLAN_NO_NUMBA`` is unset, else numpy), "numba"
    or "numpy" (the reference), by the project's one rule (:mod:`uavplan_env._backend`).
    The numba kernel compiles on the first evaluation (cached on disk, ~5 s once per machine),
    never at import or construction.
    """

    def __init__(self, scenario: Scenario | str, backend: str = "auto"):
        sc = load_scenario(scenario)
        self.scenario = sc
        backend = select_backend("PathCost", backend)
        self.backend = backend
        self.n_uav = sc.n_uav
        self.n_waypoints = sc.n_waypoints
        self.n_control = sc.n_waypoints + 2
        self.n_samples = sc.n_samples
        self.weights = sc.weights
        self.compiled = compile_scenario(sc)
        # L0: each UAV's start-goal distance (> 0: the scenario keeps goals away from starts)
        self._direct = np.linalg.norm(sc.goals - sc.starts, axis=1)
        self.terrain = Terrain.from_scenario(sc)

    # ------------------------------------------------------------------ helpers
    def terrain_height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height at ``(x, y)`` (broadcast arrays of any shape), world units."""
        return self.terrain.height(x, y)

    def surface_height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Height of the world's top at ``(x, y)`` (broadcast arrays): ``max(ground, roof)`` where a
        building stands there (:func:`~uavplan_env.world.building_top`), else the ground."""
        ground = np.asarray(self.terrain.height(x, y), dtype=np.float64)
        if not len(self.scenario.buildings):
            return ground
        X, Y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        top = building_top(self.compiled, X.ravel(), Y.ravel()).reshape(X.shape)
        return np.maximum(ground, top)

    def _check(self, waypoints: ArrayLike) -> np.ndarray:
        want = (self.n_uav, self.n_waypoints, 3)
        W = float_array(waypoints, "waypoints", f"(pop, {want[0]}, {want[1]}, 3) or {want} real coordinates")
        if W.ndim == 3:
            W = W[None]
        if W.ndim != 4 or W.shape[1:] != want:
            raise ArgumentError(f"waypoints: expected shape (pop, {want[0]}, {want[1]}, 3) or {want}, got {W.shape}")
        if not np.isfinite(W).all():
            raise ArgumentError("waypoints: contains NaN or inf; allowed: finite coordinates")
        return W

    def control_points(self, waypoints: ArrayLike) -> np.ndarray:
        """(pop, n_uav, n_waypoints + 2, 3): ``[start, waypoints..., goal]`` per UAV (waypoint
        coordinates clipped to +-WAYPOINT_LIMIT, see the module docstring)."""
        return self._control_points(self._check(waypoints))

    def _control_points(self, W: np.ndarray) -> np.ndarray:
        """:meth:`control_points` of waypoints ``W`` already checked by :meth:`_check` (finite)."""
        P = W.shape[0]
        C = np.empty((P, self.n_uav, self.n_control, 3))
        C[:, :, 0] = self.compiled.starts
        C[:, :, 1:-1] = W
        # clipped only when needed: a ufunc writing the strided (.., 3) rows of C costs more than
        # the copy and a max over W (contiguous) together
        if not np.abs(W).max(initial=0.0) <= WAYPOINT_LIMIT:
            np.clip(C[:, :, 1:-1], -WAYPOINT_LIMIT, WAYPOINT_LIMIT, out=C[:, :, 1:-1])
        C[:, :, -1] = self.compiled.goals
        return C

    def smooth(self, waypoints: ArrayLike) -> np.ndarray:
        """(pop, n_uav, n_samples, 3): the flown paths of ``waypoints``, sampled equally along
        their length (what every term reads)."""
        S = self(waypoints, return_samples=True).samples
        assert S is not None  # asked for
        return S

    def _active(self, active: Any, pop: int) -> np.ndarray | None:
        """``active`` (None, or bool (n_uav,) / (pop, n_uav)) checked and broadcast to (pop, n_uav)."""
        if active is None:
            return None
        want = f"({self.n_uav},) or ({pop}, {self.n_uav})"
        try:
            A = np.asarray(active)
        except (ValueError, TypeError):  # ragged nesting
            raise ArgumentError(f"active: got {shorten(active)}; allowed: None or a bool array {want}") from None
        if A.dtype != np.bool_:
            raise ArgumentError(
                f"active: expected a bool array, got dtype {A.dtype}; allowed: None (every UAV) or bool "
                f"of shape {want}, True where the UAV flies"
            )
        if A.shape not in ((self.n_uav,), (pop, self.n_uav)):
            raise ArgumentError(f"active: expected shape {want}, got {A.shape}; allowed: None or a bool array {want}")
        # a writable copy: broadcast_to's view is read-only, and numba compiles a read-only array as
        # another type (a second fleet kernel signature, ~60 s cold, outside warm_up's)
        A = np.array(np.broadcast_to(A, (pop, self.n_uav)))
        empty = np.flatnonzero(~A.any(axis=1))
        if empty.size:
            raise ArgumentError(
                f"active: fleet(s) {shorten(empty.tolist())} have no active UAV; allowed: at least one True per fleet"
            )
        return A

    # ------------------------------------------------------------------ evaluation
    def __call__(self, waypoints: ArrayLike, return_samples: bool = False, active: Any = None) -> CostResult:
        """The :class:`CostResult` of ``waypoints`` (pop, n_uav, n_waypoints, 3) or (n_uav,
        n_waypoints, 3); ``return_samples``: also return the sampled paths.

        ``active``: None (every UAV flies) or a bool array (n_uav,) or (pop, n_uav), True where the
        UAV flies. An inactive UAV contributes nothing: its per-UAV terms, depths, diagnostics and
        total are 0, it is feasible with reason "", it is in no separation pair, and the shared
        clock ends at the last ACTIVE UAV's arrival; the fleet's total, feasibility and reason are
        those of its active UAVs, equal (to float rounding) to the cost of
        ``scenario.subfleet(np.flatnonzero(mask))`` on their waypoints. Its waypoints are still
        checked (finite) and sampled (``samples``). A fleet with no active UAV is refused
        (ValueError naming ``active``): a fleet is at least one UAV, as in a Scenario.
        """
        W = self._check(waypoints)  # once: the chunks below are views of the checked array
        P, U = W.shape[:2]
        A = self._active(active, P)
        step = max(1, CHUNK_PATHS // U)
        if P <= step:  # one chunk (an empty population too)
            raw, S = self._raw(self._control_points(W), A, return_samples)
            return self._assemble_own(raw, S if return_samples else None)
        raws, samples = [], []
        for a in range(0, P, step):  # memory-bounded chunks, never fleets
            raw, chunk = self._raw(
                self._control_points(W[a : a + step]), None if A is None else A[a : a + step], return_samples
            )
            raws.append(raw)
            if chunk is not None:
                samples.append(chunk)
        S = np.concatenate(samples) if return_samples else None
        return self._assemble_own(RawTerms.concat(raws), S)

    def polylines_array(self, polylines: Any) -> np.ndarray:
        """(pop, n_uav, k, 3): ``polylines`` (see :meth:`score_polylines`) checked and padded to
        a common vertex count k by repeating each polyline's last vertex (a zero-length piece,
        which changes no sample)."""

        def fleet(f: Any, where: str) -> list[np.ndarray]:
            if not isinstance(f, (list, tuple, np.ndarray)):
                raise ArgumentError(f"{where}: got {shorten(f)}; allowed: one polyline (k, 3) per UAV ({self.n_uav})")
            if len(f) != self.n_uav:
                raise ArgumentError(f"{where}: expected one polyline per UAV ({self.n_uav}), got {len(f)}")
            out = []
            for u, line in enumerate(f):
                a = float_array(line, f"{where}[{u}]", "a polyline (k >= 2, 3) of real coordinates")
                if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 2:
                    raise ArgumentError(f"{where}[{u}]: expected shape (k >= 2, 3), got {a.shape}")
                if not np.all(np.isfinite(a)):
                    raise ArgumentError(f"{where}[{u}]: contains NaN or inf; allowed: finite coordinates")
                tol = 1e-9 * float(np.ptp(self.scenario.box, axis=1).max())
                for end, want, name in (
                    (a[0], self.compiled.starts[u], "start"),
                    (a[-1], self.compiled.goals[u], "goal"),
                ):
                    if np.abs(end - want).max() > tol:
                        raise ArgumentError(
                            f"{where}[{u}]: must {'begin' if name == 'start' else 'end'} at the UAV's "
                            f"{name} {want.tolist()}, got {end.tolist()}"
                        )
                out.append(a)
            return out

        if isinstance(polylines, np.ndarray) and polylines.ndim == 3:
            fleets = [fleet(polylines, "polylines")]
        elif isinstance(polylines, np.ndarray) and polylines.ndim == 4:
            fleets = [fleet(f, f"polylines[{p}]") for p, f in enumerate(polylines)]
        elif isinstance(polylines, (list, tuple)) and len(polylines) and _nesting(polylines[0]) == 2:
            fleets = [fleet(polylines, "polylines")]
        elif isinstance(polylines, (list, tuple)):
            fleets = [fleet(f, f"polylines[{p}]") for p, f in enumerate(polylines)]
        else:
            raise ArgumentError(
                f"polylines: expected one fleet (n_uav polylines of shape (k, 3)) or a list of fleets, "
                f"got {type(polylines).__name__}"
            )
        k = max((a.shape[0] for f in fleets for a in f), default=2)
        V = np.empty((len(fleets), self.n_uav, k, 3))
        for p, f in enumerate(fleets):
            for u, a in enumerate(f):
                V[p, u, : a.shape[0]] = a
                V[p, u, a.shape[0] :] = a[-1]
        return np.clip(V, -WAYPOINT_LIMIT, WAYPOINT_LIMIT)

    def score_polylines(self, polylines: Any, return_samples: bool = False, active: Any = None) -> CostResult:
        """Score polylines exactly as waypoint splines are scored (a planner's output).

        ``polylines``: one fleet, i.e. ``n_uav`` arrays (k_u, 3) (vertex counts may differ; an
        array (n_uav, k, 3) is one fleet too), or a list of fleets / an array (pop, n_uav, k, 3).
        Each polyline runs from its UAV's start to its goal (checked, to 1e-9 of the map span).
        Each is sampled at ``n_samples`` points equally spaced along its length (the flown path
        itself, no smoothing), and every term, verdict, depth and flight diagnostic is computed
        from those samples by the same rules as :meth:`__call__` (the numpy reference, which the
        numba kernel matches to float rounding). Returns a :class:`CostResult` with pop fleets.
        ``active``: as in :meth:`__call__`.
        """
        V = self.polylines_array(polylines)
        P, U, k, _ = V.shape
        A = self._active(active, P)
        R = V.reshape(P * U, k, 3)
        cum = np.concatenate(
            [np.zeros((P * U, 1)), np.cumsum(np.linalg.norm(np.diff(R, axis=1), axis=-1), axis=1)], axis=1
        )
        S = _interp_rows(cum, cum[:, -1:] * np.linspace(0.0, 1.0, self.n_samples), R).reshape(P, U, self.n_samples, 3)
        return self.assemble(raw_from_samples(self.compiled, S, A), S if return_samples else None)

    def _raw(
        self, C: np.ndarray, active: np.ndarray | None = None, samples: bool = True
    ) -> tuple[RawTerms, np.ndarray | None]:
        """The raw quantities of control points ``C`` by the backend, and the samples (the numba
        kernel keeps none when ``samples`` is False: None)."""
        if self.backend == "numba":
            global _KERNELS
            if _KERNELS is None:
                from uavplan_env import _kernels as _KERNELS
            return _KERNELS.raw_numba(self.compiled, C, active, samples=samples)
        return raw_numpy(self.compiled, C, active)

    def assemble(self, raw: RawTerms, samples: np.ndarray | None = None) -> CostResult:
        """The :class:`CostResult` of raw per-UAV quantities ``raw`` (from either backend):
        weights, penalties (``penalty_mode``), the L / L0 height factor, verdicts and reasons;
        ``samples`` (pop, n_uav, n_samples, 3) or None is passed through.

        The rules are the numpy code of :meth:`_assemble_numpy`. With the numba backend one
        compiled pass computes the same bits instead (:mod:`uavplan_env._assembly`,
        tests/test_assembly.py; its speed against numpy: ``scripts/profile_cost.py --assembly``,
        docs/performance.md); raw arrays of other dtypes or shapes than :class:`RawTerms` names
        take the numpy code."""
        if self.backend == "numba":
            args = self._assembly_args(raw)
            if args is not None:
                return self._assemble_numba(raw, args, samples)
        return self._assemble_numpy(raw, samples)

    def _assemble_own(self, raw: RawTerms, samples: np.ndarray | None) -> CostResult:
        """:meth:`assemble` of ``raw`` from :meth:`_raw` (or its chunks concatenated): with the
        numba backend its arrays are :class:`RawTerms`' dtypes and shapes, fresh, C-contiguous and
        writable (``RawTerms.empty``), so they go to the compiled pass without
        :meth:`_assembly_args`' checks."""
        if self.backend == "numba":
            return self._assemble_numba(raw, [getattr(raw, name) for name, _, _ in _RAW_FIELDS], samples)
        return self._assemble_numpy(raw, samples)

    def _assembly_args(self, raw: RawTerms) -> list[np.ndarray] | None:
        """``raw``'s arrays as the compiled assembly takes them (C-contiguous, writable: one kernel
        signature), or None when a field's dtype or shape is not RawTerms' (numpy's rules decide)."""
        P_U = raw.length.shape
        if len(P_U) != 2 or self._direct.shape != P_U[1:]:
            return None
        by_cat = (*P_U, len(PATH_CATEGORIES))
        by_pair = (*P_U, P_U[1])
        out = []
        for name, dtype, kind in _RAW_FIELDS:
            a = getattr(raw, name)
            if not isinstance(a, np.ndarray) or a.dtype != dtype or a.shape != (P_U, by_cat, by_pair)[kind]:
                return None
            fl = a.flags
            if not (fl.c_contiguous and fl.writeable):
                a = np.array(a, order="C")  # a writable C copy of the same values
            out.append(a)
        return out

    def _assemble_numba(self, raw: RawTerms, args: list[np.ndarray], samples: np.ndarray | None) -> CostResult:
        """:meth:`_assemble_numpy`'s result by the compiled pass (:func:`uavplan_env._assembly.assemble_numba`)."""
        global _ASSEMBLY
        if _ASSEMBLY is None:
            from uavplan_env import _assembly as _ASSEMBLY
        sc = self.scenario
        P, U = raw.length.shape
        params = np.array([*self.weights, sc.penalty, sc.penalty_slope, sc.penalty_mode == "strict"], dtype=np.float64)
        fu = np.empty((len(_ASSEMBLY.UAV_ROWS), P, U))
        fp = np.empty((len(_ASSEMBLY.FLEET_ROWS), P))
        flags = np.empty((P, U, len(CATEGORIES)), dtype=np.bool_)
        per_feasible = np.empty((P, U), dtype=np.bool_)
        feasible = np.empty(P, dtype=np.bool_)
        codes = np.empty(P + P * U, dtype=np.int64)
        _ASSEMBLY.assemble_numba(*args, self._direct, _IN_CURVE, params, fu, fp, flags, per_feasible, feasible, codes)
        reasons = _REASONS_CODED.take(codes)  # fleets first, then the UAVs (take: faster than [codes])
        height, curve, threat, collision, per_total, sep_depth, climb_deg, turn_deg = fu
        path, t_height, t_curve, t_threat, t_collision, total, plain_curve, zero_threat, zero_collision = fp
        depth = dict(zip(PATH_CATEGORIES, raw.depth.transpose(2, 0, 1), strict=True))  # raw.depth[..., i]
        depth[CATEGORIES[SEPARATION]] = sep_depth
        return CostResult(
            total=total,
            terms=dict(zip(TERMS, (path, t_height, t_curve, t_threat, t_collision), strict=True)),
            feasible=feasible,
            reason=reasons[:P],
            per_uav_total=per_total,
            per_uav_terms=dict(zip(TERMS, (raw.length, height, curve, threat, collision), strict=True)),
            per_uav_feasible=per_feasible,
            per_uav_reason=reasons[P:].reshape(P, U),
            path_length=raw.length,
            max_climb_deg=climb_deg,
            max_turn_deg=turn_deg,
            depth=depth,
            samples=samples,
            violated=dict(zip(CATEGORIES, flags.transpose(2, 0, 1), strict=True)),
            plain_terms=dict(zip(TERMS, (path, t_height, plain_curve, zero_threat, zero_collision), strict=True)),
        )

    def _assemble_numpy(self, raw: RawTerms, samples: np.ndarray | None = None) -> CostResult:
        """:meth:`assemble` by numpy: the definition of its rules."""
        sc = self.scenario
        w1, w2, w3 = self.weights
        strict = sc.penalty_mode == "strict"
        viol, depth = raw.viol, raw.depth
        pen = np.where(viol, np.inf if strict else sc.penalty + sc.penalty_slope * depth, 0.0)
        threat = pen[..., _THREAT_IDX].sum(axis=-1)
        curve = raw.curve + pen[..., _CURVE_IDX].sum(axis=-1) / w3
        # collision: a pair's penalty, split equally between its UAVs
        U = raw.length.shape[1]
        iu = np.triu(np.ones((U, U), dtype=bool), 1)
        pv = raw.pair_viol & iu
        ppen = np.where(pv, np.inf if strict else sc.penalty + sc.penalty_slope * raw.pair_depth, 0.0)
        collision = 0.5 * (ppen.sum(axis=2) + ppen.sum(axis=1))
        sep_viol = np.asarray(pv.any(axis=2) | pv.any(axis=1))
        sep_depth = np.where(pv, raw.pair_depth, 0.0)
        sep_depth = sep_depth.sum(axis=2) + sep_depth.sum(axis=1)

        height = raw.height * raw.length / self._direct  # (1/L0) * integral (z - mean)^2 ds
        per = dict(zip(TERMS, (raw.length, height, curve, threat, collision), strict=True))
        per_total = w1 * per["path"] + w2 * per["height"] + w3 * per["curve"] + per["threat"] + per["collision"]
        terms = {k: v.sum(axis=1) for k, v in per.items()}
        total = w1 * terms["path"] + w2 * terms["height"] + w3 * terms["curve"] + terms["threat"] + terms["collision"]

        flags = np.concatenate([viol, sep_viol[..., None]], axis=-1)  # (P, U, n_categories) in CATEGORIES order
        bits = (flags.astype(np.int64) << np.arange(len(CATEGORIES))).sum(axis=-1)
        fleet_bits = np.bitwise_or.reduce(bits, axis=1)
        per_feasible = (bits == 0) & np.isfinite(per_total)
        feasible = (fleet_bits == 0) & np.isfinite(total)
        per_reason = _REASONS[bits]
        per_reason[(bits == 0) & ~per_feasible] = NON_FINITE
        reason = _REASONS[fleet_bits]
        reason[(fleet_bits == 0) & ~feasible] = NON_FINITE
        depth_d = {c: depth[..., i] for i, c in enumerate(PATH_CATEGORIES)}
        depth_d[CATEGORIES[SEPARATION]] = sep_depth
        plain = {"path": terms["path"], "height": terms["height"], "curve": raw.curve.sum(axis=1)}
        plain.update({t: np.zeros_like(total) for t in TERMS if t not in plain})
        return CostResult(
            total=total,
            terms=terms,
            feasible=feasible,
            reason=reason,
            per_uav_total=per_total,
            per_uav_terms=per,
            per_uav_feasible=per_feasible,
            per_uav_reason=per_reason,
            path_length=raw.length,
            max_climb_deg=np.degrees(raw.max_climb),
            max_turn_deg=np.degrees(raw.max_turn),
            depth=depth_d,
            samples=samples,
            violated={c: flags[..., i] for i, c in enumerate(CATEGORIES)},
            plain_terms=plain,
        )

    _assemble = assemble  # the former name, which tests/test_flight_model.py still calls


# ---------------------------------------------------------------------- numpy reference backend
def _row_searchsorted(cum: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Per row r, the last index i in [0, n - 2] with ``cum[r, i] <= q[r, j]`` (rows of ``cum``
    non-decreasing): one flat ``searchsorted`` over rows offset apart."""
    R, n = cum.shape
    span = float(max(cum[:, -1].max(initial=0.0), q.max(initial=0.0))) + 1.0
    off = np.arange(R)[:, None] * span
    idx = np.searchsorted((cum + off).ravel(), (q + off).ravel(), side="right").reshape(q.shape)
    return np.clip(idx - 1 - np.arange(R)[:, None] * n, 0, n - 2)


def _interp_rows(cum: np.ndarray, q: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Piecewise-linear interpolation per row: ``values`` (R, n, ...) at positions ``q`` (R, m) of
    the non-decreasing knots ``cum`` (R, n); a zero-length knot interval takes its left value."""
    R = cum.shape[0]
    idx = _row_searchsorted(cum, q)
    rows = np.arange(R)[:, None]
    c0 = cum[rows, idx]
    seg = cum[rows, idx + 1] - c0
    frac = np.clip(np.where(seg > 0, (q - c0) / np.where(seg > 0, seg, 1.0), 0.0), 0.0, 1.0)
    v0, v1 = values[rows, idx], values[rows, idx + 1]
    if values.ndim == 3:
        frac = frac[..., None]
    return v0 + frac * (v1 - v0)


def arc_length_samples(cs: CompiledScenario, C: np.ndarray) -> np.ndarray:
    """(pop, n_uav, n_samples, 3) samples equally spaced along each path's length (numpy/scipy)."""
    P, U, nc, _ = C.shape
    D = np.matmul(spline.basis_matrix(nc, cs.dense_first.shape[0]), C.reshape(P * U, nc, 3))  # (R, n_dense, 3)
    cum = np.concatenate([np.zeros((P * U, 1)), np.cumsum(np.linalg.norm(np.diff(D, axis=1), axis=-1), axis=1)], axis=1)
    s = cum[:, -1:] * np.linspace(0.0, 1.0, cs.n_samples)  # target arc lengths
    return _interp_rows(cum, s, D).reshape(P, U, cs.n_samples, 3)


def sample_terms(
    cs: CompiledScenario, S: np.ndarray
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The per-sample quantities of the sampled paths S (P, U, n, 3), each (P, U): the variance of
    z, and (violated, depth) of the terrain clearance and of the map box, by the rules of
    :mod:`uavplan_env.world` (:func:`~uavplan_env.world.terrain_gap`, :func:`~uavplan_env.world.box_excess`)."""
    height = S[..., 2].var(axis=-1)
    gap = terrain_gap(cs, S)
    outs = box_excess(cs, S)  # (P, U, n)
    return (
        height,
        (np.asarray((gap > 0).any(axis=-1)), np.maximum(gap, 0.0).mean(axis=-1)),
        (np.asarray((outs > 0).any(axis=-1)), outs.mean(axis=-1)),
    )


def _zone_terms(d2: np.ndarray, r: np.ndarray, nseg: int) -> tuple[np.ndarray, np.ndarray]:
    """(violated, depth) (P, U) of squared segment-zone distances d2 (P, U, nseg, n_zones), radii r."""
    inside = d2 < r * r
    pen = np.where(inside, r - np.sqrt(np.where(inside, d2, 0.0)), 0.0)
    return np.asarray(inside.any(axis=(-1, -2))), (pen.sum(axis=-2) / nseg).sum(axis=-1)


def segment_terms(
    cs: CompiledScenario, S: np.ndarray
) -> tuple[
    np.ndarray, tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]
]:
    """The per-interval quantities of the sampled paths S (P, U, n, 3), each (P, U): the length,
    (violated, depth) of the radars and of the no-fly zones (exact segment tests,
    :func:`~uavplan_env.world.radar_d2`, :func:`~uavplan_env.world.nofly_d2`) and (violated, depth,
    steepest angle in rad) of the climb limit (:func:`~uavplan_env.world.climb_excess`)."""
    P, U, n, _ = S.shape
    d = np.diff(S, axis=-2)
    length = np.linalg.norm(d, axis=-1).sum(axis=-1)
    p0 = S[..., :-1, :]
    none: tuple[np.ndarray, np.ndarray] = (np.zeros((P, U), dtype=bool), np.zeros((P, U)))
    radar = _zone_terms(radar_d2(cs, p0, d), cs.radars[:, 2], n - 1) if cs.radars.shape[0] else none
    nofly = _zone_terms(nofly_d2(cs, p0, d), cs.nofly[:, 2], n - 1) if cs.nofly.shape[0] else none
    climb_bad, climb_depth, slope = climb_excess(cs, d, None)
    return (
        length,
        radar,
        nofly,
        (np.asarray(climb_bad.any(axis=-1)), climb_depth.sum(axis=-1), np.arctan(slope.max(axis=-1, initial=0.0))),
    )


def building_terms(cs: CompiledScenario, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(violated, depth) (P, U) of the buildings along the sampled paths S (P, U, n, 3): exact tests
    of every sample interval against the prisms (:func:`~uavplan_env.world.building_hits`); the
    depth is the summed length inside the prisms over the intervals, divided by their number
    (the mean over segments, as the radar and no-fly depths)."""
    P, U, n, _ = S.shape
    if not cs.bldg_box.shape[0]:
        return np.zeros((P, U), dtype=bool), np.zeros((P, U))
    hit, inside = building_hits(cs, S[..., :-1, :].reshape(-1, 3), np.diff(S, axis=-2).reshape(-1, 3))
    return np.asarray(hit.reshape(P, U, n - 1).any(axis=-1)), inside.reshape(P, U, n - 1).sum(axis=-1) / (n - 1)


def turn_terms(cs: CompiledScenario, S: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """J_curve (P, U) of the sampled paths S (P, U, n, 3) and (violated, depth, largest angle in
    rad) of the turn limit, by :func:`~uavplan_env.world.turn_cos`."""
    cos, turn_bad = turn_cos(cs, S, None)
    curve = (1.0 - cos).sum(axis=-1)
    turn_depth = np.where(turn_bad, np.maximum(np.arccos(cos) - cs.theta_max[:, None], 0.0), 0.0).sum(axis=-1)
    max_turn = np.arccos(cos.min(axis=-1, initial=1.0))
    return curve, (np.asarray(turn_bad.any(axis=-1)), turn_depth, max_turn)


def clock_positions(cs: CompiledScenario, S: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
    """(pop, n_uav, n_samples, 3): where each UAV is at the shared clock's ticks j = 0..n-1 (the
    positions J_m compares), flying its sampled path S (pop, n_uav, n_samples, 3) at its own
    constant speed v_u: the clock runs until the last arrival, ``T = max_u L_u / v_u``, and at tick
    j UAV u is at arc length ``min(j/(n-1) * T * v_u, L_u)``, hovering at its goal once arrived
    (computed with ``cs.speed_ratio`` = v_u / max v, so that equal speeds give exactly
    ``min(j/(n-1) * max_u L_u, L_u)``); with synchronous timing at ``j/(n-1) * L_u`` (all arrive
    together, speeds unused). ``active`` (pop, n_uav) bool or None (all): the clock ends at the
    last active UAV's arrival (an inactive UAV's rows are computed on that clock but compared with
    nothing)."""
    P, U, n, _ = S.shape
    seglen = np.linalg.norm(np.diff(S, axis=-2), axis=-1)
    cum = np.concatenate([np.zeros((P, U, 1)), np.cumsum(seglen, axis=-1)], axis=-1)
    L = cum[..., -1]
    tau = np.linspace(0.0, 1.0, n)
    if cs.synchronous:
        q = L[..., None] * tau
    else:
        arrive = L / cs.speed_ratio  # (P, U) arrival times in units of the fastest UAV
        T = (arrive if active is None else np.where(active, arrive, 0.0)).max(axis=1)
        q = np.minimum((T[:, None] * cs.speed_ratio)[..., None] * tau, L[..., None])
    return _interp_rows(cum.reshape(P * U, n), q.reshape(P * U, n), S.reshape(P * U, n, 3)).reshape(P, U, n, 3)


def raw_numpy(cs: CompiledScenario, C: np.ndarray, active: np.ndarray | None = None) -> tuple[RawTerms, np.ndarray]:
    """The raw per-UAV quantities of control points C (pop, n_uav, n_control, 3), and the samples;
    ``active`` as in :func:`raw_from_samples`."""
    S = arc_length_samples(cs, C)
    return raw_from_samples(cs, S, active), S


def separation_terms(
    cs: CompiledScenario, pos: np.ndarray, active: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(violated (P, U, U) bool, depth (P, U, U)) of every UAV pair i < j (upper triangle) from the
    clock positions pos (P, U, n, 3) (:func:`clock_positions`): the exact closest approach of the
    pair's relative motion over each tick interval against ``safe_separation``. ``active`` (P, U)
    bool or None (all): a pair with an inactive UAV is clear (depth 0)."""
    P, U = pos.shape[:2]
    pair_viol = np.zeros((P, U, U), dtype=bool)
    pair_depth = np.zeros((P, U, U))
    safe = cs.safe_separation
    for i in range(U):  # loop over UAV pairs (few), never over fleets
        for j in range(i + 1, U):
            rel = pos[:, i] - pos[:, j]  # (P, T, 3)
            d2 = seg_point_d2(rel[:, :-1], np.diff(rel, axis=1), np.zeros(3))
            inside = d2 < safe * safe
            pair_viol[:, i, j] = inside.any(axis=-1)
            pair_depth[:, i, j] = np.where(inside, safe - np.sqrt(d2), 0.0).mean(axis=-1)
    if active is not None:
        both = active[:, :, None] & active[:, None, :]
        pair_viol &= both
        pair_depth[~both] = 0.0
    return pair_viol, pair_depth


def raw_from_samples(cs: CompiledScenario, S: np.ndarray, active: np.ndarray | None = None) -> RawTerms:
    """The raw per-UAV quantities of arc-length samples S (pop, n_uav, n_samples, 3): the stages
    :func:`sample_terms`, :func:`segment_terms`, :func:`building_terms`, :func:`turn_terms`, :func:`clock_positions` and
    :func:`separation_terms` (the numba kernel has one twin of each, tests/test_cost_backends.py).
    ``active`` (pop, n_uav) bool or None (all): an inactive UAV's quantities are 0 and it is in no
    pair (:meth:`PathCost.__call__`)."""
    P, U, n, _ = S.shape
    viol = np.zeros((P, U, len(PATH_CATEGORIES)), dtype=bool)
    depth = np.zeros((P, U, len(PATH_CATEGORIES)))
    height, (viol[..., TERRAIN], depth[..., TERRAIN]), (viol[..., OUT_OF_MAP], depth[..., OUT_OF_MAP]) = sample_terms(
        cs, S
    )
    length, (viol[..., RADAR], depth[..., RADAR]), (viol[..., NOFLY], depth[..., NOFLY]), climb = segment_terms(cs, S)
    viol[..., BUILDING], depth[..., BUILDING] = building_terms(cs, S)
    viol[..., CLIMB], depth[..., CLIMB], max_climb = climb
    curve, (viol[..., TURN], depth[..., TURN], max_turn) = turn_terms(cs, S)
    if U > 1:
        pair_viol, pair_depth = separation_terms(cs, clock_positions(cs, S, active), active)
    else:
        pair_viol, pair_depth = np.zeros((P, U, U), dtype=bool), np.zeros((P, U, U))
    raw = RawTerms(length, height, curve, viol, depth, pair_viol, pair_depth, max_climb, max_turn)
    if active is not None:  # an inactive UAV scores nothing (its pairs are cleared above)
        off = ~active
        for a in (raw.length, raw.height, raw.curve, raw.viol, raw.depth, raw.max_climb, raw.max_turn):
            a[off] = 0
    return raw
