"""One call from a plan to its flown verdict: sample the flown path, make the missions, fly them.

``flown_verdict(sc, waypoints=W)`` (W: (n_uav, n_waypoints, 3), a plan's waypoints) or
``flown_verdict(sc, polylines=[V_0, ...])`` (a planner's polylines, scored as flown) returns the
:class:`~uavplan_env.flight.quadrotor.FlightResult` of :func:`~uavplan_env.flight.quadrotor.fly` on
the missions :func:`~uavplan_env.flight.mission.missions` takes from the flown path (by ``spacing``
or the feasibility-keeping simplification). What the bench's ``--fly`` and the envs'
``fly_check=True`` call.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavplan_env.cost import PathCost
from uavplan_env.errors import ArgumentError
from uavplan_env.flight.mission import missions
from uavplan_env.flight.quadrotor import FlightResult, FlightSettings, fly
from uavplan_env.scenario import Scenario
from uavplan_env.world import World

__all__ = ["flight_info", "flown_samples", "flown_verdict"]


def flown_samples(sc: Scenario, waypoints: Any = None, polylines: Any = None) -> np.ndarray:
    """(n_uav, n_samples, 3) the flown path the cost reads: the samples of ``waypoints``
    (n_uav, n_waypoints, 3) or of ``polylines`` (one (k_u, 3) array per UAV); exactly one is given."""
    if (waypoints is None) == (polylines is None):
        raise ArgumentError("flown_samples: give exactly one of waypoints and polylines")
    cost = PathCost(sc)
    if polylines is not None:
        res = cost.score_polylines([list(polylines)], return_samples=True)
    else:
        res = cost(np.asarray(waypoints, dtype=np.float64)[None], return_samples=True)
    assert res.samples is not None
    return np.asarray(res.samples[0])


def flown_verdict(
    sc: Scenario,
    waypoints: Any = None,
    polylines: Any = None,
    settings: FlightSettings | None = None,
    spacing: float | None = None,
    tolerance: float | None = None,
) -> FlightResult:
    """The flight of a plan (module docstring)."""
    S = flown_samples(sc, waypoints, polylines)
    world = World(sc)
    ms = missions(sc, S, spacing=spacing, tolerance=tolerance, world=world)
    return fly(sc, ms, S, settings, world)


def flight_info(sc: Scenario, waypoints: Any, rich: bool = False) -> dict[str, Any]:
    """The flown verdict of an episode's waypoints (n_uav, n_waypoints, 3) as info entries (what
    ``fly_check=True`` adds at episode end): ``flight_feasible`` (bool), ``flight_time`` (s of the
    first violation, NaN when feasible), ``flight_tracking_error_max`` (m); with ``rich`` also
    ``flight_reason`` (str). Default :class:`FlightSettings`; never part of the reward."""
    r = flown_verdict(sc, waypoints=waypoints)
    v = r.violation
    info: dict[str, Any] = {
        "flight_feasible": bool(r.feasible),
        "flight_time": float("nan") if v is None else float(v["time"]),
        "flight_tracking_error_max": float(r.tracking_error_max),
    }
    if rich:
        info["flight_reason"] = "" if v is None else str(v["reason"])
    return info
