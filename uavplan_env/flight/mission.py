"""Missions: the waypoints an autopilot flies, taken from a fleet's flown path and checked by ``World``.

A plan's flown path is its arc-length samples (``PathCost(sc)(W, return_samples=True).samples``,
or ``PathCost.score_polylines`` for a planner's polyline), ``(n_uav, n_samples, 3)`` in world
units. :func:`missions` turns each UAV's samples into a :class:`Mission`, a short polyline an
autopilot flies leg by leg, in one of two ways:

* ``spacing=D`` (world units, > 0): points at equal steps of at most ``D`` along the flown path,
  start and goal included;
* ``spacing=None`` (default): a simplification that keeps the polyline feasible. From the current
  vertex it jumps to the farthest later sample such that the straight leg to it stays within
  ``tolerance`` world units of every sample it skips and is free under ``World.segments_free``
  (radars, no-fly zones, the map box, terrain clearance every ``resolution`` units, the climb
  limit, and whatever else the World checks). One batched World call per kept vertex. The leg to
  the next sample is always kept, so a flown path that is itself free stays free.

Either way every leg of the result is checked again with ``World.segments_free`` (limits on) and
the verdict is on the mission (``free``, ``reason``, ``first_bad_leg``), so a mission by spacing
that cuts a corner through a radar says so. ``tolerance`` defaults to half the scenario's
``min_clearance``; ``resolution`` to the flown path's sample spacing (what the cost itself reads).

Speed per leg: the UAV's own speed (``Scenario.uav_setting("speed")``, world units per time unit)
under ``constant-speed`` timing; under ``synchronous`` timing, its length over the fleet's shared
flight time (all arrive together), as the cost's shared clock has it (:func:`leg_speeds`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from uavplan_env.errors import ArgumentError
from uavplan_env.scenario import Scenario
from uavplan_env.world import World
from uavplan_env.world.queries import seg_point_d2

__all__ = ["Mission", "leg_speeds", "missions", "path_lengths"]


@dataclass(frozen=True)
class Mission:
    """One UAV's mission: ``points`` (k, 3) world units, start first and goal last; ``speed``
    (k - 1,) world units per time unit on each leg; ``free`` whether every leg passes
    ``World.segments_free``; ``reason`` of the first leg that does not ("" when free) and its
    index ``first_bad_leg`` (-1 when free); ``max_deviation`` the largest distance of a flown-path
    sample from the mission polyline (world units); ``method`` "spacing" or "simplify"."""

    uav: int
    points: np.ndarray
    speed: np.ndarray
    free: bool
    reason: str
    first_bad_leg: int
    max_deviation: float
    method: str

    @property
    def length(self) -> float:
        """Length of the polyline, world units."""
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())

    def as_dict(self) -> dict:
        return {
            "uav": self.uav,
            "method": self.method,
            "n_points": int(self.points.shape[0]),
            "length": self.length,
            "free": self.free,
            "reason": self.reason,
            "first_bad_leg": self.first_bad_leg,
            "max_deviation": self.max_deviation,
            "points": self.points.tolist(),
            "speed": self.speed.tolist(),
        }


def path_lengths(samples: np.ndarray) -> np.ndarray:
    """(n_uav,) length of each UAV's sampled path ``samples`` (n_uav, n, 3)."""
    return np.linalg.norm(np.diff(samples, axis=-2), axis=-1).sum(axis=-1)


def leg_speeds(sc: Scenario, lengths: np.ndarray) -> np.ndarray:
    """(n_uav,) the speed each UAV flies its path at, world units per time unit (module docstring).
    ``lengths`` (n_uav,): the paths' lengths."""
    v = sc.uav_setting("speed")
    if sc.timing == "synchronous":
        T = float(np.max(lengths / v))  # the shared flight time
        return np.where(lengths > 0, lengths / T, v) if T > 0 else v
    return v


def _check_positive(name: str, value: Any) -> float | None:
    """None, or ``value`` as a finite float > 0; ArgumentError naming ``name`` otherwise."""
    if value is None:
        return None
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not np.isfinite(value) or value <= 0:
        raise ArgumentError(f"{name}: got {value!r}; allowed: a finite number > 0 (world units)")
    return float(value)


def _by_spacing(S: np.ndarray, spacing: float) -> np.ndarray:
    """Points along the polyline S (n, 3) at equal arc-length steps of at most ``spacing``."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(S, axis=0), axis=1))])
    n = max(int(np.ceil(cum[-1] / spacing - 1e-9)), 1)  # legs: equal ones, none longer than spacing
    s = np.linspace(0.0, cum[-1], n + 1)
    return np.stack([np.interp(s, cum, S[:, k]) for k in range(3)], axis=1)


def _simplify(world: World, S: np.ndarray, tolerance: float, resolution: float) -> np.ndarray:
    n = S.shape[0]
    keep = [0]
    i = 0
    while i < n - 1:
        js = np.arange(i + 1, n)
        ok = world.segments_free(np.repeat(S[i : i + 1], js.size, axis=0), S[js], resolution=resolution).free
        # the deviation of every skipped sample k (i < k < j) from leg i -> j, for all j at once: (m, m)
        inner = S[i + 1 :]
        d2 = seg_point_d2(S[i], (S[js] - S[i])[:, None, :], inner[None, :, :])
        skipped = js[None, :] < js[:, None]  # row j, column k: k strictly before j
        dev = np.sqrt(np.where(skipped, d2, 0.0).max(axis=1))
        ok &= dev <= tolerance
        ok[0] = True  # the next sample: the flown path's own interval
        # a straight leg is checked whole, so the farthest good sample is the next vertex
        i = int(js[np.flatnonzero(ok)[-1]])
        keep.append(i)
    return S[keep]


def missions(
    sc: Scenario,
    samples: np.ndarray,
    spacing: float | None = None,
    tolerance: float | None = None,
    resolution: float | None = None,
    world: World | None = None,
) -> list[Mission]:
    """One :class:`Mission` per UAV from the flown path ``samples`` (n_uav, n, 3), world units
    (module docstring for ``spacing``, ``tolerance``, ``resolution``). ``world``: the World whose
    queries check the legs (default ``World(sc)``; each UAV's legs with ``world.for_uav(u)``)."""
    S_all = np.asarray(samples, dtype=np.float64)
    if S_all.ndim != 3 or S_all.shape[0] != sc.n_uav or S_all.shape[2] != 3 or S_all.shape[1] < 2:
        raise ArgumentError(f"samples: expected shape ({sc.n_uav}, n >= 2, 3), got {S_all.shape}")
    if not np.all(np.isfinite(S_all)):
        raise ArgumentError("samples: contains NaN or inf; allowed: finite coordinates")
    spacing = _check_positive("spacing", spacing)
    tol = _check_positive("tolerance", tolerance)
    tol = 0.5 * float(sc.min_clearance) if tol is None else tol
    world = World(sc) if world is None else world
    lengths = path_lengths(S_all)
    speeds = leg_speeds(sc, lengths)
    out = []
    for u in range(sc.n_uav):
        S = S_all[u]
        w = world.for_uav(u)
        res = _check_positive("resolution", resolution)
        if res is None:
            res = max(float(lengths[u]) / (S.shape[0] - 1), 1e-9)
        P = _by_spacing(S, spacing) if spacing is not None else _simplify(w, S, tol, res)
        # drop repeated points (a hovering tail, a degenerate interval): a leg needs a direction
        step = np.linalg.norm(np.diff(P, axis=0), axis=1)
        P = np.concatenate([P[:1], P[1:][step > 1e-9]]) if P.shape[0] > 2 else P
        verdict = w.segments_free(P[:-1], P[1:], resolution=res)
        bad = np.flatnonzero(~verdict.free)
        dev = float(np.sqrt(seg_point_d2(P[None, :-1], np.diff(P, axis=0)[None], S[:, None]).min(axis=1).max()))
        out.append(
            Mission(
                uav=u,
                points=P,
                speed=np.full(P.shape[0] - 1, float(speeds[u])),
                free=bool(bad.size == 0),
                reason=str(verdict.reason[bad[0]]) if bad.size else "",
                first_bad_leg=int(bad[0]) if bad.size else -1,
                max_deviation=dev,
                method="spacing" if spacing is not None else "simplify",
            )
        )
    return out
