"""Seeded procedural scenarios of a given difficulty (for RL generalisation and stress tests).

``random_scenario(rng, difficulty="easy" | "medium" | "hard", n_uav=1)`` draws, on the
[0, 100]^3 map with the paper's baseline terrain (a..g = 1):

==========  =====  ======  =======  =========  ==============  ==========
difficulty  peaks  radars  no-fly   theta_max  peak heights    radar R
==========  =====  ======  =======  =========  ==============  ==========
easy        5      1       1        75 deg     20-60           10-20
medium      10     3       3        60 deg     30-80           12-25
hard        15     5       5        45 deg     40-95           15-30
==========  =====  ======  =======  =========  ==============  ==========

Peak centres are uniform in [10, 90]^2 with widths 6-12; threat centres uniform in [15, 85]^2;
no-fly radii 4-8 (hard: 5-10) with heights 50-100. Each UAV starts near one map edge and flies
to the opposite edge (a random one of the two axes per scenario), 5-25 units above the ground,
clear of every threat by 2 units, and UAVs' starts and goals are at least ``safe_separation + 2``
apart. Everything comes from the one generator, so the same seed gives the same scenario.
A drawn world is not guaranteed to be solvable (the straight path is usually blocked at
medium and hard), like the built-ins.

Bad parameters raise :class:`~uavplan_env.scenario.ScenarioError` (a ``ValueError``) naming the
parameter and its allowed range before anything is drawn: ``n_waypoints``, ``n_samples`` and
``safe_separation`` take the ranges of the :class:`~uavplan_env.scenario.Scenario` fields of the
same names; a fleet separation no draw can meet (above :func:`max_separation`, computed from
the size of the slab the starts and goals are drawn in) is refused at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavplan_env.scenario import Scenario, ScenarioError
from uavplan_env.scenario.terrain import Terrain

__all__ = ["DIFFICULTIES", "max_separation", "random_scenario"]

DIFFICULTIES: dict[str, dict[str, Any]] = {
    "easy": dict(peaks=5, radars=1, nofly=1, theta=75.0, h=(20.0, 60.0), R=(10.0, 20.0), nfR=(4.0, 8.0)),
    "medium": dict(peaks=10, radars=3, nofly=3, theta=60.0, h=(30.0, 80.0), R=(12.0, 25.0), nfR=(4.0, 8.0)),
    "hard": dict(peaks=15, radars=5, nofly=5, theta=45.0, h=(40.0, 95.0), R=(15.0, 30.0), nfR=(5.0, 10.0)),
}
_MARGIN = 2.0
# the region one UAV's start (or goal) is drawn in: depth along the flight axis, width across it,
# height (z in [0, 99]); see max_separation
_SLAB = (10.0, 90.0, 99.0)


def max_separation(n_uav: int) -> float:
    """The largest ``safe_separation`` at which ``n_uav`` starts can be drawn in ``_SLAB`` at all.

    A necessary condition on ``d = safe_separation + 2`` (``inf`` for one UAV, which has no pair):
    ``d`` at most the slab's diagonal, and ``n_uav`` disjoint balls of diameter ``d`` centred in
    the slab fit in the slab grown by ``d/2``: ``n_uav * pi/6 * d**3 <= (a + d)(b + d)(c + d)``.
    That cubic has one positive root (one sign change); bisection finds it.
    """
    if n_uav < 2:
        return float("inf")
    a, b, c = _SLAB

    def packs(d: float) -> bool:
        return n_uav * np.pi / 6.0 * d**3 <= (a + d) * (b + d) * (c + d)

    lo, hi = 0.0, float(np.sqrt(a * a + b * b + c * c))
    if packs(hi):
        return hi - _MARGIN
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if packs(mid) else (lo, mid)
    return lo - _MARGIN


def _clear(p: np.ndarray, radars: np.ndarray, nofly: np.ndarray) -> bool:
    if radars.size and np.any(
        np.sum((p - np.c_[radars[:, :2], np.zeros(len(radars))]) ** 2, axis=1) < (radars[:, 2] + _MARGIN) ** 2
    ):
        return False
    if nofly.size and np.any(
        (np.sum((p[:2] - nofly[:, :2]) ** 2, axis=1) < (nofly[:, 2] + _MARGIN) ** 2) & (p[2] <= nofly[:, 3] + _MARGIN)
    ):
        return False
    return True


def random_scenario(
    seed_or_generator: int | np.random.Generator,
    difficulty: str = "easy",
    n_uav: int = 1,
    *,
    n_waypoints: int = 10,
    n_samples: int = 100,
    safe_separation: float = 5.0,
    max_tries: int = 200,
) -> Scenario:
    """A random valid Scenario. ``seed_or_generator``: an int seed or a ``numpy.random.Generator``."""
    if isinstance(seed_or_generator, np.random.Generator):
        rng = seed_or_generator
        tag = "gen"
    elif (
        isinstance(seed_or_generator, (int, np.integer))
        and not isinstance(seed_or_generator, bool)
        and seed_or_generator >= 0
    ):
        rng = np.random.default_rng(int(seed_or_generator))
        tag = str(int(seed_or_generator))
    else:
        raise ValueError(
            f"random_scenario: seed_or_generator: expected an int seed >= 0 or a numpy.random.Generator, "
            f"got {seed_or_generator!r:.60}"
        )
    if not isinstance(difficulty, str) or difficulty not in DIFFICULTIES:
        raise ValueError(f"random_scenario: difficulty: got {difficulty!r:.60}; allowed: {' | '.join(DIFFICULTIES)}")
    if isinstance(n_uav, bool) or not isinstance(n_uav, (int, np.integer)) or not 1 <= n_uav <= 8:
        raise ValueError(f"random_scenario: n_uav: got {n_uav!r:.60}; allowed: an integer in [1, 8]")
    if isinstance(max_tries, bool) or not isinstance(max_tries, (int, np.integer)) or max_tries < 1:
        raise ValueError(f"random_scenario: max_tries: got {max_tries!r}; allowed: an integer >= 1")
    try:  # the Scenario fields' own ranges (one definition): a probe world on the default map
        Scenario(
            starts=np.array([[5.0, 5.0, 50.0]]),
            goals=np.array([[95.0, 95.0, 50.0]]),
            n_waypoints=n_waypoints,
            n_samples=n_samples,
            safe_separation=safe_separation,
        )
    except ScenarioError as exc:
        raise ScenarioError(f"random_scenario: {exc}") from None
    limit = max_separation(int(n_uav))
    if safe_separation > limit:
        raise ScenarioError(
            f"random_scenario: safe_separation: {safe_separation:g} is too large for {n_uav} UAVs, whose starts "
            f"(pairwise at least safe_separation + {_MARGIN:g} apart) are drawn in a "
            f"{' x '.join(f'{v:g}' for v in _SLAB)} slab along a map edge; "
            f"allowed: safe_separation <= {limit:.1f} for n_uav = {n_uav}"
        )
    cfg = DIFFICULTIES[difficulty]
    for _ in range(max_tries):
        k = cfg["peaks"]
        (h0, h1), (r0, r1), (f0, f1) = cfg["h"], cfg["R"], cfg["nfR"]
        peaks = np.c_[rng.uniform(10, 90, (k, 2)), rng.uniform(h0, h1, k), rng.uniform(6, 12, (k, 2))]
        radars = np.c_[rng.uniform(15, 85, (cfg["radars"], 2)), rng.uniform(r0, r1, cfg["radars"])]
        nofly = np.c_[
            rng.uniform(15, 85, (cfg["nofly"], 2)),
            rng.uniform(f0, f1, cfg["nofly"]),
            rng.uniform(50, 100, cfg["nofly"]),
        ]
        terrain = Terrain((1.0,) * 7, peaks, "max")
        axis = int(rng.integers(2))  # fly along x (0) or along y (1)
        flip = bool(rng.integers(2))  # ... in the positive or negative direction
        pts: dict[str, list[np.ndarray]] = {"start": [], "goal": []}
        ok = True
        for _ in range(n_uav):
            for kind, edge in (("start", (0.0, 10.0)), ("goal", (90.0, 100.0))):
                lo, hi = edge if not flip else (100.0 - edge[1], 100.0 - edge[0])
                for _try in range(100):
                    p = np.empty(3)
                    p[axis] = rng.uniform(lo, hi)
                    p[1 - axis] = rng.uniform(5, 95)
                    p[2] = float(terrain.height(p[0], p[1])) + rng.uniform(5, 25)
                    if p[2] > 99.0 or not _clear(p, radars, nofly):
                        continue
                    if any(np.linalg.norm(p - q) < safe_separation + _MARGIN for q in pts[kind]):
                        continue
                    pts[kind].append(p)
                    break
                else:
                    ok = False
            if not ok:
                break
        if not ok:
            continue
        try:
            return Scenario(
                starts=np.array(pts["start"]),
                goals=np.array(pts["goal"]),
                name=f"random-{difficulty}-{tag}",
                description=f"procedural {difficulty} scenario, {n_uav} UAV(s)",
                peaks=peaks,
                radars=radars,
                nofly=nofly,
                theta_max_deg=cfg["theta"],
                n_waypoints=n_waypoints,
                n_samples=n_samples,
                safe_separation=safe_separation,
            )
        except ScenarioError:
            continue
    raise RuntimeError(
        f"random_scenario: no valid {difficulty} scenario with {n_uav} UAVs in {max_tries} draws "
        f"(safe_separation {safe_separation:g}: a smaller one, fewer UAVs or more max_tries may do)"
    )
