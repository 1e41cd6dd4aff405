"""The world of a scenario as geometry: compiled arrays, path shape and validity rules.

* :mod:`.compiled` -- ``compile_scenario``: the immutable array struct both cost backends read.
* :mod:`.spline` -- clamped cubic B-spline smoothing of waypoint paths.
* :mod:`.queries` -- ``World``: batched validity queries, and the rule functions the cost uses.
* :mod:`.procedural` -- ``random_scenario``: seeded procedural worlds.

Built on :mod:`uavplan_env.scenario`; knows nothing of costs or envs.
"""

from __future__ import annotations

from uavplan_env.world import queries
from uavplan_env.world.queries import *  # noqa: F403  (the public names: queries.__all__)

__all__ = list(queries.__all__)
