"""OMPL 2.0.1 sampling planners (``rrtstar``, ``informed-rrtstar``, ``bitstar``, ``prmstar``) on
the world of a scenario, through OMPL's Python bindings (extra ``ompl``).

The space is R^3 bounded by the map box. Validity comes from :class:`uavplan_env.world.World`
(the cost's own rules, obstacles inflated by the settings' margin): a state is valid when
``World.segment_ok(p, p)`` (terrain, radars, no-fly zones, box), a motion when
``World.segment_ok(a, b, resolution)`` (exact radar and no-fly tests, terrain every
``resolution`` units, the climb limit on the motion itself) and it keeps out of the conflict
spheres of prioritised planning. Every motion OMPL accepts therefore meets the climb limit
exactly as the cost measures it.

Objectives. ``length``: OMPL's ``PathLengthOptimizationObjective``. ``cost``: a Python
``OptimizationObjective`` carrying the two cost terms that are additive along a path,
``w1 * J_path + w2 * J_height`` with J_height's integral form ``(1/L0) * integral (z - z_ref)^2
ds``, exact on each straight motion (``len * (a^2 + ab + b^2) / 3`` for end heights a, b above
z_ref); z_ref is the mean of the start and goal altitudes (the true J_height uses the path's own
mean altitude, unknown while the tree grows). Its admissible heuristic is ``w1 * distance``.
J_o (threats) and the climb limit are hard constraints of the validity checks (the feasible set
of the cost); J_curve and the turn limit depend on consecutive motions and cannot be an OMPL
motion cost: the found path's corners are cut to the turn limit afterwards
(:mod:`baselines.planners.corners`, with the same validity checks), and the verdict is measured
when the result is scored, never assumed. J_m (separation) is
handled by prioritised planning (:mod:`baselines.planners.base`).

Seeds. ``ompl.util.RNG.setSeed(seed)`` is honoured by OMPL only before its first random number
in a process (later calls print an error and do not reseed), and the budget is wall time, so the
number of iterations depends on the machine's speed and load: the same seed gives the same path
only for the first plan in a fresh process on an idle machine. Runs are comparable in
distribution, not bitwise. ``prmstar`` supports ``objective="length"`` only: PRM* grows its
roadmap in a second thread, and a Python objective called from it deadlocks in OMPL 2.0.1's
bindings (measured).
"""

from __future__ import annotations

import math
from functools import partial
from typing import Any

import numpy as np

from baselines.planners.base import PlannerSettings, additive_cost, shortcut, spheres_clear
from baselines.planners.corners import round_corners, with_climb_headroom
from uavplan_env.warmup import warm_up
from uavplan_env.world import World

__all__ = ["OMPL_PLANNERS", "PRM_OBJECTIVE_ERROR", "plan_one"]

#: our name -> the OMPL geometric planner class name
OMPL_PLANNERS = {
    "rrtstar": "RRTstar",
    "informed-rrtstar": "InformedRRTstar",
    "bitstar": "BITstar",
    "prmstar": "PRMstar",
}

PRM_OBJECTIVE_ERROR = (
    "objective: prmstar supports 'length' only (its roadmap thread deadlocks with a Python "
    "objective in OMPL 2.0.1); allowed for 'cost': rrtstar | informed-rrtstar | bitstar | astar"
)
_SEEDED: list[int] = []


def _ompl() -> tuple[Any, Any, Any]:
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        from baselines.planners import MissingLibraryError

        raise MissingLibraryError("the OMPL planners need OMPL's Python bindings: pip install 'uavplan[ompl]'") from exc
    return ob, og, ou


def plan_one(
    name: str,
    world: World,
    start: np.ndarray,
    goal: np.ndarray,
    settings: PlannerSettings,
    avoid: np.ndarray,
    seed: int,
) -> tuple[np.ndarray | None, dict[str, Any]]:
    """One UAV's polyline (k, 3) from ``start`` to ``goal`` by OMPL planner ``name`` within
    ``settings.time_limit`` seconds, or None when it found no exact solution; and details."""
    ob, og, ou = _ompl()
    if name == "prmstar" and settings.objective != "length":
        raise ValueError(PRM_OBJECTIVE_ERROR)
    ou.setLogLevel(ou.LOG_NONE)
    if not _SEEDED:
        ou.RNG.setSeed(int(seed) + 1)  # OMPL rejects seed 0; honoured once per process (module docstring)
        _SEEDED.append(seed)
    sc = world.scenario
    world = with_climb_headroom(world)  # room for the corner cuts below (baselines.planners.corners)
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(sc.box[i, 0]))
        bounds.setHigh(i, float(sc.box[i, 1]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    res = settings.scale()[0]

    def point(s: Any) -> np.ndarray:
        return np.array((s[0], s[1], s[2]))

    def state_ok(s: Any) -> bool:
        p = point(s)
        return world.segment_ok(p, p, None) and bool(spheres_clear(p[None], p[None], avoid)[0])

    class Motion(ob.MotionValidator):  # type: ignore[name-defined]
        def checkMotion(self, s1: Any, s2: Any) -> bool:
            a, b = point(s1), point(s2)
            return world.segment_ok(a, b, res) and bool(spheres_clear(a[None], b[None], avoid)[0])

    warm_up(sc)  # the World kernel's signatures compiled (or loaded) before OMPL's clock starts
    si.setStateValidityChecker(state_ok)
    motion = Motion(si)
    si.setMotionValidator(motion)
    si.setup()
    s0 = space.allocState()
    s1 = space.allocState()
    for i in range(3):
        s0[i] = float(start[i])
        s1[i] = float(goal[i])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(s0, s1)
    if settings.objective == "length":
        objective = ob.PathLengthOptimizationObjective(si)
    else:
        w1, w2, _ = sc.weights
        objective = _cost_objective(ob, si, w1, w2 / float(np.linalg.norm(goal - start)), 0.5 * (start[2] + goal[2]))
    pdef.setOptimizationObjective(objective)
    planner = getattr(og, OMPL_PLANNERS[name])(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    status = planner.solve(float(settings.time_limit))
    info: dict[str, Any] = {"status": str(status), "exact": bool(pdef.hasExactSolution())}
    if not pdef.hasExactSolution():
        return None, info
    path = pdef.getSolutionPath()
    V = np.array([[path.getState(i)[k] for k in range(3)] for i in range(path.getStateCount())])
    V[0], V[-1] = start, goal
    if settings.objective == "length":
        V = shortcut(world, V, res, avoid)
    else:  # a shortcut shortens, but could raise J_height: only those that cost no more are taken
        w1, w2, _ = sc.weights
        k = w2 / float(np.linalg.norm(goal - start))
        V = shortcut(world, V, res, avoid, partial(additive_cost, w1=w1, k=k, z_ref=0.5 * (start[2] + goal[2])))
    V, corner_info = round_corners(world, V, res, avoid)  # the turn limit, which no motion check sees
    info.update(corner_info)
    info["vertices"] = int(V.shape[0])
    return V, info


def _cost_objective(ob: Any, si: Any, w1: float, k: float, z_ref: float) -> Any:
    """The ``cost`` objective (module docstring): per motion ``len * (w1 + k (a^2 + ab + b^2) / 3)``."""

    class CostObjective(ob.OptimizationObjective):
        def stateCost(self, s: Any) -> Any:
            return ob.Cost(0.0)

        def motionCost(self, s1: Any, s2: Any) -> Any:
            a, b = s1[2] - z_ref, s2[2] - z_ref
            d = math.sqrt((s1[0] - s2[0]) ** 2 + (s1[1] - s2[1]) ** 2 + (s1[2] - s2[2]) ** 2)
            return ob.Cost(d * (w1 + k * (a * a + a * b + b * b) / 3.0))

        def motionCostHeuristic(self, s1: Any, s2: Any) -> Any:
            return ob.Cost(w1 * math.sqrt((s1[0] - s2[0]) ** 2 + (s1[1] - s2[1]) ** 2 + (s1[2] - s2[2]) ** 2))

    return CostObjective(si)
