"""Records: the best-known cost of each built-in scenario (docs/data/best-known/<scenario>.json,
written by scripts/best_known.py), for gaps ``f - f_best`` in the bench tables.

A record holds ``total_cost`` (the best feasible cost any agent of the suite found), its
``terms``, the path (``scored_as`` "polyline": a planner's polyline in ``polyline``, re-scored
with ``PathCost.score_polylines``; "waypoints": the waypoints of a spline path in ``waypoints``,
re-scored with ``PathCost``), ``command`` (the ``uavplan plan`` line that finds it), ``date``,
``rescore`` (how it was verified) and more (scripts/best_known.py). Records written before the
table (a planner's polyline, its settings and ``command``, no ``scored_as``) are read as
polylines. A scenario without a record has none: :func:`best_known` returns None and the tables
leave the gap out. docs/data/best-known/README.md is the table of all records (:func:`write_table`).
The wheel ships the records too (``<prefix>/share/uavplan/best-known``), so an installed package finds them.
"""

from __future__ import annotations

import json
import site
import sys
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["BEST_KNOWN_DIR", "best_known", "installed_dirs", "load_entry", "records", "rescore", "write_table"]

#: where the records are written and read in a source tree (the repository's docs/data/best-known)
SOURCE_DIR = Path(__file__).resolve().parents[2] / "docs" / "data" / "best-known"


def installed_dirs() -> list[Path]:
    """Where an installed package keeps the records: pyproject.toml's ``data-files`` put them in
    ``share/uavplan/best-known`` under the install prefix (a venv, the system, or ``--user``)."""
    return [Path(base) / "share" / "uavplan" / "best-known" for base in (sys.prefix, site.getuserbase())]


def _entries_dir() -> Path:
    return next((d for d in [SOURCE_DIR, *installed_dirs()] if d.is_dir()), SOURCE_DIR)


#: where the records live: the source tree's docs/data/best-known, else the installed copy
BEST_KNOWN_DIR = _entries_dir()


def load_entry(scenario: str) -> dict[str, Any] | None:
    """The stored record of a built-in scenario name, or None when there is none."""
    path = BEST_KNOWN_DIR / f"{scenario}.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def best_known(scenario: str) -> float | None:
    """The best-known total cost of a built-in scenario name, or None."""
    entry = load_entry(scenario)
    return None if entry is None else float(entry["total_cost"])


def records() -> list[dict[str, Any]]:
    """Every stored record, by scenario name."""
    return [json.loads(p.read_text()) for p in sorted(BEST_KNOWN_DIR.glob("*.json"))]


def rescore(entry: dict[str, Any]) -> Any:
    """The :class:`uavplan_env.CostResult` of a record's path, scored as it says (``scored_as``)."""
    import uavplan_env as ue

    cost = ue.PathCost(entry["scenario"])
    if entry.get("scored_as", "polyline") == "polyline":
        return cost.score_polylines([np.asarray(V, dtype=float) for V in entry["polyline"]])
    return cost(np.asarray(entry["waypoints"], dtype=float)[None])


def write_table(path: Path | None = None) -> Path:
    """Write the table of records (markdown) to ``path`` (default docs/data/best-known/README.md)."""
    path = BEST_KNOWN_DIR / "README.md" if path is None else path
    rows = []
    for e in records():
        agent = e.get("agent", e.get("planner", ""))
        if "agent" not in e and e.get("objective"):
            agent = f"{agent} (objective {e['objective']}, {e.get('time_limit', '?')} s)"
        how = e.get("rescore", {}).get("by", "PathCost.score_polylines")
        rows.append(
            f"| {e['scenario']} | {float(e['total_cost']):.3f} | {agent} | `{e.get('command', '')}` | "
            f"{e.get('date', '')} | {how} |"
        )
    text = (
        "# Best-known costs: the records\n\n"
        "Written by `scripts/best_known.py` (do not edit by hand): per built-in scenario, the best feasible\n"
        "cost any agent of the suite found, the command that finds it, when, and how the stored path was\n"
        "re-scored (tests/test_planners.py re-scores every record). The bench tables report each run's gap\n"
        "to these values; a scenario without a row has no record yet.\n\n"
        "| scenario | cost | agent | command | date | re-score |\n| --- | --- | --- | --- | --- | --- |\n"
        + "\n".join(rows)
        + "\n"
    )
    path.write_text(text)
    return path
