"""Fly the stored sweeps' best paths with RotorPy's quadrotor: the table "flown by a quadrotor" of docs/results.md.

    python scripts/flight_table.py --runs 1 --out docs/data/flight        # -> flights.csv, flights.md

For each stored ``bench single|multi`` sweep of docs/data (``--sweeps``; default the five of the
built-ins: single = paper-single, single-dense = dense-threats, multi = paper-three,
multi-crossing = crossing-fleet, single-jacksboro = jacksboro-single) and each algorithm
(``--algorithms``, default all of the sweep's), the ``--runs`` lowest-cost runs' best vectors
are decoded in the sweep's encoding and flown by :func:`uavplan_env.flight.flown_verdict` with the
default settings (missions by the feasibility-keeping simplification, 1 m per unit and 5 m/s on
the unitless maps, jacksboro-single's 20 m/s slowed to RotorPy's 15, 50 Hz).
Each flight is appended to ``OUT/flights.csv`` as it finishes; a rerun skips the flights already
there (so an interrupted run resumes). ``OUT/flights.md`` is rendered from the CSV: per scenario
and algorithm, the share of flown paths feasible as planned and as flown, the tracking errors and
the first violations. ``--workers`` processes fly in parallel.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = ("single", "single-dense", "multi", "multi-crossing", "single-jacksboro")
COLUMNS = [
    "sweep",
    "scenario",
    "algorithm",
    "run",
    "key",
    "planned_cost",
    "planned_feasible",
    "planned_reason",
    "mission_free",
    "flight_feasible",
    "flight_reason",
    "flight_time_s",
    "tracking_max_m",
    "tracking_mean_m",
    "max_speed_m_s",
]


def jobs(sweeps: list[str], runs: int, algorithms: list[str] | None = None) -> list[dict]:
    from baselines.bench.store import read_results

    out = []
    for sweep in sweeps:
        d = ROOT / "docs" / "data" / sweep
        meta = json.loads((d / "bench.json").read_text())
        encoding = meta["fingerprint"].get("encoding", "corridor")
        rows = read_results(d)
        for alg in meta["fingerprint"]["algorithms"]:
            if algorithms is not None and alg not in algorithms:
                continue
            rs = sorted((r for r in rows if r["algorithm"] == alg), key=lambda r: float(r["best"]))[:runs]
            for r in rs:
                out.append({"sweep": sweep, "dir": str(d), "encoding": encoding, "row": r})
    return out


def fly_one(job: dict) -> dict:
    import uavplan_env as ue
    from baselines.bench.store import load_run
    from uavplan_env.flight import flown_verdict

    r = job["row"]
    sc = ue.load_scenario(r["task"])
    problem = ue.PlanningProblem(sc, encoding=job["encoding"])
    x = load_run(job["dir"], r["key"])["x"]
    W = problem.decode(np.asarray(x, dtype=float)[None])[0]
    planned = problem.cost(W[None])
    f = flown_verdict(sc, waypoints=W)
    v = f.violation
    return {
        "sweep": job["sweep"],
        "scenario": r["task"],
        "algorithm": r["algorithm"],
        "run": r["run"],
        "key": r["key"],
        "planned_cost": float(planned.total[0]),
        "planned_feasible": int(bool(planned.feasible[0])),
        "planned_reason": str(planned.reason[0]),
        "mission_free": int(all(m.free for m in f.missions)),
        "flight_feasible": int(f.feasible),
        "flight_reason": "" if v is None else str(v["reason"]),
        "flight_time_s": "" if v is None else f"{float(v['time']):.2f}",
        "tracking_max_m": f"{f.tracking_error_max:.3f}",
        "tracking_mean_m": f"{f.tracking_error_mean:.3f}",
        "max_speed_m_s": f"{max(float(u.speed.max()) for u in f.uavs):.2f}",
    }


def render(out: Path) -> str:
    rows = list(csv.DictReader((out / "flights.csv").open()))

    def order(r: dict) -> tuple[int, int]:  # the sweeps' order, then each sweep's algorithm order
        meta = json.loads((ROOT / "docs" / "data" / r["sweep"] / "bench.json").read_text())
        return SWEEPS.index(r["sweep"]) if r["sweep"] in SWEEPS else len(SWEEPS), meta["fingerprint"][
            "algorithms"
        ].index(r["algorithm"])

    groups: dict[tuple[str, str], list[dict]] = {}
    for r in sorted(rows, key=order):
        groups.setdefault((r["scenario"], r["algorithm"]), []).append(r)
    lines = [
        "| scenario | algorithm | paths flown | feasible planned | feasible flown | tracking max (m) | "
        "tracking mean (m) | first violations (time s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (scen, alg), rs in groups.items():
        planned = np.mean([int(r["planned_feasible"]) for r in rs])
        flown = np.mean([int(r["flight_feasible"]) for r in rs])
        why = ", ".join(f"{r['flight_reason']} ({r['flight_time_s']})" for r in rs if r["flight_reason"]) or "-"
        lines.append(
            f"| {scen} | {alg} | {len(rs)} | {100 * planned:.0f}% | {100 * flown:.0f}% | "
            f"{max(float(r['tracking_max_m']) for r in rs):.2f} | "
            f"{np.mean([float(r['tracking_mean_m']) for r in rs]):.2f} | {why} |"
        )
    text = "\n".join(lines) + "\n"
    (out / "flights.md").write_text(text)
    return text


def main() -> int:
    if sys.argv[1:] == ["--render"]:  # the table of what OUT already holds
        print(render(Path("docs/data/flight")))
        return 0
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sweeps", default=",".join(SWEEPS), help="comma list of docs/data sweeps")
    p.add_argument("--algorithms", default=None, help="comma list of algorithms to fly (default every one)")
    p.add_argument("--runs", type=int, default=1, help="lowest-cost runs per algorithm to fly (default 1)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", default="docs/data/flight")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "flights.csv"
    done = set()
    if path.exists():
        done = {r["key"] for r in csv.DictReader(path.open())}
    else:
        path.write_text(",".join(COLUMNS) + "\n")
    only = None if a.algorithms is None else a.algorithms.split(",")
    todo = [j for j in jobs(a.sweeps.split(","), a.runs, only) if j["row"]["key"] not in done]
    print(f"{len(todo)} flights to fly ({len(done)} done)", file=sys.stderr)
    with ProcessPoolExecutor(a.workers) as pool:
        futures = [pool.submit(fly_one, j) for j in todo]
        for fut in as_completed(futures):
            row = fut.result()
            with path.open("a", newline="") as fh:
                csv.DictWriter(fh, COLUMNS).writerow(row)
            print(
                f"{row['scenario']} {row['algorithm']}: flown {'feasible' if row['flight_feasible'] else row['flight_reason']}",
                file=sys.stderr,
                flush=True,
            )
    print(render(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
