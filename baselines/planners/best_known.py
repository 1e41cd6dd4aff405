"""Best-known costs of the built-in scenarios (docs/data/best-known/<scenario>.json, written by
scripts/best_known.py with the command that produced each), for gaps ``f - f_best`` in tables.
The wheel ships them too (``<prefix>/share/uavplan/best-known``), so an installed package finds them.

Each file holds ``total_cost`` (the scenario's total cost of the best feasible path any planner
found at a large budget), its ``terms``, the ``polyline`` (per UAV, its vertices: re-score it with
``PathCost.score_polylines``), the planner, objective, seed, budget, ``command``, date and load.
"""

from __future__ import annotations

import json
import site
import sys
from pathlib import Path
from typing import Any

__all__ = ["BEST_KNOWN_DIR", "best_known", "installed_dirs", "load_entry"]

#: where the entries are written and read in a source tree (the repository's docs/data/best-known)
SOURCE_DIR = Path(__file__).resolve().parents[2] / "docs" / "data" / "best-known"


def installed_dirs() -> list[Path]:
    """Where an installed package keeps the entries: pyproject.toml's ``data-files`` put them in
    ``share/uavplan/best-known`` under the install prefix (a venv, the system, or ``--user``)."""
    return [Path(base) / "share" / "uavplan" / "best-known" for base in (sys.prefix, site.getuserbase())]


def _entries_dir() -> Path:
    return next((d for d in [SOURCE_DIR, *installed_dirs()] if d.is_dir()), SOURCE_DIR)


#: where the best-known entries live: the source tree's docs/data/best-known, else the installed copy
BEST_KNOWN_DIR = _entries_dir()


def load_entry(scenario: str) -> dict[str, Any] | None:
    """The stored entry of a built-in scenario name, or None when there is none."""
    path = BEST_KNOWN_DIR / f"{scenario}.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def best_known(scenario: str) -> float | None:
    """The best-known total cost of a built-in scenario name, or None."""
    entry = load_entry(scenario)
    return None if entry is None else float(entry["total_cost"])
