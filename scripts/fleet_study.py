"""Do the multi-agent baselines fly? Shared-policy PPO, MAPPO and IPPO on ``paper-three``.

    .venv/bin/python scripts/fleet_study.py search --out docs/data/rl-fleet      # PPO hyperparameter search
    .venv/bin/python scripts/fleet_study.py train  --out docs/data/rl-fleet      # every algorithm x seed
    .venv/bin/python scripts/fleet_study.py meta   --out docs/data/rl-fleet      # metaheuristics, same budget
    .venv/bin/python scripts/fleet_study.py report --out docs/data/rl-fleet      # table, learning curves, paths
    .venv/bin/python scripts/fleet_study.py time --steps 20000 --out docs/data/rl-fleet-batched  # MAPPO on both env forms

Every run is written to ``<out>/runs/<name>/`` as soon as it finishes and skipped when its
``run.json`` exists, so an interrupted study resumes where it stopped. The budget is counted in
**cost evaluations**: one fleet env step (every UAV places a waypoint, the fleet's potential is
scored once) is one evaluation, as in ``bench versus``; the metaheuristics get the same number of
one-shot fleet evaluations (:class:`baselines.rl.agents.MetaheuristicAgent`).

* ``ppo``: SB3 PPO, one policy shared by the UAVs through SuperSuit (``uavplan train --algo ppo
  --env uavplan/MultiUAVPath-v0``), hyperparameters from the search (``ppo-fleet-tuned.yml``);
* ``mappo`` / ``ippo``: BenchMARL (centralised / independent critics) on the batched fleet env
  ``uavplan_env.torchrl.FleetTorchEnv`` (``--marl-env batched``, the default; ``docs/data/rl-fleet-batched``)
  or through TorchRL's PettingZoo wrapper (``--marl-env pettingzoo``: the study in ``docs/data/rl-fleet``)
  (:mod:`baselines.rl.benchmarl_fleet`).

The search (``search``) is a seeded random search of :data:`SEARCH_SPACE` (``--trials`` trials of
``--search-steps`` evaluations, seed 0), scored by the median fleet cost of the last fifth of
the training episodes; the best entry is written to ``baselines/hyperparams/ppo-fleet-tuned.yml``
(``--tuned``) and the table to ``<out>/ppo_search.csv``.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from baselines.cliargs import LIMITS, bounded_int, nonnegative_int, positive_int
from uavplan_env.registration import FLEET

SCENARIO = "paper-three"
ENV_ID = FLEET.sequential
ALGOS = ("ppo", "mappo", "ippo")
METAHEURISTICS = ("sdscho", "pso", "cmaes")
#: the fewest --steps a run can have: one training batch of train_benchmarl (its frames_per_batch)
MIN_STEPS = 2_000
#: each RL run's training episodes (env steps so far, fleet cost), gzip-compressed: 50,000 rows at 500k steps
EPISODES = "episodes.csv.gz"
#: each run's final fleet path, (n_uav, n_waypoints, 3) world units: the greedy policy's or the best candidate
WAYPOINTS = "policy_waypoints.npy"
TUNED = Path(__file__).resolve().parents[1] / "baselines" / "hyperparams" / "ppo-fleet-tuned.yml"

#: the PPO search space (values drawn uniformly from each list)
SEARCH_SPACE: dict[str, list[Any]] = {  # hyperparameter -> its candidate values
    "learning_rate": [1e-4, 3e-4, 1e-3],
    "n_steps": [64, 128, 256],
    "batch_size": [96, 192, 384],
    "n_epochs": [5, 10],
    "ent_coef": [0.0, 0.001, 0.01],
    "gae_lambda": [0.9, 0.95, 1.0],
    "clip_range": [0.1, 0.2, 0.3],
    "net_arch": [[64, 64], [128, 128], [256, 256]],
}


def _write_json(path: Path, record: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=2, default=float) + "\n", encoding="utf-8")
    tmp.replace(path)  # atomic: a run.json is there only when the run is complete


def _episodes_csv(path: Path, steps: np.ndarray, costs: np.ndarray) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["env_steps", "fleet_cost"])
        w.writerows([[int(s), f"{c:.9g}"] for s, c in zip(steps, costs, strict=True)])


def _compress_episodes(run: Path) -> None:
    """``episodes.csv`` -> :data:`EPISODES` (gzip with mtime 0: the same rows give the same bytes)."""
    src = run / "episodes.csv"
    with (
        open(src, "rb") as fh,
        open(run / EPISODES, "wb") as raw,
        gzip.GzipFile(filename="episodes.csv", fileobj=raw, mode="wb", mtime=0) as gz,
    ):
        gz.write(fh.read())
    src.unlink()


def read_episodes(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(env steps or evaluations, fleet cost) columns of an episodes / best-so-far CSV (``.gz`` or plain)."""
    opener = gzip.open if Path(path).suffix == ".gz" else open
    with opener(path, "rb") as fh:
        rows = list(csv.DictReader(io.TextIOWrapper(fh, encoding="utf-8")))
    return np.array([int(r["env_steps"]) for r in rows]), np.array([float(r["fleet_cost"]) for r in rows])


def run_ppo(
    out: Path, steps: int, seed: int, hyperparams: dict[str, Any] | None = None, hyperparams_file: Path | None = None
) -> dict[str, Any]:
    """Shared-policy PPO for ``steps`` fleet steps; episodes.csv (env steps = fleet steps) + run.json."""
    from baselines.rl.evaluate import evaluate_folder
    from baselines.rl.train import read_monitor, train

    hp = dict(hyperparams or {})
    file = hyperparams_file if hyperparams_file is not None else None
    from baselines.rl import zoo

    entry = zoo.load_hyperparams("ppo", ENV_ID, hp, path=file)
    n_uav = 3
    res = train(
        "ppo",
        ENV_ID,
        timesteps=steps * n_uav,
        seed=seed,
        out=out,
        hyperparams=hp,
        progress=False,
        env_kwargs={"scenario": SCENARIO},
        hyperparams_file=file,
        log_formats=("csv",),
    )
    fleet_steps, returns = read_monitor(out / "monitor")  # FleetMonitor: one row per fleet episode
    _episodes_csv(out / "episodes.csv", fleet_steps, -returns)
    ep = evaluate_folder(out, episodes=1, seed=seed)[0][0]
    np.save(out / WAYPOINTS, np.asarray(ep.waypoints, dtype=float))
    record = {
        "algo": "ppo",
        "env_id": ENV_ID,
        "scenario": SCENARIO,
        "seed": seed,
        "evaluations": int(fleet_steps[-1]),
        "seconds": round(res.seconds, 1),
        "hyperparams": res.hyperparams,
        "policy_cost": ep.cost,
        "policy_feasible": ep.feasible,
        "policy_reason": ep.reason,
        "policy_return": ep.return_,
        "gap": ep.gap,
        "entry": {k: v for k, v in entry.items() if k != "policy_kwargs"},
    }
    return record


def run_marl(algo: str, out: Path, steps: int, seed: int, batched: bool = True) -> dict[str, Any]:
    """MAPPO / IPPO for ``steps`` fleet steps on the batched env (or, ``batched=False``, the PettingZoo wrapper)."""
    from baselines.rl.benchmarl_fleet import train_benchmarl

    rec = train_benchmarl(
        algo, ENV_ID, frames=steps, seed=seed, out=out, env_kwargs={"scenario": SCENARIO}, batched=batched
    )
    rec["evaluations"] = rec["frames"]
    rec["scenario"] = SCENARIO
    return rec


def _tail_score(path: Path) -> float:
    _, costs = read_episodes(path)
    k = max(1, len(costs) // 5)
    return float(np.median(costs[-k:]))


def search(args) -> None:
    """Random search of SEARCH_SPACE for shared-policy PPO; writes the table and the tuned file."""
    rng = np.random.default_rng(0)
    out = Path(args.out)
    rows = []
    for t in range(args.trials):
        hp = {k: v[int(rng.integers(len(v)))] for k, v in SEARCH_SPACE.items()}
        net = hp.pop("net_arch")
        hp["policy_kwargs"] = {"net_arch": net}
        run = out / "search" / f"trial{t:02d}"
        if not (run / "run.json").exists():
            rec = run_ppo(run, args.search_steps, 0, hp)
            _compress_episodes(run)
            _write_json(run / "run.json", rec)
        rec = json.loads((run / "run.json").read_text())
        score = _tail_score(run / EPISODES)
        rows.append(
            {
                "trial": t,
                **{k: v for k, v in hp.items() if k != "policy_kwargs"},
                "net_arch": str(net),
                "tail_median_cost": round(score, 3),
                "policy_cost": round(rec["policy_cost"], 3),
                "policy_feasible": rec["policy_feasible"],
            }
        )
        print(f"trial {t}: {rows[-1]}", flush=True)
    with open(out / "ppo_search.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    best = min(rows, key=lambda r: r["tail_median_cost"])
    from baselines.rl import zoo

    entry = zoo.load_hyperparams("ppo", ENV_ID)
    for k in SEARCH_SPACE:
        if k != "net_arch":
            entry[k] = best[k]
    entry["policy_kwargs"] = {"net_arch": yaml.safe_load(best["net_arch"])}
    header = (
        f"# Shared-policy PPO on {ENV_ID} ({SCENARIO}), tuned by `.venv/bin/python scripts/fleet_study.py search "
        f"--trials {args.trials} --search-steps {args.search_steps}`\n# (random search, seed 0; best of "
        f"{args.trials} trials by the median fleet cost of the last fifth of the training episodes: trial "
        f"{best['trial']}, see docs/data/rl-fleet/ppo_search.csv). Ours: a PettingZoo id, not for rl-zoo3.\n"
    )
    Path(args.tuned).write_text(header + yaml.safe_dump({ENV_ID: entry}, sort_keys=False), encoding="utf-8")
    print(f"best trial {best['trial']} -> {args.tuned}")


def train_all(args) -> None:
    out = Path(args.out)
    for seed in range(args.seed_from, args.seeds):
        for algo in args.algos.split(","):
            run = out / "runs" / f"{algo}-s{seed}"
            if (run / "run.json").exists():
                continue
            print(f"training {algo} seed {seed} ({args.steps} evaluations)", flush=True)
            if algo == "ppo":
                rec = run_ppo(run, args.steps, seed, hyperparams_file=Path(args.tuned))
            else:
                rec = run_marl(algo, run, args.steps, seed, batched=args.marl_env == "batched")
            _compress_episodes(run)
            _write_json(run / "run.json", rec)
            print(f"  -> cost {rec['policy_cost']:.1f} feasible {rec['policy_feasible']}", flush=True)


def timing(args) -> None:
    """MAPPO wall time on both env forms in one process, interleaved (``--rounds`` x each form, seed 0).

    Same protocol as ``train`` (``train_benchmarl``'s defaults, ``--steps`` evaluations); writes
    ``<out>/timing.json``: per form the seconds of each round, their minimum, and the ratio of the
    minima (PettingZoo wrapper / batched), with ``os.getloadavg()`` before each round.
    """
    import os
    import shutil
    import tempfile

    from baselines.rl.benchmarl_fleet import train_benchmarl

    rows: dict[str, list[dict[str, Any]]] = {"pettingzoo": [], "batched": []}
    scratch = Path(tempfile.mkdtemp(prefix="uavplan-timing-"))
    try:
        for r in range(args.rounds):
            for form in rows:
                load = os.getloadavg()[0]
                rec = train_benchmarl(
                    "mappo",
                    ENV_ID,
                    frames=args.steps,
                    seed=0,
                    out=scratch / f"{form}-{r}",
                    env_kwargs={"scenario": SCENARIO},
                    batched=form == "batched",
                )
                rows[form].append({"seconds": rec["seconds"], "load_before": round(load, 2)})
                print(f"round {r} {form}: {rec['seconds']} s (load {load:.2f})", flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    best = {form: min(x["seconds"] for x in v) for form, v in rows.items()}
    record = {
        "algo": "mappo",
        "scenario": SCENARIO,
        "evaluations": args.steps,
        "rounds": rows,
        "best_seconds": best,
        "pettingzoo_over_batched": round(best["pettingzoo"] / best["batched"], 2),
    }
    _write_json(Path(args.out) / "timing.json", record)
    print(json.dumps(record["best_seconds"]), "ratio", record["pettingzoo_over_batched"])


def meta(args) -> None:
    from baselines.rl.agents import MetaheuristicAgent, play

    out = Path(args.out)
    for seed in range(args.seeds):
        for name in METAHEURISTICS:
            run = out / "runs" / f"{name}-s{seed}"
            if (run / "run.json").exists():
                continue
            res = play(MetaheuristicAgent(name, args.steps), FLEET.oneshot, seed=seed, scenario=SCENARIO)
            evals = np.arange(1, res.budget + 1)
            keep = np.unique(np.r_[np.geomspace(1, res.budget, 200).astype(int), res.budget]) - 1
            run.mkdir(parents=True, exist_ok=True)
            _episodes_csv(run / "best_so_far.csv", evals[keep], res.curve[keep])
            np.save(run / WAYPOINTS, np.asarray(res.flight.waypoints, dtype=float))
            _write_json(
                run / "run.json",
                {
                    "algo": name,
                    "scenario": SCENARIO,
                    "seed": seed,
                    "evaluations": res.evaluations,
                    "seconds": round(res.seconds, 1),
                    "best": res.best,
                    "policy_cost": res.flight.cost,
                    "policy_feasible": res.flight.feasible,
                    "policy_reason": res.flight.reason,
                    "feasible_paths": res.feasible_paths,
                    "gap": res.flight.gap,
                },
            )
            print(f"{name} seed {seed}: {res.flight.cost:.1f} feasible {res.flight.feasible}", flush=True)


def _cheapest_fleet(out: Path, sc: Any, algo: str, runs: list[dict[str, Any]]) -> str | None:
    """``paths_<algo>.png`` (top view) of the cheapest final fleet of ``algo``'s seeds, and its row
    of the flight table (per-UAV path length, steepest climb, largest turn), or None without waypoints."""
    import uavplan_env as ue
    from uavplan_env.render import save_png

    best = min(runs, key=lambda r: r["policy_cost"])
    wp = out / "runs" / f"{algo}-s{best['seed']}" / WAYPOINTS
    if not wp.exists():
        return None
    waypoints = np.load(wp)
    verdict = "feasible" if best["policy_feasible"] else f"infeasible: {best['policy_reason']}"
    save_png(
        sc,
        out / f"paths_{algo}.png",
        waypoints,
        view="top",
        size=(560, 480),
        title=f"{algo}, seed {best['seed']} (best of {len(runs)}): fleet cost {best['policy_cost']:,.1f}, {verdict}",
    )
    res = ue.PathCost(sc)(waypoints[None])

    def per_uav(values: np.ndarray, fmt: str) -> str:
        return " / ".join(format(float(v), fmt) for v in values)

    return (
        f"| {algo} | {best['seed']} | {best['policy_cost']:,.1f} | {per_uav(res.path_length[0], '.1f')} | "
        f"{per_uav(res.max_climb_deg[0], '.2f')} (limit {sc.climb_max_deg:g}) | "
        f"{per_uav(res.max_turn_deg[0], '.1f')} (limit {sc.theta_max_deg:g}) |"
    )


def report(args) -> None:
    """``summary.md`` (one row per algorithm), ``learning_curves.png`` and ``paths_<algo>.png`` (each
    algorithm's cheapest final fleet) from the finished runs.

    A training episode (or candidate) counts as a feasible fleet when its cost is below the
    scenario's ``penalty``: every violated category adds at least ``penalty`` and every other term
    is >= 0, so such a fleet is feasible (the count misses only feasible fleets that cost more
    than ``penalty``, if any).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from uavplan_env import load_scenario

    sc = load_scenario(SCENARIO)
    penalty = float(sc.penalty)
    out = Path(args.out)
    runs = [json.loads(p.read_text()) for p in sorted((out / "runs").glob("*/run.json"))]
    lines = [
        "| algorithm | seeds | evaluations per seed | feasible fleets (final path) | final path's fleet cost: median "
        "(min-max) | best path evaluated within the budget: median | seeds that flew a feasible fleet within "
        "the budget | evaluations to the first feasible fleet: median | last tenth of the training episodes: "
        "median cost, feasible share |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    flight_rows: list[str | None] = []
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    for algo in (*ALGOS, *METAHEURISTICS):
        mine = [r for r in runs if r["algo"] == algo]
        if not mine:
            continue
        costs = np.array([r["policy_cost"] for r in mine])
        feas = sum(bool(r["policy_feasible"]) for r in mine)
        best, curves, tail_cost, tail_share, first = [], [], [], [], []
        for r in mine:
            run = out / "runs" / f"{algo}-s{r['seed']}"
            if algo in METAHEURISTICS:
                x, y = read_episodes(run / "best_so_far.csv")  # on a geometric grid of 200 points: to ~5 %
                best.append(float(y[-1]))
                curves.append((x, y))
            else:
                x, y = read_episodes(run / EPISODES)
                best.append(float(y.min()))
                tail = y[x > 0.9 * x[-1]]
                tail_cost.append(float(np.median(tail)))
                tail_share.append(float(np.mean(tail < penalty)))
            if np.any(y < penalty):
                first.append(int(x[np.argmax(y < penalty)]))
            if algo not in METAHEURISTICS:  # every RL run is drawn, feasible or not
                w = max(1, len(y) // 50)
                med = np.array([np.median(y[max(0, i - w) : i + 1]) for i in range(len(y))])  # plotting only
                curves.append((x, med))
        flew = sum(b < penalty for b in best)
        tail_cell = f"{np.median(tail_cost):,.1f}, {np.median(tail_share):.1%}" if tail_share else "-"
        first_cell = f"{int(np.median(first)):,}" if first else "-"
        lines.append(
            f"| {algo} | {len(mine)} | {int(np.median([r['evaluations'] for r in mine])):,} | {feas} of {len(mine)} | "
            f"{np.median(costs):,.1f} ({costs.min():,.1f}-{costs.max():,.1f}) | {np.median(best):,.1f} | "
            f"{flew} of {len(mine)} | {first_cell} | {tail_cell} |"
        )
        grid = np.linspace(1, max(c[0][-1] for c in curves), 200)
        ys = np.array([np.interp(grid, x, y) for x, y in curves])
        style = "--" if algo in METAHEURISTICS else "-"
        label = f"{algo} (best so far)" if algo in METAHEURISTICS else f"{algo} (training episodes, rolling median)"
        ax.plot(grid, np.median(ys, axis=0), style, label=label)
        ax.fill_between(grid, ys.min(axis=0), ys.max(axis=0), alpha=0.15)
        flight_rows.append(_cheapest_fleet(out, sc, algo, mine))
    ax.axhline(penalty, color="0.4", ls=":", lw=1, label=f"penalty {penalty:g}: below it a fleet is feasible")
    ax.set_yscale("log")
    ax.set_xlabel("cost evaluations (fleet env steps)")
    ax.set_ylabel("fleet cost (median over seeds, range shaded)")
    ax.set_title(f"{SCENARIO}: multi-agent RL vs metaheuristics")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / "learning_curves.png")
    plt.close(fig)
    lines += [
        "",
        "Each algorithm's cheapest final fleet (pictures `paths_<algorithm>.png`), per UAV 1 / 2 / 3:",
        "",
        "| algorithm | seed | fleet cost | path length | steepest climb or dive, degrees | largest turn, degrees |",
        "| --- | --- | --- | --- | --- | --- |",
        *[r for r in flight_rows if r],
    ]
    (out / "summary.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="scripts/fleet_study.py", description=__doc__.splitlines()[0])
    p.add_argument("step", choices=("search", "train", "meta", "report", "time"))
    p.add_argument("--out", default="docs/data/rl-fleet")
    p.add_argument(
        "--steps",
        type=bounded_int("steps", low=MIN_STEPS),
        default=500_000,
        help=f"cost evaluations (fleet env steps) per run, {MIN_STEPS:,} (one training batch) to "
        f"{LIMITS['steps']:,} (default 500,000)",
    )
    p.add_argument("--seeds", type=positive_int, default=3, help="seeds 0 .. SEEDS-1")
    p.add_argument(
        "--seed-from", type=nonnegative_int, default=0, help="train: start at this seed (split seeds over processes)"
    )
    p.add_argument("--algos", default=",".join(ALGOS))
    p.add_argument("--trials", type=positive_int, default=8)
    p.add_argument("--search-steps", type=bounded_int("steps", low=MIN_STEPS), default=15_000)
    p.add_argument("--tuned", default=str(TUNED))
    p.add_argument(
        "--marl-env",
        choices=("batched", "pettingzoo"),
        default="batched",
        help="mappo/ippo: the batched FleetTorchEnv or the PettingZoo env through PettingZooWrapper",
    )
    p.add_argument("--rounds", type=positive_int, default=2, help="time: interleaved rounds per env form")
    args = p.parse_args(argv)
    {"search": search, "train": train_all, "meta": meta, "report": report, "time": timing}[args.step](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
