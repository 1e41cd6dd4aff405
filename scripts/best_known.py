"""Records: the best feasible cost any agent of the suite finds on each built-in scenario, with the
command that finds it, its date and a verifying re-score (docs/data/best-known/<scenario>.json and
the table docs/data/best-known/README.md).

Every candidate is one ``uavplan plan`` command (an optimizer, a classical planner or a hybrid
PLANNER+OPTIMIZER), run as its own process exactly as a user would type it (so a planner's OMPL
seed is honoured as in the CLI). Its ``result.json`` is re-scored here (a planner's polyline with
``PathCost.score_polylines``, any other path's waypoints with ``PathCost``); the lowest feasible
re-score per scenario replaces the stored record only when it is lower (``--force`` replaces it
anyway). A record holds ``total_cost`` (the re-score), ``terms``, ``agent``, ``seed``,
``command`` (the ``uavplan plan`` line that finds it), ``scored_as`` ("polyline" | "waypoints")
with the path itself (``polyline`` or ``waypoints``), ``rescore`` (how it was verified, and the
cost ``result.json`` reported), ``date``, ``load_average`` and ``made_by`` (this script's command
line). ``uavplan bench single|multi|versus`` tables report each run's gap to the record
(:func:`baselines.planners.best_known.best_known`). Usage::

    .venv/bin/python scripts/best_known.py --scenarios paper-single,dense-threats \\
        --agents rrtstar+cmaes,bitstar+cmaes --seeds 0,1,2 --args "--time-limit 1 --max-evals 9000"
    .venv/bin/python scripts/best_known.py --table      # only rewrite README.md from the records
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from plan_process import run_plan  # noqa: E402  (scripts/plan_process.py: this script's directory is on sys.path)

from baselines.planners.best_known import BEST_KNOWN_DIR, load_entry, rescore, write_table  # noqa: E402


def run_candidate(scenario: str, agent: str, seed: int, extra: list[str], out: Path) -> tuple[str, dict | None]:
    """Run one ``uavplan plan`` command; -> (the command as a user types it, its result.json or None)."""
    command, proc, result = run_plan(scenario, agent, seed, extra, out)
    if proc.returncode != 0:
        print(f"  failed ({proc.returncode}): {proc.stderr.strip().splitlines()[-1:]}", flush=True)
        return command, None
    return command, result


def record_from(result: dict, command: str, agent: str, seed: int) -> dict:
    """A record of one ``result.json`` (the path it scored, re-scored here)."""
    planner_only = "polyline" in result and "hybrid" not in result
    entry = {
        "scenario": result["scenario"],
        "agent": agent,
        "seed": seed,
        "command": command,
        "scored_as": "polyline" if planner_only else "waypoints",
        ("polyline" if planner_only else "waypoints"): result["polyline"] if planner_only else result["waypoints"],
    }
    res = rescore(entry)
    import uavplan_env as ue

    entry.update(
        {
            "total_cost": float(res.total[0]),
            "feasible": bool(res.feasible[0]),
            "terms": {k: float(res.terms[k][0]) for k in ue.TERMS},
            "rescore": {
                "by": "PathCost.score_polylines" if planner_only else "PathCost (the waypoint spline)",
                "reported_total_cost": result["total_cost"],
            },
        }
    )
    return entry


def main(argv: list[str] | None = None) -> int:
    import uavplan_env as ue

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default=",".join(ue.list_scenarios()))
    p.add_argument("--agents", default="rrtstar+cmaes,bitstar+cmaes")
    p.add_argument("--seeds", default="0")
    p.add_argument("--args", default="", help="further uavplan plan arguments, one string (e.g. '--time-limit 2')")
    p.add_argument("--force", action="store_true", help="replace a record even by a higher cost")
    p.add_argument("--table", action="store_true", help="only rewrite README.md from the stored records")
    args = p.parse_args(argv)
    made_by = " ".join([".venv/bin/python scripts/best_known.py"] + [shlex.quote(a) for a in (argv or sys.argv[1:])])
    BEST_KNOWN_DIR.mkdir(parents=True, exist_ok=True)
    if not args.table:
        extra = shlex.split(args.args)
        for name in args.scenarios.split(","):
            best = None
            for agent in args.agents.split(","):
                for seed in (int(s) for s in args.seeds.split(",")):
                    with tempfile.TemporaryDirectory() as tmp:
                        command, result = run_candidate(name, agent, seed, extra, Path(tmp) / "out")
                    if result is None:
                        continue
                    entry = record_from(result, command, agent, seed)
                    print(f"{name}: {command}: {entry['total_cost']:.3f} feasible={entry['feasible']}", flush=True)
                    if entry["feasible"] and np.isfinite(entry["total_cost"]):
                        if best is None or entry["total_cost"] < best["total_cost"]:
                            best = entry
            if best is None:
                print(f"{name}: no feasible run; nothing written")
                continue
            old = load_entry(name)
            if old is not None and old["total_cost"] <= best["total_cost"] and not args.force:
                print(f"{name}: kept the stored {old['total_cost']:.3f} (this run's best {best['total_cost']:.3f})")
                continue
            best["date"] = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
            best["load_average"] = [round(v, 2) for v in os.getloadavg()]
            best["made_by"] = made_by
            (BEST_KNOWN_DIR / f"{name}.json").write_text(json.dumps(best, indent=1) + "\n")
            print(f"{name}: wrote the record {best['total_cost']:.3f} ({best['command']})")
    write_table()
    print(f"wrote {BEST_KNOWN_DIR / 'README.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
