"""The planning world as data: :class:`Scenario` (map, terrain, threats, UAVs, path and cost
settings), its TOML form and the built-in scenarios (``builtin/*.toml``).

* :mod:`.spec` -- the frozen, validated ``Scenario``; ``load_scenario``/``save_scenario``/``list_scenarios``.
* :mod:`.fields` -- the TOML schema (written once), size limits and the checks that name each field.
* :mod:`.terrain` -- the ground height of a scenario (analytic or a height grid), on arrays.

Imports nothing outside this package but :mod:`uavplan_env.errors`.
"""

from __future__ import annotations

from uavplan_env.scenario.spec import (
    DEFAULTS,
    HeightGrid,
    Scenario,
    ScenarioError,
    list_scenarios,
    load_scenario,
    save_scenario,
)
from uavplan_env.scenario.terrain import (
    Terrain,
    baseline_height,
    bilinear,
    ground_height,
    peaks_height,
)

__all__ = [
    "DEFAULTS",
    "HeightGrid",
    "Scenario",
    "ScenarioError",
    "Terrain",
    "baseline_height",
    "bilinear",
    "ground_height",
    "list_scenarios",
    "load_scenario",
    "peaks_height",
    "save_scenario",
]
