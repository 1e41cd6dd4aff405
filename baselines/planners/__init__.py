"""Classical path planners as agents of the suite, registered by name like the optimizers.

Names: ``rrtstar``, ``informed-rrtstar``, ``bitstar``, ``prmstar`` (OMPL 2.0.1 through its
Python bindings, :mod:`baselines.planners.sampling`) and ``astar`` (a 3-D grid minimum-cost path
with scikit-image, then shortcutting, :mod:`baselines.planners.grid`); all in the optional extra
``ompl`` (``pip install 'uavplan[ompl]'``: ompl, scikit-image). The package imports without them;
:func:`plan` of a planner whose library is missing raises :class:`MissingLibraryError` naming
the extra.

    from baselines import planners
    res = planners.plan("rrtstar", "paper-single", time_limit=2.0, objective="length", seed=0)
    res.cost.total, res.cost.feasible, res.polylines, res.waypoints, res.fit_cost.feasible

Every planner finds each UAV's polyline in a :class:`uavplan_env.world.World` of the scenario
(the cost's own rules, obstacles inflated by ``margin``); a fleet is planned by prioritised
planning on the shared clock (:mod:`baselines.planners.base`); the result is scored jointly as
polylines (:meth:`uavplan_env.PathCost.score_polylines`) and fitted to the scenario's
waypoints, the fit scored too. docs/planners.md says which to pick for what.
"""

from __future__ import annotations

import importlib.util
from functools import partial

from baselines.planners.base import OBJECTIVES, PlannerSettings, PlanResult

__all__ = [
    "OBJECTIVES",
    "PLANNERS",
    "MissingLibraryError",
    "PlanResult",
    "PlannerSettings",
    "available",
    "is_planner",
    "plan",
]

#: planner name -> the import name of the library it needs
PLANNERS: dict[str, str] = {
    "rrtstar": "ompl",
    "informed-rrtstar": "ompl",
    "bitstar": "ompl",
    "prmstar": "ompl",
    "astar": "skimage",
}


class MissingLibraryError(ImportError):
    """A planner's optional library is not installed (the message names the extra ``ompl``)."""


def is_planner(name: str) -> bool:
    """True for a planner name (installed or not)."""
    return name in PLANNERS


def available() -> list[str]:
    """The planner names whose library is installed, in registry order."""
    return [n for n, lib in PLANNERS.items() if importlib.util.find_spec(lib) is not None]


def plan(
    name: str,
    scenario,
    *,
    time_limit: float = 1.0,
    resolution: float | None = None,
    objective: str = "length",
    margin: float | None = None,
    seed: int = 0,
) -> PlanResult:
    """Plan ``scenario`` (a Scenario, built-in name or TOML path) with planner ``name``.
    ``time_limit``: wall seconds per UAV; ``resolution``: world units; ``objective``:
    "length" | "cost"; ``margin``: obstacle inflation (world units); ``seed``: integer >= 0.
    ``resolution``, ``margin`` None: the scenario's scale (``PlannerSettings.for_scenario``: 1 and
    0.5 in a unitless scenario; a metric one's grid cell and half of it)."""
    if name not in PLANNERS:
        raise ValueError(f"planner: got {name!r}; allowed: {' | '.join(PLANNERS)}")
    if importlib.util.find_spec(PLANNERS[name]) is None:
        raise MissingLibraryError(f"planner {name!r} needs {PLANNERS[name]}: pip install 'uavplan[ompl]'")
    settings = PlannerSettings(
        time_limit=time_limit, resolution=resolution, objective=objective, margin=margin, seed=seed
    )
    from baselines.planners.base import plan_fleet

    if name == "astar":
        from baselines.planners import grid

        return plan_fleet(name, grid.plan_one, scenario, settings)
    from baselines.planners import sampling

    if name == "prmstar" and objective != "length":
        raise ValueError(sampling.PRM_OBJECTIVE_ERROR)
    return plan_fleet(name, partial(sampling.plan_one, name), scenario, settings)
