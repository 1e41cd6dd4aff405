"""Flying a plan: missions an autopilot loads, and a quadrotor model (RotorPy) that flies them.

``missions(sc, samples)`` (:mod:`uavplan_env.flight.mission`) turns a fleet's flown path into
checked waypoint lists; ``fly(sc, missions, samples)`` (:mod:`uavplan_env.flight.quadrotor`) flies
them with RotorPy (the optional ``fly`` extra, imported only when flying) and checks the flown states
against the scenario's ``World``; ``flown_verdict`` (:mod:`uavplan_env.flight.verdict`) does both
for a fleet of waypoints or polylines in one call.
"""

from uavplan_env.flight import mission, quadrotor, verdict
from uavplan_env.flight.mission import *  # noqa: F403
from uavplan_env.flight.quadrotor import *  # noqa: F403
from uavplan_env.flight.verdict import *  # noqa: F403

__all__ = [*mission.__all__, *quadrotor.__all__, *verdict.__all__]
