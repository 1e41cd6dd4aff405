"""Corner repair: round a polyline's corners until every one keeps the UAV's turn limit.

The sampling planners' motions are straight segments checked one at a time, so nothing in the
planner sees the angle between two motions; the cost measures it on the sampled path (a turn of
more than ``theta_max`` between consecutive sample intervals, ``ds = L / (n_samples - 1)`` long,
is infeasible, :mod:`uavplan_env.cost.path_cost`). This post-pass repairs that with
:class:`World` queries.

A corner is *sharp* when its turn exceeds ``TARGET * theta_max`` or a sample interval across it
would climb steeper than ``TARGET_CLIMB * tan(climb_max)`` (the chord of a climbing turn climbs
steeper than either segment: its horizontal part shrinks with the turn). A sharp corner at vertex
``Q`` (turn ``theta`` from direction ``u_in`` to ``u_out``) is replaced by one of these candidates,
the valid one that leaves the smallest excess:

* a **fillet**: the circular arc tangent to both segments at distance ``d`` from ``Q``, flown as
  ``m`` equal chords, so the turns are ``theta / (2m)`` at the tangent points and ``theta / m``
  between chords. ``m = ceil(theta / (FILLET_TURN theta_max))`` (and one more), and ``d`` is the
  smallest tangent distance whose chords are ``CHORD`` sample intervals long (and 1.5 times it),
  at most ``CUT`` of the shorter neighbouring segment: chords longer than a sample interval mean
  no sample interval spans two corners, so the sampled turn is at most a corner's;
* an **outer cut** for a path that wraps around an obstacle (the obstacle then lies inside the
  corner, where every fillet runs): the vertex is replaced by the two points ``d / 2`` before and
  after it along the corner's tangent ``u_in + u_out`` (the new segment passes through the vertex,
  outside the corner), with new segments to the neighbours.

Every new segment must be valid (``World.segments_free`` at the planner's resolution, with the
climb limit, and outside the ``avoid`` spheres of prioritised planning), one batched query per
corner. Rounds repeat (``MAX_ROUNDS``) while a cut still lowers a corner's excess; neighbouring
corners are never cut in the same round (a cut checks the segments to its neighbours as they
are). Short segments (less than one sample interval) are first skipped where the skipping segment
is valid: two corners that close are one corner to the sampled path.

The sampling planners also check their motions :data:`CLIMB_HEADROOM_DEG` below the climb limit
(:func:`with_climb_headroom`), so that a rounded climbing turn has room. The verdict is still
measured by the cost, never assumed (a corner that no valid candidate fixes stays).
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from baselines.planners.base import spheres_clear
from uavplan_env.world import World

__all__ = [
    "CHORD",
    "CLIMB_HEADROOM_DEG",
    "CUT",
    "FILLET_TURN",
    "MAX_ROUNDS",
    "TARGET",
    "TARGET_CLIMB",
    "round_corners",
    "turn_angles",
    "with_climb_headroom",
]

#: a corner is sharp when its turn exceeds this fraction of theta_max ...
TARGET = 0.9
#: ... or when a sample interval across it would climb steeper than this fraction of tan(climb_max)
TARGET_CLIMB = 0.98
#: a fillet's chords turn by at most this fraction of theta_max
FILLET_TURN = 0.75
#: a fillet's chords are at least this many sample intervals long
CHORD = 1.3
#: a cut takes at most this fraction of each neighbouring segment
CUT = 0.45
#: degrees of climb the sampling planners keep below the UAV's limit (module docstring)
CLIMB_HEADROOM_DEG = 3.0
#: rounds of cutting
MAX_ROUNDS = 12


def with_climb_headroom(world: World, degrees: float = CLIMB_HEADROOM_DEG) -> World:
    """A copy of ``world`` whose segment checks hold every UAV to ``climb_max - degrees`` (at least
    0; no limit stays no limit). Everything else is shared."""
    cs = world.compiled
    tighter = np.maximum(cs.climb_max - np.radians(degrees), 0.0)
    tan = np.where(np.isinf(cs.tan_climb_max), np.inf, np.tan(tighter))
    tan.setflags(write=False)
    other = copy.copy(world)
    other.compiled = cs._replace(tan_climb_max=tan)
    return other


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def _angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(...,) the angle (rad) between the vectors u and v (..., 3); 0 where one has zero length."""
    nu, nv = np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)
    c = np.einsum("...k,...k->...", u, v) / np.maximum(nu * nv, 1e-300)
    return np.where((nu > 0) & (nv > 0), np.arccos(np.clip(c, -1.0, 1.0)), 0.0)


def turn_angles(V: np.ndarray) -> np.ndarray:
    """(k - 2,) the turn angle (rad) at each interior vertex of the polyline ``V`` (k, 3)."""
    d = np.diff(V, axis=0)
    return _angle(d[:-1], d[1:])


def _chord_slope(u1: np.ndarray, u2: np.ndarray) -> np.ndarray:
    """(...,) the steepest slope |dz| / horizontal of a sample interval spanning a corner from the
    unit direction u1 to u2 (..., 3): its chord is ``a u1 + (1 - a) u2`` for some a in (0, 1)."""
    worst = np.zeros(u1.shape[:-1])
    for a in (0.25, 0.5, 0.75):
        v = a * u1 + (1.0 - a) * u2
        worst = np.maximum(worst, np.abs(v[..., 2]) / np.maximum(np.linalg.norm(v[..., :2], axis=-1), 1e-300))
    return worst


class _Limits:
    """The excess of corners over their targets (<= 1: within both)."""

    def __init__(self, world: World):
        self.turn = TARGET * float(world.compiled.theta_max[world.uav])
        self.slope = TARGET_CLIMB * float(np.tan(world.compiled.climb_max[world.uav]))  # inf at 90 degrees

    def excess(self, V: np.ndarray) -> np.ndarray:
        """(k - 2,) per interior vertex of the polyline V (k, 3)."""
        d = np.diff(V, axis=0)
        u1, u2 = _unit(d[:-1]), _unit(d[1:])
        return np.maximum(_angle(u1, u2) / self.turn, _chord_slope(u1, u2) / self.slope)


def _fillet(Q: np.ndarray, u_in: np.ndarray, u_out: np.ndarray, theta: float, d: float, m: int) -> np.ndarray:
    """(m + 1, 3) the arc tangent to both segments at distance d from the corner Q, as m chords."""
    a, b = Q - d * u_in, Q + d * u_out
    r = d / math.tan(theta / 2.0)
    centre = Q + _unit(u_out - u_in) * math.hypot(d, r)
    ea, eb = a - centre, b - centre
    t = np.linspace(0.0, 1.0, m + 1)[:, None]
    s = math.sin(theta)
    return centre + (np.sin((1.0 - t) * theta) * ea + np.sin(t * theta) * eb) / s


def _candidates(V: np.ndarray, i: int, ds: float, theta_max: float) -> list[np.ndarray]:
    """Replacement point sequences for the corner at vertex i of V (module docstring)."""
    P, Q, R = V[i - 1], V[i], V[i + 1]
    l_in, l_out = float(np.linalg.norm(Q - P)), float(np.linalg.norm(R - Q))
    u_in, u_out = (Q - P) / l_in, (R - Q) / l_out
    theta = float(_angle(u_in, u_out))
    cap = CUT * min(l_in, l_out)
    out: list[np.ndarray] = []
    if 1e-6 < theta < math.pi - 1e-6:
        m0 = max(1, math.ceil(theta / (FILLET_TURN * theta_max)))
        for m in (m0, m0 + 1):
            r_min = CHORD * ds / (2.0 * math.sin(theta / (2.0 * m)))
            d_min = r_min * math.tan(theta / 2.0)
            for d in (d_min, 1.5 * d_min, 0.5 * cap):
                out.append(_fillet(Q, u_in, u_out, theta, min(d, cap), m))
    t = _unit(u_in + u_out)
    for d in (cap, 0.5 * cap, 3.0 * ds):
        d = min(d, cap)
        out.append(np.stack([Q - 0.5 * d * t, Q + 0.5 * d * t]))
    return out


def _drop_short(world: World, V: np.ndarray, resolution: float, avoid: np.ndarray) -> np.ndarray:
    """``V`` without the interior vertices less than one sample interval from a neighbour, where the
    segment skipping them is valid (module docstring)."""
    for _ in range(len(V)):
        if len(V) < 3:
            return V
        seg = np.linalg.norm(np.diff(V, axis=0), axis=1)
        ds = seg.sum() / (world.scenario.n_samples - 1)
        short = np.flatnonzero(np.minimum(seg[:-1], seg[1:]) < ds) + 1
        if not short.size:
            return V
        short = short[np.concatenate([[True], np.diff(short) > 1])]
        ok = world.segments_free(V[short - 1], V[short + 1], resolution).free
        ok &= spheres_clear(V[short - 1], V[short + 1], avoid)
        if not ok.any():
            return V
        V = np.delete(V, short[ok], axis=0)
    return V


def round_corners(
    world: World, V: np.ndarray, resolution: float, avoid: np.ndarray | None = None
) -> tuple[np.ndarray, dict[str, Any]]:
    """The polyline ``V`` (k, 3) with its sharp corners rounded (module docstring) and details:
    ``corner_cuts`` (corners replaced), ``corner_rounds``, ``sharp_left`` (corners still sharp)."""
    limits = _Limits(world)
    theta_max = float(world.compiled.theta_max[world.uav])
    avoid = np.zeros((0, 4)) if avoid is None else avoid
    n_samples = world.scenario.n_samples
    cuts, rounds = 0, 0
    V = _drop_short(world, np.asarray(V, dtype=float), resolution, avoid)
    for rounds in range(1, MAX_ROUNDS + 1):
        ds = float(np.linalg.norm(np.diff(V, axis=0), axis=1).sum()) / (n_samples - 1)
        excess = limits.excess(V)
        sharp = np.flatnonzero(excess > 1.0) + 1
        if not sharp.size:
            rounds -= 1
            break
        sharp = sharp[np.concatenate([[True], np.diff(sharp) > 1])] if sharp.size > 1 else sharp
        chosen: dict[int, np.ndarray] = {}
        for i in sharp:  # a loop over the few sharp corners; each corner's candidates in one query
            i = int(i)
            cands = _candidates(V, i, ds, theta_max)
            paths = [np.vstack([V[i - 1 : i], c, V[i + 1 : i + 2]]) for c in cands]
            A = np.concatenate([p[:-1] for p in paths])
            B = np.concatenate([p[1:] for p in paths])
            free = world.segments_free(A, B, resolution).free & spheres_clear(A, B, avoid)
            ends = np.cumsum([len(p) - 1 for p in paths])
            best, best_excess = None, float(excess[i - 1])
            for k, p in enumerate(paths):
                lo = 0 if k == 0 else ends[k - 1]
                if not free[lo : ends[k]].all():
                    continue
                e = float(limits.excess(p).max())
                if e < best_excess - 1e-9:
                    best, best_excess = cands[k], e
            if best is not None:
                chosen[i] = best
        if not chosen:
            break
        parts: list[np.ndarray] = []
        for i, p in enumerate(V):
            parts.append(chosen[i] if i in chosen else p[None])
        V = np.concatenate(parts)
        cuts += len(chosen)
    left = int((limits.excess(V) > 1.0).sum())
    return V, {"corner_cuts": cuts, "corner_rounds": rounds, "sharp_left": left}
