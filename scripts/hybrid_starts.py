"""Which start a hybrid's refinement should take: the planner's path, the straight segment, or a race of
both (:func:`baselines.planners.hybrid.race`) at several probe shares (one for both starts, or
PLANNER/STRAIGHT: the default ``0.15/0.25`` is ``hybrid.PROBE_SHARES``), on the same planner paths and
seeds. Per scenario, ``--runs`` ``rrtstar`` plans (``--time-limit`` s, objective length, one process:
OMPL honours only the first seed, so the paths are samples, docs/planners.md), then ``cmaes`` from
each start for ``--max-evals`` evaluations (population 30, sigma0 0.05, no restarts: the hybrid's
defaults). One JSON line per (scenario, run) to ``--out`` at once; the table of final costs at the end::

    .venv/bin/python scripts/hybrid_starts.py --out out/hybrid-starts.jsonl \\
        --at-most paper-single=136,dense-threats=139
    .venv/bin/python scripts/hybrid_starts.py --runs 20 --time-limit 0.3 --out out/hybrid-starts-0.3s.jsonl \\
        --at-most paper-single=136,dense-threats=139   # rougher planner paths, as under load
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> int:
    import uavplan_env as ue
    from baselines import planners
    from baselines.planners import hybrid

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default="paper-single,dense-threats")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--time-limit", type=float, default=1.0)
    p.add_argument("--max-evals", type=int, default=9000)
    p.add_argument(
        "--shares",
        default="0.3333,0.2,0.15/0.25",
        help="probe shares of the races, comma-separated: one for both starts, or PLANNER/STRAIGHT",
    )
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--at-most", default="", help="SCENARIO=VALUE,...: count the runs at or below VALUE")
    args = p.parse_args(argv)
    at_most = {k: float(v) for k, _, v in (kv.partition("=") for kv in args.at_most.split(",") if kv)}
    shares = [tuple(float(x) for x in v.split("/")) for v in args.shares.split(",")]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    lines = []
    params = hybrid.refine_params("cmaes")
    with args.out.open("w") as fh:
        for name in args.scenarios.split(","):
            prob = ue.PlanningProblem(name)
            for k in range(args.runs):
                planned = planners.plan("rrtstar", prob.scenario, time_limit=args.time_limit, seed=k)
                a, b = hybrid.plan_start(prob, planned), hybrid.straight_start(prob)
                f0 = prob.objective(np.stack([a, b]))
                line = {
                    "scenario": name,
                    "run": k,
                    "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
                    "load_average": [round(v, 2) for v in os.getloadavg()],
                    "found": bool(all(planned.found)),
                    "start_cost": {"planner": float(f0[0]), "straight": float(f0[1])},
                    "final": {},
                }
                for label, S, share in [("planner", a[None], None), ("straight", b[None], None)] + [
                    ("race " + "/".join(f"{x:g}" for x in s), hybrid.hybrid_starts(prob, planned), s) for s in shares
                ]:
                    share = (share * 2 if len(share) == 1 else share) if share is not None and len(S) > 1 else None
                    r = hybrid.race(
                        prob.objective,
                        prob.lower,
                        prob.upper,
                        S,
                        "cmaes",
                        hybrid.RefineOptions(seed=k, max_evals=args.max_evals, pop_size=30, params=params),
                        probe_share=share,
                    )
                    line["final"][label] = float(r.fun)
                fh.write(json.dumps(line) + "\n")
                fh.flush()
                lines.append(line)
                print(name, k, {key: round(v, 2) for key, v in line["final"].items()}, flush=True)
    labels = list(lines[0]["final"]) if lines else []
    print("| scenario | start | final costs, runs 0-%d | median | <= target |" % (args.runs - 1))
    print("| --- | --- | --- | --- | --- |")
    for name in args.scenarios.split(","):
        for label in labels:
            v = [ln["final"][label] for ln in lines if ln["scenario"] == name]
            hit = f"{sum(x <= at_most[name] for x in v)} of {len(v)}" if name in at_most else ""
            row = ", ".join(f"{x:.2f}" for x in v)
            print(f"| {name} | {label} | {row} | {statistics.median(v):.2f} | {hit} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
