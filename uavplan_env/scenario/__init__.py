"""The planning world as data: :class:`Scenario` (map, terrain, threats, UAVs, path and cost
settings), its TOML form and the built-in scenarios (``builtin/*.toml``).

* :mod:`.spec` -- the frozen, validated ``Scenario``; ``load_scenario``/``save_scenario``/``list_scenarios``.
* :mod:`.fields` -- the TOML schema (written once), size limits and the checks that name each field.
* :mod:`.terrain` -- the ground height of a scenario (analytic or a height grid), on arrays.
* :mod:`.geo` -- units and georeference (``Georef``, ``to_lonlat``/``from_lonlat``; pyproj lazily).

Imports nothing outside this package but :mod:`uavplan_env.errors`.
"""

from __future__ import annotations

from uavplan_env.scenario import geo, spec, terrain  # noqa: F401  (geo: reachable as scenario.geo)
from uavplan_env.scenario.geo import from_lonlat, scenario_frame, to_lonlat  # noqa: F401  (public, in __all__)
from uavplan_env.scenario.spec import *  # noqa: F403  (the public names: spec.__all__)
from uavplan_env.scenario.terrain import *  # noqa: F403  (the public names: terrain.__all__)

__all__ = sorted({*spec.__all__, *terrain.__all__, "from_lonlat", "scenario_frame", "to_lonlat"})
