"""uavplan_env: the 3-D UAV path-planning world of the SDSCHO paper, as data, a batched cost and envs.

Public API::

    import uavplan_env as ue
    ue.list_scenarios(); sc = ue.load_scenario("paper-single")
    cost = ue.PathCost(sc); res = cost(waypoints)      # (pop, n_uav, n_waypoints, 3)
    prob = ue.PlanningProblem(sc); prob.objective(X)   # (pop, dim) -> (pop,)
    ue.random_scenario(seed, "medium", n_uav=3)         # seeded procedural worlds
    w = ue.World(sc); w.segments_free(A, B).reason      # the cost's validity rules as queries
    ue.render.render_rgb(sc, waypoints)                 # (H, W, 3) uint8 picture

Imports no torch and compiles nothing at import time.
"""

from __future__ import annotations

import importlib
from typing import Any

# Public name -> the module that defines it. Nothing below is imported until it is first used, so
# ``import uavplan_env`` loads no env module, no PettingZoo and no numba kernel (a test holds this).
_LAZY: dict[str, str] = {
    "CATEGORIES": "uavplan_env.cost",
    "TERMS": "uavplan_env.cost",
    "CostResult": "uavplan_env.cost",
    "PathCost": "uavplan_env.cost",
    "PlanningProblem": "uavplan_env.cost.problem",
    "random_scenario": "uavplan_env.world.procedural",
    "DEFAULTS": "uavplan_env.scenario",
    "Georef": "uavplan_env.scenario",
    "HeightGrid": "uavplan_env.scenario",
    "Scenario": "uavplan_env.scenario",
    "ScenarioError": "uavplan_env.scenario",
    "list_scenarios": "uavplan_env.scenario",
    "load_scenario": "uavplan_env.scenario",
    "save_scenario": "uavplan_env.scenario",
    "Terrain": "uavplan_env.scenario.terrain",
    "from_lonlat": "uavplan_env.scenario.geo",
    "to_lonlat": "uavplan_env.scenario.geo",
    "World": "uavplan_env.world",
    "FleetVectorEnv": "uavplan_env.envs.fleet_vector",
    "UavplanEnvError": "uavplan_env.errors",
    "ArgumentError": "uavplan_env.errors",
    "ArgumentTypeError": "uavplan_env.errors",
    "EnvConfigError": "uavplan_env.errors",
}
# Subpackages and modules reachable as attributes (``ue.render``, ``ue.multi_uav_v0``), loaded on first use.
_SUBMODULES = ("scenario", "world", "cost", "render", "envs", "flight", "multi_uav_v0", "registration")

__all__ = sorted(_LAZY)

# Importing the package registers the Gymnasium ids (entry points are strings: no env module is
# imported) and arranges the PettingZoo ids to be registered when PettingZoo is imported.
from uavplan_env import registration as _registration  # noqa: E402

_registration.register_envs()


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"uavplan_env.{name}")
    raise AttributeError(f"module 'uavplan_env' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY, *_SUBMODULES])
