"""Seeded procedural scenarios of a given kind and difficulty (for RL generalisation and stress tests).

``random_scenario(rng, difficulty="easy" | "medium" | "hard", n_uav=1, kind="mountain")`` draws a
world of one of four kinds (:data:`KINDS`), all on the [0, 100]^3 map (so a policy can train on one
kind and be tested on another with the same observation scales):

* ``"mountain"`` (the default, unchanged since it was the only kind): Gaussian peaks on the paper's
  baseline terrain (a..g = 1), radars and no-fly zones, below;
* ``"city"``: nearly flat ground (:data:`CITY_GROUND`) and a street grid of blocks (:data:`CITY`), each block split into 1 to 4
  lots with one building each (a rectangle, some with a corner cut: L-shaped), taller towards the
  centre; plus the difficulty's radars and no-fly zones, fewer;
* ``"suburb"``: rolling ground (the baseline and a few low, wide hills) with sparse low houses
  on a jittered grid of lots;
* ``"ridge"``: a random 12 km x 12 km window of the real Jacksboro elevation model (the built-in
  ``jacksboro.grid.npy``, 100 m cells), scaled onto the map: x, y by 100 / 12 km, heights
  linearly onto [0, relief] (relief 40 / 55 / 70 by difficulty; the ground's shape is real, its
  vertical scale exaggerated into the common box), with radars and no-fly zones.

Buildings stand in [12, 88]^2, away from the start and goal bands. The mountain kind draws, on the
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

from functools import cache
from importlib import resources
from typing import Any

import numpy as np

from uavplan_env._arrays import short
from uavplan_env.scenario import HeightGrid, Scenario, ScenarioError
from uavplan_env.scenario.terrain import Terrain

__all__ = [
    "CITY",
    "CITY_GROUND",
    "DIFFICULTIES",
    "KINDS",
    "MAX_UAV",
    "SUBURB",
    "jacksboro_grid",
    "max_separation",
    "random_scenario",
]

#: The kinds of world :func:`random_scenario` draws (module docstring).
KINDS = ("mountain", "city", "suburb", "ridge")
#: The largest fleet :func:`random_scenario` draws.
MAX_UAV = 32
#: City blocks by difficulty: street width, building heights (lo, hi; towards the centre up to hi),
#: radars, no-fly zones.
CITY: dict[str, dict[str, Any]] = {
    "easy": dict(street=8.0, h=(8.0, 35.0), radars=0, nofly=1),
    "medium": dict(street=6.0, h=(10.0, 60.0), radars=1, nofly=2),
    "hard": dict(street=5.0, h=(15.0, 85.0), radars=2, nofly=3),
}
#: Suburbs by difficulty: houses (lots on a jittered grid, each built with probability p), house
#: heights, hill heights; radars and no-fly zones.
SUBURB: dict[str, dict[str, Any]] = {
    "easy": dict(p=0.35, h=(3.0, 8.0), hills=(8.0, 20.0), radars=1, nofly=1),
    "medium": dict(p=0.5, h=(4.0, 12.0), hills=(12.0, 30.0), radars=2, nofly=2),
    "hard": dict(p=0.65, h=(5.0, 16.0), hills=(15.0, 40.0), radars=3, nofly=3),
}
#: Ridge windows: relief (map units) by difficulty.
RIDGE_RELIEF = {"easy": 40.0, "medium": 55.0, "hard": 70.0}
#: The city's ground: a plane rising 3 units across the map (so roofs sit at their lowest corner's ground).
CITY_GROUND = HeightGrid(np.array([[0.0, 1.5], [1.5, 3.0]]), (0.0, 100.0, 0.0, 100.0))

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


def _threats(
    rng: np.random.Generator, n_radar: int, n_nofly: int, cfg: dict[str, Any]
) -> tuple[np.ndarray, np.ndarray]:
    """Radars and no-fly zones of a non-mountain kind: radii from the difficulty's mountain table."""
    (r0, r1), (f0, f1) = cfg["R"], cfg["nfR"]
    radars = np.c_[rng.uniform(15, 85, (n_radar, 2)), rng.uniform(r0, r1, n_radar)]
    nofly = np.c_[rng.uniform(15, 85, (n_nofly, 2)), rng.uniform(f0, f1, n_nofly), rng.uniform(50, 100, n_nofly)]
    return radars, nofly


def _lot_building(rng: np.random.Generator, x0: float, x1: float, y0: float, y1: float, h: float) -> dict[str, Any]:
    """One building on the lot [x0, x1] x [y0, y1]: a rectangle set back from the lot's edges, a
    third of them L-shaped (one corner cut away)."""
    sx, sy = (x1 - x0) * rng.uniform(0.05, 0.2), (y1 - y0) * rng.uniform(0.05, 0.2)
    a, b, c, d = x0 + sx, x1 - sx, y0 + sy, y1 - sy
    if rng.random() < 1 / 3:
        cx, cy = a + (b - a) * rng.uniform(0.4, 0.7), c + (d - c) * rng.uniform(0.4, 0.7)
        fp = [[a, c], [b, c], [b, cy], [cx, cy], [cx, d], [a, d]]
    else:
        fp = [[a, c], [b, c], [b, d], [a, d]]
    return {"footprint": fp, "height": float(h)}


def _city(rng: np.random.Generator, difficulty: str) -> dict[str, Any]:
    cfg, mcfg = CITY[difficulty], DIFFICULTIES[difficulty]
    street = cfg["street"]
    n = int(rng.integers(4, 6))  # blocks per axis over [12, 88]
    pitch = 76.0 / n
    h0, h1 = cfg["h"]
    tables = []
    for i in range(n):
        for j in range(n):
            bx0, by0 = 12.0 + i * pitch + street / 2, 12.0 + j * pitch + street / 2
            bx1, by1 = bx0 + pitch - street, by0 + pitch - street
            centre = 1.0 - min(1.0, np.hypot((bx0 + bx1) / 2 - 50, (by0 + by1) / 2 - 50) / 45.0)
            ki, kj = int(rng.integers(1, 3)), int(rng.integers(1, 3))  # lots per block
            for a in range(ki):
                for b in range(kj):
                    lx0, lx1 = bx0 + (bx1 - bx0) * a / ki, bx0 + (bx1 - bx0) * (a + 1) / ki
                    ly0, ly1 = by0 + (by1 - by0) * b / kj, by0 + (by1 - by0) * (b + 1) / kj
                    h = h0 + (h1 - h0) * centre * rng.uniform(0.5, 1.0) + rng.uniform(0, 0.2 * (h1 - h0))
                    tables.append(_lot_building(rng, lx0, lx1, ly0, ly1, min(h, h1)))
    radars, nofly = _threats(rng, cfg["radars"], cfg["nofly"], mcfg)
    return dict(height_grid=CITY_GROUND, buildings=tables, radars=radars, nofly=nofly, theta_max_deg=mcfg["theta"])


def _suburb(rng: np.random.Generator, difficulty: str) -> dict[str, Any]:
    cfg, mcfg = SUBURB[difficulty], DIFFICULTIES[difficulty]
    k = int(rng.integers(3, 6))
    (g0, g1) = cfg["hills"]
    peaks = np.c_[rng.uniform(10, 90, (k, 2)), rng.uniform(g0, g1, k), rng.uniform(15, 25, (k, 2))]
    tables = []
    lot = 7.6  # 10 x 10 lots over [12, 88]
    for i in range(10):
        for j in range(10):
            if rng.random() >= cfg["p"]:
                continue
            x0, y0 = 12.0 + i * lot, 12.0 + j * lot
            w, d = rng.uniform(2.5, 4.5, 2)
            ox, oy = rng.uniform(0.5, lot - 0.5 - w), rng.uniform(0.5, lot - 0.5 - d)
            fp = [[x0 + ox, y0 + oy], [x0 + ox + w, y0 + oy], [x0 + ox + w, y0 + oy + d], [x0 + ox, y0 + oy + d]]
            tables.append({"footprint": fp, "height": float(rng.uniform(*cfg["h"]))})
    radars, nofly = _threats(rng, cfg["radars"], cfg["nofly"], mcfg)
    return dict(peaks=peaks, buildings=tables, radars=radars, nofly=nofly, theta_max_deg=mcfg["theta"])


@cache
def jacksboro_grid() -> np.ndarray:
    """The built-in real elevation grid (metres, 100 m cells; ``scripts/jacksboro_dem.py``)."""
    res = resources.files("uavplan_env.scenario") / "builtin" / "jacksboro.grid.npy"
    with resources.as_file(res) as p:
        z = np.load(p, allow_pickle=False).astype(np.float64)
    z.setflags(write=False)
    return z


#: Nodes per side of a ridge window (120 cells of 100 m: 12 km).
RIDGE_NODES = 121


def _ridge(rng: np.random.Generator, difficulty: str) -> dict[str, Any]:
    mcfg = DIFFICULTIES[difficulty]
    z = jacksboro_grid()
    j0 = int(rng.integers(0, z.shape[0] - RIDGE_NODES + 1))
    i0 = int(rng.integers(0, z.shape[1] - RIDGE_NODES + 1))
    w = z[j0 : j0 + RIDGE_NODES, i0 : i0 + RIDGE_NODES]
    span = float(w.max() - w.min())
    ground = (w - w.min()) * (RIDGE_RELIEF[difficulty] / span if span > 0 else 0.0)
    radars, nofly = _threats(rng, mcfg["radars"], mcfg["nofly"], mcfg)
    grid = HeightGrid(ground, (0.0, 100.0, 0.0, 100.0))
    return dict(height_grid=grid, radars=radars, nofly=nofly, theta_max_deg=mcfg["theta"])


_KIND_WORLDS = {"city": _city, "suburb": _suburb, "ridge": _ridge}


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
    kind: str = "mountain",
    n_waypoints: int = 10,
    n_samples: int = 100,
    safe_separation: float = 5.0,
    max_tries: int = 200,
) -> Scenario:
    """A random valid Scenario of ``kind`` (:data:`KINDS`) and ``difficulty`` with ``n_uav`` UAVs (1 to
    :data:`MAX_UAV`). ``seed_or_generator``: an int seed or a ``numpy.random.Generator``."""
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
        raise ScenarioError(
            f"random_scenario: seed_or_generator: expected an int seed >= 0 or a numpy.random.Generator, "
            f"got {short(seed_or_generator)}"
        )
    if not isinstance(difficulty, str) or difficulty not in DIFFICULTIES:
        raise ScenarioError(
            f"random_scenario: difficulty: got {short(difficulty)}; allowed: {' | '.join(DIFFICULTIES)}"
        )
    if not isinstance(kind, str) or kind not in KINDS:
        raise ScenarioError(f"random_scenario: kind: got {short(kind)}; allowed: {' | '.join(KINDS)}")
    if isinstance(n_uav, bool) or not isinstance(n_uav, (int, np.integer)) or not 1 <= n_uav <= MAX_UAV:
        raise ScenarioError(f"random_scenario: n_uav: got {short(n_uav)}; allowed: an integer in [1, {MAX_UAV}]")
    if isinstance(max_tries, bool) or not isinstance(max_tries, (int, np.integer)) or max_tries < 1:
        raise ScenarioError(f"random_scenario: max_tries: got {short(max_tries)}; allowed: an integer >= 1")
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
        if kind == "mountain":  # the draws of the one kind there was, in their order (same seed, same world)
            k = cfg["peaks"]
            (h0, h1), (r0, r1), (f0, f1) = cfg["h"], cfg["R"], cfg["nfR"]
            peaks = np.c_[rng.uniform(10, 90, (k, 2)), rng.uniform(h0, h1, k), rng.uniform(6, 12, (k, 2))]
            radars = np.c_[rng.uniform(15, 85, (cfg["radars"], 2)), rng.uniform(r0, r1, cfg["radars"])]
            nofly = np.c_[
                rng.uniform(15, 85, (cfg["nofly"], 2)),
                rng.uniform(f0, f1, cfg["nofly"]),
                rng.uniform(50, 100, cfg["nofly"]),
            ]
            world: dict[str, Any] = dict(peaks=peaks, radars=radars, nofly=nofly, theta_max_deg=cfg["theta"])
            terrain = Terrain((1.0,) * 7, peaks, "max")
        else:
            world = _KIND_WORLDS[kind](rng, difficulty)
            radars, nofly = world["radars"], world["nofly"]
            terrain = Terrain((1.0,) * 7, world.get("peaks"), "max", world.get("height_grid"))
        axis = int(rng.integers(2))  # fly along x (0) or along y (1)
        flip = bool(rng.integers(2))  # ... in the positive or negative direction
        pts: dict[str, list[np.ndarray]] = {"start": [], "goal": []}
        ok = True
        for _ in range(n_uav):
            for end, edge in (("start", (0.0, 10.0)), ("goal", (90.0, 100.0))):
                lo, hi = edge if not flip else (100.0 - edge[1], 100.0 - edge[0])
                for _try in range(100):
                    p = np.empty(3)
                    p[axis] = rng.uniform(lo, hi)
                    p[1 - axis] = rng.uniform(5, 95)
                    p[2] = float(terrain.height(p[0], p[1])) + rng.uniform(5, 25)
                    if p[2] > 99.0 or not _clear(p, radars, nofly):
                        continue
                    if any(np.linalg.norm(p - q) < safe_separation + _MARGIN for q in pts[end]):
                        continue
                    pts[end].append(p)
                    break
                else:
                    ok = False
            if not ok:
                break
        if not ok:
            continue
        named = difficulty if kind == "mountain" else f"{kind}-{difficulty}"
        try:
            return Scenario(
                starts=np.array(pts["start"]),
                goals=np.array(pts["goal"]),
                name=f"random-{named}-{tag}",
                description=f"procedural {named} scenario, {n_uav} UAV(s)",
                **world,
                n_waypoints=n_waypoints,
                n_samples=n_samples,
                safe_separation=safe_separation,
            )
        except ScenarioError:
            continue
    raise RuntimeError(
        f"random_scenario: no valid {difficulty} {kind} scenario with {n_uav} UAVs in {max_tries} draws "
        f"(safe_separation {safe_separation:g}: a smaller one, fewer UAVs or more max_tries may do)"
    )
