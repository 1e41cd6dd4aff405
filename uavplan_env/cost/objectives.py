"""Objective vectors and constraint violations of fleets: the cost model seen as a multi-objective problem.

One source of truth with :class:`~uavplan_env.cost.PathCost`: every objective is read from the
same sampled paths, by the same rules (:mod:`uavplan_env.world`) as the scalar cost, and the
constraints are the cost's own verdicts. Objectives (each summed over the fleet's UAVs, all to be
minimised, world units unless noted):

==============  ==========================================================================  ==========
name            definition                                                                  cost term
==============  ==========================================================================  ==========
``length``      the flown length of the sampled path (J_path)                               ``path``
``height``      the altitude variance along the length, ``(1/L0) int (z - mean)^2 ds``      ``height``
                (J_height, errata E3)
``turning``     ``sum_k (1 - cos theta_k)`` over the turns (J_curve without its penalties)  ``curve``
``threat``      threat exposure (below)                                                     --
``separation``  separation exposure (below), fleets only                                    --
==============  ==========================================================================  ==========

Threat exposure. The scalar cost's J_o is a pure penalty: 0 on every feasible path, so it says
nothing about how close a feasible plan flies to a threat. ``threat`` is the penalty's depth
rule applied to the threats widened by a band of ``band`` world units (default
:func:`default_band`: :data:`BAND_FRACTION` = 10 % of the map's larger horizontal span, 10 units
on the 100 x 100 built-ins, 3,070 m on the metric ``jacksboro-*``): for every radar and no-fly zone of radius R, the mean over the path's
sample intervals of ``(R + band - d)+``, d the interval's exact closest approach
(:func:`~uavplan_env.world.radar_d2`, :func:`~uavplan_env.world.nofly_d2`), summed over zones.
On a feasible path each zone adds at most ``band``; a path that keeps ``band`` away from every
threat scores 0; a violating path scores more than ``band`` for the zone it enters.
``separation`` applies the same rule to J_m's pair distances on the shared clock
(:func:`~uavplan_env.cost.path_cost.clock_positions`): per pair, the mean over the clock's tick
intervals of ``(safe_separation + band - distance)+``, summed over pairs.

Constraints (pymoo's convention ``G <= 0`` is feasible): one column per violation category of
:data:`uavplan_env.terms.CATEGORIES` (``separation`` only for fleets), holding the category's
violation depth summed over the UAVs (``CostResult.depth``), 0 where the category is clear; a
flagged category with a depth that rounds to 0 holds :data:`MIN_VIOLATION`, so ``all(G <= 0)`` is
exactly the cost's verdict ``feasible`` (in finite penalty mode, where every total is finite).

Weights. The scalar cost of a feasible fleet is ``w1*length + w2*height + w3*turning`` (the
exposures have weight 0: J_o and J_m vanish on feasible fleets): :func:`objective_weights` and
:func:`weighted_sum` (which sums in the cost's own order, so the equality is exact).

Reference point (hypervolume) per scenario, from the scenario alone (:func:`reference_point`):
``length`` 1.5 x the start-goal distances; ``height`` 1.5 x the variance of an altitude spread
evenly over the map's z range, ``(z_max - z_min)^2 / 12``, per UAV; ``turning`` the most a
feasible path can turn, ``(n_samples - 2) * (1 - cos theta_max)`` per UAV; ``threat`` ``band``
per threat zone (at least one); ``separation`` ``band`` per UAV pair. The last two bound every feasible fleet,
the first two bound the plans of interest (a point outside is not counted: see
:mod:`baselines.moo.indicators`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavplan_env.cost.path_cost import CostResult, PathCost, clock_positions, segment_terms, separation_terms
from uavplan_env.errors import ArgumentError
from uavplan_env.scenario import Scenario
from uavplan_env.terms import CATEGORIES, SEPARATION

__all__ = [
    "MIN_VIOLATION",
    "OBJECTIVES",
    "OBJECTIVE_SETS",
    "OBJECTIVE_TERM",
    "BAND_FRACTION",
    "Objectives",
    "constraint_names",
    "default_band",
    "evaluate_objectives",
    "objective_weights",
    "reference_point",
    "resolve_band",
    "resolve_objectives",
    "weighted_sum",
]

#: Every objective, in the order of the cost's terms (module docstring).
OBJECTIVES = ("length", "height", "turning", "threat", "separation")
#: The cost term each objective reads on a feasible fleet (None: weight 0 in the scalar cost).
OBJECTIVE_TERM: dict[str, str | None] = {
    "length": "path",
    "height": "height",
    "turning": "curve",
    "threat": None,
    "separation": None,
}
#: Named objective sets; ``default`` and ``all`` drop ``separation`` for a single UAV.
OBJECTIVE_SETS: dict[str, tuple[str, ...]] = {
    "default": ("length", "height", "turning", "threat", "separation"),
    "all": OBJECTIVES,
    "paper": ("length", "height", "turning"),
    "length-threat": ("length", "threat"),
    "length-height": ("length", "height"),
}
#: Default width of the exposure band around each threat (and beyond the safe separation), as a
#: fraction of the map's larger horizontal span.
BAND_FRACTION = 0.1
#: The G entry of a flagged category whose depth rounds to 0 (so flagged is never read as feasible).
MIN_VIOLATION = 1e-12


def resolve_objectives(names: str | tuple[str, ...] | list[str] | None, n_uav: int) -> tuple[str, ...]:
    """The objective names of ``names``: a set name of :data:`OBJECTIVE_SETS`, a comma list or a
    sequence of :data:`OBJECTIVES` (None: ``"default"``). ``separation`` is dropped from a named
    set for one UAV and refused when asked for by name. ArgumentError for an unknown name, a
    duplicate or an empty set."""
    if names is None:
        names = "default"
    if isinstance(names, str) and names.strip() in OBJECTIVE_SETS:
        chosen = OBJECTIVE_SETS[names.strip()]
        return tuple(n for n in chosen if n != "separation" or n_uav > 1)
    items = [s.strip() for s in names.split(",")] if isinstance(names, str) else [str(s).strip() for s in names]
    items = [s for s in items if s]
    allowed = f"a set ({', '.join(OBJECTIVE_SETS)}) or a comma list of {', '.join(OBJECTIVES)}"
    if not items:
        raise ArgumentError(f"objectives: the set is empty; allowed: {allowed}")
    for s in items:
        if s not in OBJECTIVES:
            raise ArgumentError(f"objectives: unknown objective {s!r}; allowed: {allowed}")
    if len(set(items)) != len(items):
        raise ArgumentError(f"objectives: {items} names an objective twice; allowed: each at most once")
    if "separation" in items and n_uav == 1:
        raise ArgumentError("objectives: 'separation' needs a fleet (the scenario has one UAV)")
    return tuple(items)


def default_band(scenario: Scenario) -> float:
    """:data:`BAND_FRACTION` x the larger horizontal span of the scenario's map, world units."""
    box = np.asarray(scenario.box, dtype=np.float64)
    return BAND_FRACTION * float(np.ptp(box[:2], axis=1).max())


def resolve_band(band: float | None, scenario: Scenario) -> float:
    """``band`` checked (a finite number > 0), or :func:`default_band` for None; ArgumentError otherwise."""
    if band is None:
        return default_band(scenario)
    try:
        b = float(band)
    except (TypeError, ValueError):
        b = float("nan")
    if not (np.isfinite(b) and b > 0):
        raise ArgumentError(f"band: got {band!r}; allowed: a finite number > 0 (world units) or None (the default)")
    return b


def constraint_names(n_uav: int) -> tuple[str, ...]:
    """The constraint columns of G: :data:`~uavplan_env.terms.CATEGORIES` (no separation for one UAV)."""
    return tuple(c for c in CATEGORIES if c != CATEGORIES[SEPARATION] or n_uav > 1)


@dataclass
class Objectives:
    """Objectives and constraints of a population. ``F`` (pop, k) in ``names`` order; ``G``
    (pop, m) in ``constraints`` order (``<= 0`` feasible); ``penalty`` (pop,) the penalty part of
    the scalar cost (``cost.total - weighted_sum(F_plain)``, 0 on a feasible fleet); ``cost`` the
    :class:`CostResult` they were read from."""

    F: np.ndarray
    G: np.ndarray
    names: tuple[str, ...]
    constraints: tuple[str, ...]
    penalty: np.ndarray
    cost: CostResult

    @property
    def feasible(self) -> np.ndarray:
        """(pop,) bool: every G <= 0 (the cost's verdict)."""
        return np.all(self.G <= 0.0, axis=1)


def _exposures(cost: PathCost, S: np.ndarray, band: float, want: tuple[str, ...]) -> dict[str, np.ndarray]:
    """``threat`` / ``separation`` exposure (pop,) of the samples S (pop, n_uav, n, 3)."""
    cs = cost.compiled
    out: dict[str, np.ndarray] = {}
    if "threat" in want:
        wide = cs._replace(
            radars=np.column_stack([cs.radars[:, :2], cs.radars[:, 2] + band]),
            nofly=np.column_stack([cs.nofly[:, :2], cs.nofly[:, 2] + band, cs.nofly[:, 3]]),
        )
        _, (_, radar), (_, nofly), _ = segment_terms(wide, S)
        out["threat"] = (radar + nofly).sum(axis=1)
    if "separation" in want:
        _, depth = separation_terms(cs._replace(safe_separation=cs.safe_separation + band), clock_positions(cs, S))
        out["separation"] = depth.sum(axis=(1, 2))
    return out


def evaluate_objectives(cost: PathCost, waypoints: np.ndarray, names: tuple[str, ...], band: float) -> Objectives:
    """The :class:`Objectives` of ``waypoints`` (pop, n_uav, n_waypoints, 3): one cost call (with
    samples) plus the exposures read from those samples. ArgumentError if an objective is not
    finite (it cannot be ranked)."""
    res = cost(waypoints, return_samples=True)
    assert res.samples is not None  # asked for
    plain = res.plain_terms
    values = {o: plain[t] for o, t in OBJECTIVE_TERM.items() if t is not None}
    values.update(_exposures(cost, res.samples, band, names))
    F = np.column_stack([values[n] for n in names]) if names else np.zeros((len(res), 0))
    bad = ~np.isfinite(F)
    if bad.any():
        p, j = np.argwhere(bad)[0]
        raise ArgumentError(
            f"objectives: {names[j]} of fleet {p} is {F[p, j]}; allowed: finite values (check the waypoints)"
        )
    cons = constraint_names(cost.n_uav)
    G = np.column_stack(
        [np.where(res.violated[c].any(axis=1), np.maximum(res.depth[c].sum(axis=1), MIN_VIOLATION), 0.0) for c in cons]
    )
    w1, w2, w3 = cost.weights
    penalty = res.total - (w1 * plain["path"] + w2 * plain["height"] + w3 * plain["curve"])
    return Objectives(F, G, names, cons, penalty, res)


def objective_weights(weights: tuple[float, float, float], names: tuple[str, ...]) -> np.ndarray:
    """(k,) the scalar cost's weight of each objective: w1, w2, w3 for length, height, turning; 0
    for the exposures (J_o and J_m are 0 on feasible fleets)."""
    w = dict(zip(("path", "height", "curve"), weights, strict=True))
    return np.array([w[t] if (t := OBJECTIVE_TERM[n]) is not None else 0.0 for n in names])


def weighted_sum(F: np.ndarray, weights: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """(pop,) ``sum_i weights[i] * F[:, i]``, added in the cost's term order (length, height,
    turning, then the exposures), so that with :func:`objective_weights` it equals
    ``CostResult.total`` of a feasible fleet bit for bit."""
    F = np.asarray(F, dtype=np.float64)
    order = sorted(range(len(names)), key=lambda i: OBJECTIVES.index(names[i]))
    total = np.zeros(F.shape[0])
    for i in order:
        total = total + weights[i] * F[:, i]
    return total


def reference_point(cost: PathCost, names: tuple[str, ...], band: float) -> np.ndarray:
    """(k,) the scenario's hypervolume reference point (module docstring)."""
    sc = cost.scenario
    U = sc.n_uav
    z0, z1 = sc.box[2]
    theta = cost.compiled.theta_max
    ref = {
        "length": 1.5 * float(np.linalg.norm(sc.goals - sc.starts, axis=1).sum()),
        "height": 1.5 * U * (z1 - z0) ** 2 / 12.0,
        "turning": float(((sc.n_samples - 2) * (1.0 - np.cos(theta))).sum()),
        "threat": band * max(1, cost.compiled.radars.shape[0] + cost.compiled.nofly.shape[0]),
        "separation": band * U * (U - 1) / 2,
    }
    return np.array([ref[n] for n in names], dtype=np.float64)
