"""3-D pictures of the best paths of a planning sweep, drawn by :mod:`uavplan_env.render`."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from uavplan_env.cost.problem import DEFAULT_ENCODING

__all__ = ["render_best_paths"]


def render_best_paths(
    out: Path, task: str, slug: str, runs: dict[str, list[dict[str, str]]], encoding: str = DEFAULT_ENCODING
) -> list[str]:
    """Write ``paths_<slug>_<algorithm>.png`` (3-D view) of each algorithm's best run (lowest cost).

    The run's best decision vector is decoded to waypoints ``(n_uav, n_waypoints, 3)`` and drawn
    B-spline-smoothed over the scenario's terrain and threats. Returns the file names written.
    """
    from baselines.bench.store import load_run
    from baselines.bench.tasks import scenario_task
    from uavplan_env.render import save_png

    names = []
    for alg, rows in runs.items():
        best = min(rows, key=lambda r: float(r["best"]))
        run = load_run(out, best["key"])
        if "x" not in run:
            continue
        problem = scenario_task(task, encoding)
        waypoints = problem.decode(np.asarray(run["x"], dtype=float))[0]
        verdict = "feasible" if best.get("feasible") in ("1", "True") else f"infeasible: {best.get('reason', '')}"
        name = f"paths_{slug}_{re.sub(r'[^A-Za-z0-9_.+-]+', '_', alg)}.png"
        save_png(
            problem.scenario,
            out / name,
            waypoints,
            size=(640, 480),
            title=f"{task} - {alg}: best of {len(rows)} runs, cost {float(best['best']):.1f} ({verdict})",
        )
        names.append(name)
    return names
