"""Write the city built-ins (``city-single``, ``city-fleet``) from the procedural city generator.

The street grid, the buildings and the threats are ``random_scenario(SEED, "medium", kind="city")``
(:mod:`uavplan_env.world.procedural`); the starts and goals are our own: low across the city, and the
map's ceiling is lowered to 50 so that the downtown towers (up to 60) reach it: the way across is
between the buildings, along the streets, not over the roofs. The
ground is the city's gentle plane (``CITY_GROUND``), stored beside the TOML as ``<name>.grid.npy``.
Run from the repository root:

    .venv/bin/python scripts/city_builtin.py      # rewrites uavplan_env/scenario/builtin/city-*.toml
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uavplan_env.scenario import save_scenario
from uavplan_env.world.procedural import random_scenario

SEED = 7
OUT = Path(__file__).resolve().parent.parent / "uavplan_env" / "scenario" / "builtin"
FLEETS = {
    "city-single": (
        "A city of the procedural 'city' kind: one UAV across a street grid of 4 to 6 blocks a side, "
        "low, from the south-west corner to the north-east one, past a radar and two no-fly zones",
        [[4.0, 6.0, 10.0]],
        [[96.0, 94.0, 14.0]],
    ),
    "city-fleet": (
        "The city-single world with four UAVs crossing the city low, two west-east and two south-north",
        [[4.0, 30.0, 10.0], [4.0, 70.0, 12.0], [30.0, 4.0, 10.0], [70.0, 4.0, 12.0]],
        [[96.0, 70.0, 12.0], [96.0, 30.0, 10.0], [70.0, 96.0, 12.0], [30.0, 96.0, 10.0]],
    ),
}


def main() -> None:
    city = random_scenario(SEED, "medium", kind="city")
    # rounded for a readable file: footprints and heights to 0.01, threats to 0.1
    city = city.replace(
        buildings=[
            {**t, "footprint": np.round(t["footprint"], 2).tolist(), "height": round(t["height"], 2)}
            for t in city.buildings.to_tables()
        ],
        radars=np.round(city.radars, 1),
        nofly=np.round(city.nofly, 1),
        # a ceiling at 50: the downtown towers (up to 60) reach it, so the way is between the buildings
        z_range=(0.0, 50.0),
    )
    for name, (text, starts, goals) in FLEETS.items():
        sc = city.replace(name=name, description=text, starts=np.array(starts), goals=np.array(goals))
        path = save_scenario(sc, OUT / f"{name}.toml")
        print(f"wrote {path}: {len(sc.buildings)} buildings, {sc.n_uav} UAV(s)")


if __name__ == "__main__":
    main()
