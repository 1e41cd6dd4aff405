"""``uavplan train``: one training run on a uavplan env (SB3, BenchMARL or RLlib).

    uavplan train --algo ppo --env uavplan/UAVPath-v0 --timesteps 20000 --seed 0 --out out/ppo
    uavplan train --algo mappo --env uavplan/MultiUAVPath-v0 --timesteps 100000 --out out/mappo
    uavplan train --algo rllib-ppo --env uavplan/MultiUAVPath-v0 --timesteps 20000 --env-runners 1 --out out/rllib

``ppo``, ``sac``, ``td3``: stable-baselines3 (:mod:`baselines.rl.train`; the fleet ids with one PPO
policy shared through SuperSuit); writes ``model.zip``, ``run.json``, Monitor CSVs,
``progress.csv``, TensorBoard events and ``learning_curve.png`` into ``--out``; ``uavplan
evaluate --model DIR`` flies the result. ``mappo``, ``ippo``: BenchMARL on a fleet id
(:mod:`baselines.rl.benchmarl_fleet`, the ``marl`` extra). ``rllib-ppo``: RLlib multi-agent PPO,
one shared policy, ``--env-runners`` remote env runners (:mod:`baselines.rl.rllib_fleet`, the
``ray`` extra). The libraries are imported inside :func:`run` only.
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_parser", "parse_pairs", "positive_int", "run"]

DEFAULT_ENV = "uavplan/UAVPath-v0"
SB3_ALGOS = ("ppo", "sac", "td3")
#: multi-agent algorithm names -> (module, the extra that installs its library)
MULTI_AGENT = {
    "mappo": ("baselines.rl.benchmarl_fleet", "marl"),
    "ippo": ("baselines.rl.benchmarl_fleet", "marl"),
    "rllib-ppo": ("baselines.rl.rllib_fleet", "ray"),
}
#: algorithm -> the libraries it imports (their extras: baselines.extras.EXTRA_OF), checked before any work
NEEDS = {
    **{a: ("torch", "stable_baselines3") for a in SB3_ALGOS},
    "mappo": ("torchrl", "tensordict", "benchmarl", "torch"),
    "ippo": ("torchrl", "tensordict", "benchmarl", "torch"),
    "rllib-ppo": ("ray", "torch"),
}


def parse_pairs(items: list[str] | None, flag: str) -> dict[str, Any]:
    """``["k=v", ...]`` -> dict with YAML-parsed values; a malformed item names ``flag``."""
    from baselines.rl.zoo import parse_override

    out: dict[str, Any] = {}
    for item in items or []:
        try:
            key, value = parse_override(item)
        except ValueError as exc:
            raise SystemExit(f"uavplan: {flag}: {exc}") from None
        out[key] = value
    return out


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def add_parser(subparsers) -> argparse.ArgumentParser:
    from baselines.cliargs import HelpFormatter, describe, torch_device

    p = subparsers.add_parser(
        "train",
        help="train a baseline (SB3 PPO/SAC/TD3, BenchMARL MAPPO/IPPO, RLlib PPO) on a uavplan env",
        description=describe(__doc__),
        formatter_class=HelpFormatter,
    )
    p.add_argument("--algo", required=True, choices=SB3_ALGOS + tuple(MULTI_AGENT), type=str.lower, help="RL algorithm")
    p.add_argument(
        "--env",
        default=None,
        help=f"env id (SB3: a key of baselines/hyperparams/<algo>.yml, default {DEFAULT_ENV}; "
        "mappo/ippo/rllib-ppo: a fleet id, default uavplan/MultiUAVPath-v0)",
    )
    p.add_argument("--timesteps", type=positive_int, default=None, help="env steps (default: the YAML n_timesteps)")
    p.add_argument("--seed", type=int, default=0, help="seeds Python, NumPy, torch and the env copies")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--hyperparams",
        nargs="*",
        metavar="KEY=VALUE",
        help="override YAML entries, e.g. n_steps=64 'policy_kwargs={net_arch: [32]}'",
    )
    p.add_argument("--hyperparams-file", default=None, help="a YAML file to read instead of the packaged one")
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        metavar="KEY=VALUE",
        help="gym.make kwargs, e.g. scenario=dense-threats randomize=true",
    )
    p.add_argument("--device", default="cpu", type=torch_device, help="torch device (cpu, cuda, cuda:0, mps)")
    p.add_argument(
        "--threads",
        type=positive_int,
        default=1,
        help="torch intra-op threads (1: fastest for small MLPs, and repeatable)",
    )
    p.add_argument("--no-progress", "--quiet", dest="no_progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--verbose",
        type=int,
        default=0,
        help="SB3 verbosity: 0 prints nothing but the progress bar, 1 also SB3's log tables (CSV and TensorBoard "
        "logs are written either way)",
    )
    p.add_argument("--env-runners", type=int, default=1, help="rllib-ppo: remote env runners (>= 0)")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from baselines.extras import require

    require(f"--algo {args.algo}", *NEEDS[args.algo])
    overrides = parse_pairs(args.hyperparams, "--hyperparams")
    env_kwargs = parse_pairs(args.env_kwargs, "--env-kwargs")
    if args.algo in MULTI_AGENT:
        return _run_multi_agent(args, overrides, env_kwargs)
    from baselines.rl.train import train

    args.env = args.env or DEFAULT_ENV
    from uavplan_env.registration import FLEET

    if args.env in FLEET.ids:  # one shared SB3 policy through SuperSuit
        require(f"--algo {args.algo} on a fleet id", "supersuit")
    try:
        result = train(
            args.algo,
            args.env,
            timesteps=args.timesteps,
            seed=args.seed,
            out=args.out,
            hyperparams=overrides,
            env_kwargs=env_kwargs,
            progress=not args.no_progress,
            device=args.device,
            verbose=args.verbose,
            hyperparams_file=args.hyperparams_file,
            threads=args.threads,
        )
    except (KeyError, ValueError, FileNotFoundError) as exc:
        raise SystemExit(f"uavplan train: {exc.args[0] if exc.args else exc}") from None
    print(
        f"trained {result.algo} on {result.env_id}: {result.timesteps} steps in {result.seconds:.1f} s -> {result.out}/model.zip"
    )
    return 0


def _run_multi_agent(args: argparse.Namespace, overrides: dict[str, Any], env_kwargs: dict[str, Any]) -> int:
    """``mappo`` / ``ippo`` (BenchMARL) or ``rllib-ppo`` (RLlib) on a fleet id; ``--hyperparams``
    are keyword arguments of ``train_benchmarl`` / ``ppo_config`` (e.g. ``lr=1e-3``)."""
    import importlib

    from uavplan_env.registration import FLEET

    module, extra = MULTI_AGENT[args.algo]
    env_id = args.env or FLEET.sequential
    if env_id not in FLEET.ids:
        raise SystemExit(
            f"uavplan train: --algo {args.algo} trains the fleet ids ({', '.join(FLEET.ids)}), got --env {env_id}"
        )
    if args.env_runners < 0:
        raise SystemExit(f"uavplan train: --env-runners must be >= 0, got {args.env_runners}")
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise SystemExit(
            f"uavplan train: --algo {args.algo} needs the {extra!r} extra ({exc}); see docs/rl.md"
        ) from None
    try:
        if args.algo == "rllib-ppo":
            rec = mod.train_rllib(
                env_id,
                timesteps=args.timesteps or 20_000,
                seed=args.seed,
                out=args.out,
                env_kwargs=env_kwargs,
                num_env_runners=args.env_runners,
                **overrides,
            )
        else:
            rec = mod.train_benchmarl(
                args.algo,
                env_id,
                frames=args.timesteps or 100_000,
                seed=args.seed,
                out=args.out,
                env_kwargs=env_kwargs,
                threads=args.threads,
                progress=not args.no_progress,
                **overrides,
            )
    except (KeyError, TypeError, ValueError) as exc:
        raise SystemExit(f"uavplan train: {exc.args[0] if exc.args else exc}") from None
    print(
        f"trained {args.algo} on {env_id}: {rec.get('timesteps', rec.get('frames'))} env steps in {rec['seconds']:.1f} s "
        f"-> {args.out}/run.json"
    )
    return 0
