"""Per-seed costs of one ``uavplan plan`` command over seeds and scenarios: each run is its own process,
exactly as a user types it (so a planner's OMPL seed is honoured as in the CLI), written to ``--out``
(one JSON line per finished run, at once; a rerun skips the runs already there) and summarised as a
table: the cost of every seed, the median, the feasible count and, with ``--at-most``, how many
feasible runs are at or below each scenario's value. Usage::

    .venv/bin/python scripts/plan_seeds.py --algorithm rrtstar+cmaes --scenarios paper-single,dense-threats \\
        --seeds 0-9 --out out/hybrid-seeds.jsonl --at-most paper-single=136,dense-threats=139
    .venv/bin/python scripts/plan_seeds.py --algorithm rrtstar --args "--objective cost --time-limit 10" \\
        --scenarios paper-single,dense-threats --seeds 0-9 --workers 2 --out out/rrt-cost-10s.jsonl
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import statistics
import tempfile
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from plan_process import run_plan  # scripts/plan_process.py (this script's directory is on sys.path)


def parse_seeds(text: str) -> list[int]:
    """``"0-9"`` or ``"0,3,5"`` (or both, comma-separated) -> the seeds."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        seeds.extend(range(int(lo), int(hi) + 1) if hi else [int(lo)])
    return seeds


def run_one(scenario: str, algorithm: str, seed: int, extra: list[str]) -> dict:
    """One ``uavplan plan`` process -> its line: command, cost, verdict, budget, wall seconds, load."""
    start = datetime.datetime.now(datetime.UTC)
    with tempfile.TemporaryDirectory() as tmp:
        command, proc, result = run_plan(scenario, algorithm, seed, extra, Path(tmp) / "out")
    line: dict = {
        "scenario": scenario,
        "seed": seed,
        "command": command,
        "returncode": proc.returncode,
        "date": start.strftime("%Y-%m-%d %H:%M:%S UTC"),
        "wall_seconds": round((datetime.datetime.now(datetime.UTC) - start).total_seconds(), 2),
        "load_average": [round(v, 2) for v in os.getloadavg()],
    }
    if result is None:
        line["error"] = proc.stderr.strip().splitlines()[-1:] if proc.stderr.strip() else []
        return line
    line.update(
        total_cost=result["total_cost"],
        feasible=result["feasible"],
        reason=result["reason"],
        budget=result.get("budget"),
        seconds=result.get("seconds"),
    )
    if "hybrid" in result:
        line["start"] = result["hybrid"].get("start")
        line["race"] = result["hybrid"].get("race")
    if "planner" in result:  # whether it found a path, and the corner repair's report per UAV
        line["found"] = result["planner"]["found"]
        line["planner_info"] = result["planner"]["info"]
    if "per_uav" in result:
        line["max_turn_deg"] = [u["max_turn_deg"] for u in result["per_uav"]]
        line["max_climb_deg"] = [u["max_climb_deg"] for u in result["per_uav"]]
    return line


def summary(lines: list[dict], scenarios: list[str], seeds: list[int], at_most: dict[str, float]) -> str:
    rows = [
        "| scenario | costs, seeds " + f"{seeds[0]}-{seeds[-1]}" + " | median | feasible | <= target |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name in scenarios:
        by_seed = {ln["seed"]: ln for ln in lines if ln["scenario"] == name}
        cells, costs, ok, hit = [], [], 0, 0
        for s in seeds:
            ln = by_seed.get(s)
            if ln is None or "total_cost" not in ln:
                cells.append("-" if ln is None else "failed")
                continue
            c = float(ln["total_cost"])
            costs.append(c)
            ok += bool(ln["feasible"])
            hit += bool(ln["feasible"]) and name in at_most and c <= at_most[name]
            cells.append(f"{c:.2f}" + ("" if ln["feasible"] else f" ({ln['reason']})"))
        med = f"{statistics.median(costs):.2f}" if costs else "-"
        target = f"{hit} of {len(seeds)} <= {at_most[name]:g}" if name in at_most else ""
        rows.append(f"| {name} | {', '.join(cells)} | {med} | {ok} of {len(seeds)} | {target} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algorithm", required=True, help="any uavplan plan --algorithm")
    p.add_argument("--scenarios", default="paper-single,dense-threats")
    p.add_argument("--seeds", default="0-9", help="e.g. 0-9 or 0,2,4")
    p.add_argument("--args", default="", help="further uavplan plan arguments, one string")
    p.add_argument("--workers", type=int, default=1, help="runs at once (each its own process)")
    p.add_argument("--out", required=True, type=Path, help="JSON lines, one per finished run (resumed)")
    p.add_argument("--at-most", default="", help="SCENARIO=VALUE,...: count the feasible runs at or below VALUE")
    args = p.parse_args(argv)
    scenarios = args.scenarios.split(",")
    seeds = parse_seeds(args.seeds)
    at_most = {k: float(v) for k, _, v in (kv.partition("=") for kv in args.at_most.split(",") if kv)}
    extra = shlex.split(args.args)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    done = [json.loads(t) for t in args.out.read_text().splitlines() if t.strip()] if args.out.exists() else []
    have = {(ln["scenario"], ln["seed"]) for ln in done if "total_cost" in ln}
    todo = [(name, s) for name in scenarios for s in seeds if (name, s) not in have]
    with args.out.open("a") as fh, ThreadPoolExecutor(max(1, args.workers)) as pool:
        jobs = [pool.submit(run_one, name, args.algorithm, s, extra) for name, s in todo]
        for job in as_completed(jobs):
            line = job.result()
            fh.write(json.dumps(line) + "\n")
            fh.flush()
            done.append(line)
            cost = f"{line['total_cost']:.3f} feasible={line['feasible']}" if "total_cost" in line else "failed"
            print(f"{line['scenario']} seed {line['seed']}: {cost} ({line['wall_seconds']} s)", flush=True)
    print(summary(done, scenarios, seeds, at_most))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
