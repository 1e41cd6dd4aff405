"""``uavplan evaluate``: fly a saved model for N episodes; print and write returns, costs, feasibility.

    uavplan evaluate --model out/ppo --episodes 20 --seed 10000

Flies the stable-baselines3 models ``uavplan train --algo ppo|sac|td3`` saves. A ``mappo`` or
``ippo`` run (BenchMARL) already holds its greedy fleet flight, re-scored, in ``run.json``
(``policy_cost``, ``policy_feasible``) and ``policy_waypoints.npy``; an ``rllib-ppo`` run its
learning curve (``progress.csv``); ``--model`` on such a folder says so in one line.

Every flown path is re-scored with ``uavplan_env.PathCost``; ``gap`` = return + cost (0 up to
rounding). Writes ``episodes.csv`` and ``episodes.json`` (waypoints and cost terms) into ``--out``
(default ``<model>/eval``). Nothing in the model folder is unpickled unless ``--trust-model``
(see :mod:`baselines.rl.safeload`). Held-out procedural scenarios: ``--env-kwargs randomize=true`` with
seeds the training never used.
"""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    from baselines.cliargs import HelpFormatter, describe, torch_device
    from baselines.rl.cli_train import positive_int

    p = subparsers.add_parser(
        "evaluate",
        help="fly a model saved by `uavplan train` and re-score its paths",
        description=describe(__doc__),
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--model",
        required=True,
        help="the --out folder of `uavplan train --algo ppo|sac|td3` (model.zip + run.json); mappo, ippo and "
        "rllib-ppo runs are not flown here (their run.json holds the re-scored greedy flight or the curve)",
    )
    p.add_argument("--episodes", type=positive_int, default=10, help="episodes to fly")
    p.add_argument("--seed", type=int, default=10_000, help="episode i resets with seed + i")
    p.add_argument("--env", default=None, help="env id (default: the training env)")
    p.add_argument("--env-kwargs", nargs="*", metavar="KEY=VALUE", help="gym.make kwargs (default: the training ones)")
    p.add_argument("--stochastic", action="store_true", help="sample actions instead of the deterministic policy")
    p.add_argument("--out", default=None, help="output folder (default: <model>/eval)")
    p.add_argument("--device", default="cpu", type=torch_device, help="torch device (cpu, cuda, cuda:0, mps)")
    p.add_argument(
        "--trust-model",
        action="store_true",
        help="allow unpickling data from the model folder (vecnormalize.pkl, SB3's pickled model.zip entries): "
        "that can run any code; without it only JSON, arrays and tensors are read",
    )
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np

    from baselines.extras import require

    require("uavplan evaluate", "torch", "stable_baselines3")
    from baselines.rl.cli_train import parse_pairs
    from baselines.rl.evaluate import evaluate_folder, write_episodes

    env_kwargs = parse_pairs(args.env_kwargs, "--env-kwargs") if args.env_kwargs is not None else None
    try:
        episodes, info = evaluate_folder(
            args.model,
            episodes=args.episodes,
            seed=args.seed,
            env_id=args.env,
            env_kwargs=env_kwargs,
            deterministic=not args.stochastic,
            device=args.device,
            trust_model=args.trust_model,
        )
    except (FileNotFoundError, KeyError, ValueError) as exc:  # ModelTrustError is a ValueError
        raise SystemExit(f"uavplan evaluate: {exc.args[0] if exc.args else exc}") from None
    out = Path(args.out) if args.out else Path(args.model) / "eval"
    csv_path, _ = write_episodes(episodes, out)
    print(
        f"{info['algo']} on {args.env or info['env_id']} ({len(episodes)} episodes, seeds {args.seed}..{args.seed + len(episodes) - 1})"
    )
    print(f"{'ep':>3} {'seed':>6} {'return':>12} {'cost':>12} {'feasible':>8} {'gap':>9}  reason")
    for e in episodes:
        feas = "-" if e.feasible is None else ("yes" if e.feasible else "no")
        print(f"{e.episode:>3} {e.seed:>6} {e.return_:>12.4f} {e.cost:>12.4f} {feas:>8} {e.gap:>9.1e}  {e.reason}")
    rets = np.array([e.return_ for e in episodes])
    flags = [e.feasible for e in episodes if e.feasible is not None]
    rate = f"{np.mean(flags):.0%}" if flags else "n/a"
    print(
        f"mean return {rets.mean():.4f} (std {rets.std(ddof=1) if len(rets) > 1 else 0.0:.4f}); feasible {rate} -> {csv_path}"
    )
    return 0
