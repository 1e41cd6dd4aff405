"""What every classical planner shares: its settings, its result, shortcutting, the waypoint fit,
and prioritised planning of fleets on the shared clock.

A planner here is a function ``plan_one(world, start, goal, settings, avoid, rng_seed) ->
(vertices (k, 3) or None, info)`` that finds one UAV's polyline from ``start`` to ``goal`` in a
:class:`uavplan_env.world.World` (inflated by ``settings.margin``) while keeping out of the
spheres ``avoid`` (m, 4: x, y, z, radius). :func:`plan_fleet` runs it UAV by UAV and scores the
fleet jointly with :meth:`uavplan_env.PathCost.score_polylines`.

Prioritised planning (fleets). UAV 0 plans alone; UAV u plans after 0..u-1 and is then flown with
them on the scenario's shared clock, by the cost's own rule (``uavplan_env.cost.clock_positions``,
the positions J_m compares). Where UAV u comes closer than ``safe_separation`` to an earlier UAV
at a clock tick, that earlier UAV's position at that tick becomes a sphere of radius
``safe_separation + margin`` that UAV u must avoid, and UAV u replans (at most
``MAX_REPLANS`` times). The spheres are static (held at every time), a conservative stand-in for
the moving UAV near the conflict; the fleet's verdict is always the joint score, never assumed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import uavplan_env as ue
from uavplan_env.cost import CostResult, clock_positions
from uavplan_env.warmup import warm_up
from uavplan_env.world import World

__all__ = [
    "MAX_REPLANS",
    "OBJECTIVES",
    "PlanResult",
    "PlannerSettings",
    "additive_cost",
    "fit_waypoints",
    "plan_fleet",
    "shortcut",
]

OBJECTIVES = ("length", "cost")
#: Replans of one UAV after a separation conflict with the UAVs planned before it.
MAX_REPLANS = 4

PlanOne = Callable[..., "tuple[np.ndarray | None, dict[str, Any]]"]


@dataclass(frozen=True)
class PlannerSettings:
    """``time_limit``: wall seconds per UAV (> 0); ``resolution``: world units (> 0) of the
    terrain checks along a motion and of the grid; ``objective``: "length" | "cost";
    ``margin``: obstacle inflation, world units (>= 0); ``seed``: integer >= 0. ``resolution``
    and ``margin`` None (the default): the scenario's own scale (:meth:`for_scenario`)."""

    time_limit: float = 1.0
    resolution: float | None = None
    objective: str = "length"
    margin: float | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        from baselines.cliargs import LIMITS

        for name in ("time_limit", "resolution"):
            v = getattr(self, name)
            if name == "resolution" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"{name}: got {v!r}; allowed: a finite number > 0")
        if self.time_limit > LIMITS["time_limit"]:
            raise ValueError(
                f"time_limit: got {self.time_limit!r}; allowed: a number in (0, {LIMITS['time_limit']}] "
                "(seconds per UAV, the limit LIMITS['time_limit'])"
            )
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective: got {self.objective!r}; allowed: {' | '.join(OBJECTIVES)}")
        m = self.margin
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m < 0):
            raise ValueError(f"margin: got {m!r}; allowed: a finite number >= 0 (world units)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed: got {self.seed!r}; allowed: an integer >= 0")

    def for_scenario(self, sc: ue.Scenario) -> PlannerSettings:
        """These settings with ``resolution`` and ``margin`` given where they are None: 1 and 0.5
        world units in a unitless scenario (the paper's 100-unit map), and in a metric one the
        height grid's cell (else 1 % of the largest span) and half of it."""
        r, m = default_scale(sc)
        return dataclasses.replace(
            self,
            resolution=r if self.resolution is None else self.resolution,
            margin=m if self.margin is None else self.margin,
        )

    def scale(self) -> tuple[float, float]:
        """(resolution, margin) of settings resolved by :meth:`for_scenario` (what the planners read)."""
        if self.resolution is None or self.margin is None:
            raise ValueError("resolution, margin: not resolved; allowed: settings.for_scenario(scenario) first")
        return float(self.resolution), float(self.margin)


def default_scale(sc: ue.Scenario) -> tuple[float, float]:
    """(resolution, margin) of the planners for ``sc`` when none is given (:meth:`PlannerSettings.for_scenario`)."""
    if sc.units != "m":
        return 1.0, 0.5
    g = sc.height_grid
    if g is not None:
        ny, nx = g.z.shape
        r = min((g.extent[1] - g.extent[0]) / (nx - 1), (g.extent[3] - g.extent[2]) / (ny - 1))
    else:
        r = float(np.ptp(sc.box, axis=1).max()) / 100.0
    return r, r / 2.0


@dataclass
class PlanResult:
    """A planner's fleet: ``polylines`` (one (k_u, 3) array per UAV, start to goal; the straight
    start-goal segment for a UAV whose planner found nothing), ``found`` (per UAV: the planner
    returned a path), ``cost`` (the joint :class:`CostResult` of the polylines, pop 1),
    ``seconds`` (wall time of planning), ``waypoints`` (n_uav, n_waypoints, 3) the least-squares
    fit to the scenario's waypoints and ``fit_cost`` its :class:`CostResult` (its feasibility is
    measured, not assumed), ``info`` per-UAV planner details (replans, states, ...), ``fit_info``
    how the fit was found (:func:`baselines.planners.fit.keep_verdict`: a repair when the
    least-squares fit broke a feasible polyline's verdict)."""

    name: str
    polylines: list[np.ndarray]
    found: list[bool]
    cost: CostResult
    seconds: float
    waypoints: np.ndarray
    fit_cost: CostResult
    info: list[dict[str, Any]] = field(default_factory=list)
    fit_info: dict[str, Any] = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return bool(self.cost.feasible[0])


def additive_cost(A: np.ndarray, B: np.ndarray, w1: float, k: float, z_ref: float) -> np.ndarray:
    """(N,) the ``cost`` objective of straight motions A -> B (N, 3): ``len * (w1 + k (a^2 + ab + b^2) / 3)``
    with a, b the end heights above ``z_ref`` (``w1 J_path + w2 J_height`` with J_height's integral
    form about a fixed reference altitude, exact on a straight motion; ``k = w2 / L0``)."""
    a, b = A[:, 2] - z_ref, B[:, 2] - z_ref
    return np.linalg.norm(B - A, axis=1) * (w1 + k * (a * a + a * b + b * b) / 3.0)


def shortcut(
    world: World,
    V: np.ndarray,
    resolution: float,
    avoid: np.ndarray | None = None,
    motion_cost: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """Greedy shortcutting: from each kept vertex, jump to the farthest later vertex whose straight
    segment is free (``world.segments_free`` at ``resolution``, and outside ``avoid``) and, with
    ``motion_cost(A, B) -> (N,)``, costs no more than the path it replaces (a shortcut that is
    shorter can still cost more: a straight climb instead of a level stretch raises J_height).
    One batched query per kept vertex; the ends are kept. Returns the kept vertices (k', 3)."""
    keep = [0]
    i = 0
    n = V.shape[0]
    along = None
    if motion_cost is not None:  # the path's own cost up to each vertex
        along = np.concatenate([[0.0], np.cumsum(motion_cost(V[:-1], V[1:]))])
    while i < n - 1:
        later = V[i + 1 :]
        ok = world.segments_free(np.repeat(V[i : i + 1], len(later), axis=0), later, resolution).free
        if avoid is not None and len(avoid):
            ok &= spheres_clear(np.repeat(V[i : i + 1], len(later), axis=0), later, avoid)
        if along is not None and motion_cost is not None:
            direct = motion_cost(np.repeat(V[i : i + 1], len(later), axis=0), later)
            ok &= direct <= (along[i + 1 :] - along[i]) * (1 + 1e-12)
            ok[0] = True  # the next vertex itself: the path's own motion
        j = i + 1 + (int(np.flatnonzero(ok)[-1]) if ok.any() else 0)
        keep.append(j)
        i = j
    return V[keep]


def spheres_clear(A: np.ndarray, B: np.ndarray, avoid: np.ndarray) -> np.ndarray:
    """(N,) True where segment A -> B (N, 3) stays outside every sphere ``avoid`` (m, 4)."""
    if not len(avoid):
        return np.ones(A.shape[0], dtype=bool)
    d = B - A
    w = avoid[None, :, :3] - A[:, None, :]
    dd = np.einsum("nk,nk->n", d, d)[:, None]
    t = np.clip(np.einsum("nmk,nk->nm", w, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    q = w - t[..., None] * d[:, None, :]
    return (np.einsum("nmk,nmk->nm", q, q) >= avoid[None, :, 3] ** 2).all(axis=1)


def fit_waypoints(sc: ue.Scenario, polylines: list[np.ndarray]) -> np.ndarray:
    """(n_uav, n_waypoints, 3): the waypoints whose clamped spline, at the chord-length parameters
    of 8 * n_samples points equally spaced along each polyline, is closest to those points in least
    squares (start and goal fixed). The fit smooths corners, so it may break feasibility:
    :func:`plan_fleet` repairs it then (:mod:`baselines.planners.fit`) and scores the result."""
    from uavplan_env.world import spline

    m = 8 * sc.n_samples
    B = spline.basis_matrix(sc.n_waypoints + 2, m)  # (m, n_control) at u = j / (m - 1)
    out = np.empty((sc.n_uav, sc.n_waypoints, 3))
    for u, V in enumerate(polylines):  # a loop over UAVs (few)
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(V, axis=0), axis=1))])
        s = np.linspace(0.0, cum[-1], m)
        Q = np.stack([np.interp(s, cum, V[:, k]) for k in range(3)], axis=1)
        rhs = Q - np.outer(B[:, 0], V[0]) - np.outer(B[:, -1], V[-1])
        out[u] = np.linalg.lstsq(B[:, 1:-1], rhs, rcond=None)[0]
    return np.clip(out, sc.box[:, 0], sc.box[:, 1])


def plan_fleet(name: str, plan_one: PlanOne, scenario: ue.Scenario | str, settings: PlannerSettings) -> PlanResult:
    """Plan every UAV of ``scenario`` with ``plan_one`` by prioritised planning (module
    docstring) and score the fleet jointly."""
    sc = ue.load_scenario(scenario)
    settings = settings.for_scenario(sc)
    margin = settings.scale()[1]
    world = World(sc, margin=margin)
    cost = ue.PathCost(sc)
    polylines: list[np.ndarray] = []
    found: list[bool] = []
    infos: list[dict[str, Any]] = []
    warm_up(sc)  # every kernel the planners and the scoring call, compiled before the clock starts
    t0 = time.perf_counter()
    for u in range(sc.n_uav):
        avoid = np.zeros((0, 4))
        info: dict[str, Any] = {"replans": 0}
        V = None
        for attempt in range(MAX_REPLANS + 1):
            seed = settings.seed + 1000 * u + attempt
            V, info_u = plan_one(world.for_uav(u), sc.starts[u], sc.goals[u], settings, avoid, seed)  # u's limits
            info.update(info_u)
            info["replans"] = attempt
            if V is None or u == 0:
                break
            conflicts = _conflicts(sc, polylines + [V], margin)
            if not len(conflicts):
                break
            avoid = np.concatenate([avoid, conflicts])
        found.append(V is not None)
        polylines.append(V if V is not None else np.stack([sc.starts[u], sc.goals[u]]))
        infos.append(info)
    seconds = time.perf_counter() - t0
    res = cost.score_polylines(polylines)
    from baselines.planners.fit import keep_verdict

    W, fit_cost, fit_info = keep_verdict(cost, fit_waypoints(sc, polylines), None, bool(res.feasible[0]), settings.seed)
    return PlanResult(name, polylines, found, res, seconds, W, fit_cost, infos, fit_info)


def _conflicts(sc: ue.Scenario, polylines: list[np.ndarray], margin: float) -> np.ndarray:
    """(m, 4) spheres at the earlier UAVs' clock positions where the last UAV of ``polylines``
    comes closer than ``safe_separation`` (the cost's rule: positions on the shared clock)."""
    sub = sc.subfleet(np.arange(len(polylines)))  # UAVs 0..u, with their own speeds
    cost = ue.PathCost(sub)
    res = cost.score_polylines(polylines, return_samples=True)
    pos = clock_positions(cost.compiled, res.samples)[0]  # (U, n, 3)
    last = pos[-1]
    d = np.linalg.norm(pos[:-1] - last[None], axis=-1)  # (U - 1, n)
    hit = d < sc.safe_separation
    r = sc.safe_separation + margin
    return np.concatenate([pos[:-1][hit], np.full((int(hit.sum()), 1), r)], axis=1) if hit.any() else np.zeros((0, 4))
