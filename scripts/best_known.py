"""Best-known cost of each built-in scenario: the best path any classical planner finds at a large
budget, stored as data with the command that produced it (docs/data/best-known/<scenario>.json).

For each scenario, every planner of ``--planners`` runs with every objective of ``--objectives``
and every seed of ``--seeds`` at ``--time-limit`` wall seconds per UAV; the feasible run of lowest
cost (scored as a polyline, ``PathCost.score_polylines``) is written with its polyline, terms,
planner, settings, seed, the command, date and load. A file is only replaced by a lower cost
(``--force`` replaces it anyway). Tables of ``uavplan bench single|multi`` report each algorithm's
gap to this value (COCO's f - f_opt; :func:`baselines.planners.best_known.best_known`). Usage::

    .venv/bin/python scripts/best_known.py [--scenarios paper-single,...] [--time-limit 20]
        [--planners rrtstar,bitstar] [--objectives cost,length] [--seeds 0]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baselines import planners  # noqa: E402
from baselines.planners.base import default_scale  # noqa: E402
from baselines.planners.best_known import BEST_KNOWN_DIR, load_entry  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    import uavplan_env as ue

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default=",".join(ue.list_scenarios()))
    p.add_argument("--planners", default="rrtstar,bitstar")
    p.add_argument("--objectives", default="cost,length")
    p.add_argument("--seeds", default="0")
    p.add_argument("--time-limit", type=float, default=20.0)
    p.add_argument("--force", action="store_true")
    args = p.parse_args(argv)
    command = " ".join([".venv/bin/python scripts/best_known.py"] + (argv if argv is not None else sys.argv[1:]))
    BEST_KNOWN_DIR.mkdir(parents=True, exist_ok=True)
    for name in args.scenarios.split(","):
        sc = ue.load_scenario(name)
        best = None
        for planner in args.planners.split(","):
            for objective in args.objectives.split(","):
                if planner == "prmstar" and objective != "length":
                    continue
                for seed in (int(s) for s in args.seeds.split(",")):
                    res = planners.plan(planner, sc, time_limit=args.time_limit, objective=objective, seed=seed)
                    total = float(res.cost.total[0])
                    print(
                        f"{name}: {planner} {objective} seed {seed}: {total:.3f} "
                        f"{'feasible' if res.feasible else res.cost.reason[0]}",
                        flush=True,
                    )
                    if res.feasible and (best is None or total < best[0]):
                        best = (total, planner, objective, seed, res)
        if best is None:
            print(f"{name}: no feasible run; nothing written")
            continue
        total, planner, objective, seed, res = best
        old = load_entry(name)
        if old is not None and old["total_cost"] <= total and not args.force:
            print(f"{name}: kept the stored {old['total_cost']:.3f} (this run's best {total:.3f})")
            continue
        entry = {
            "scenario": name,
            "total_cost": total,
            "terms": {k: float(res.cost.terms[k][0]) for k in ue.TERMS},
            "planner": planner,
            "objective": objective,
            "seed": seed,
            "time_limit": args.time_limit,
            # the planners' defaults for this scenario (1 and 0.5 unitless; a metric grid's cell and half)
            "margin": default_scale(sc)[1],
            "resolution": default_scale(sc)[0],
            "polyline": [np.asarray(V).tolist() for V in res.polylines],
            "command": command,
            "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "load_average": [round(v, 2) for v in os.getloadavg()],
        }
        (BEST_KNOWN_DIR / f"{name}.json").write_text(json.dumps(entry, indent=1) + "\n")
        print(f"{name}: wrote best-known {total:.3f} ({planner}, {objective}, seed {seed})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
