"""A MORL-Baselines agent on the vector-reward env: CAPQL (multi-objective SAC, continuous actions)
trains on ``uavplan/MOUAVPathOneShot-v0``, then its policy is asked for one path per weight vector;
the feasible non-dominated set of those paths is its front, scored like ``bench pareto``'s (the
scenario's reference point, :mod:`baselines.moo.indicators`). Usage::

    .venv/bin/python scripts/morl_front.py [--scenario paper-single] [--steps 6000] [--seed 0]
        [--eval-weights 50] [--out docs/data/morl-capql]

One env step is one cost evaluation, so ``--steps`` is the budget a ``bench pareto`` run gets
(``--budget``); the evaluation adds ``--eval-weights`` evaluations. wandb stays off (``log=False``,
``WANDB_MODE=disabled``); torch on one thread; randomness: ``--seed`` seeds torch, Python's ``random`` (the replay
buffer), the env and its action space. Writes ``OUT/front.json`` (front, hypervolume, command,
date, load).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import random
import sys
import time
from pathlib import Path

os.environ.setdefault("WANDB_MODE", "disabled")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="paper-single")
    p.add_argument("--steps", type=int, default=6000)
    p.add_argument("--learning-starts", type=int, default=500, help="random steps before training (>= 128, the batch)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-weights", type=int, default=50)
    p.add_argument("--out", default=None, help="write OUT/front.json (default: print only)")
    args = p.parse_args(argv)

    import mo_gymnasium as mo_gym
    import torch
    from morl_baselines.common.weights import equally_spaced_weights
    from morl_baselines.multi_policy.capql.capql import CAPQL

    import uavplan_env as ue
    from baselines.moo.indicators import hypervolume, in_box, nondominated

    torch.set_num_threads(1)  # small networks: more threads only contend on 2 shared cores
    torch.manual_seed(args.seed)
    random.seed(args.seed)
    env = mo_gym.make("uavplan/MOUAVPathOneShot-v0", scenario=args.scenario)
    env.reset(seed=args.seed)
    env.action_space.seed(args.seed)
    agent = CAPQL(env, learning_starts=args.learning_starts, log=False, seed=args.seed, device="cpu")
    t0 = time.perf_counter()
    agent.train(
        total_timesteps=args.steps, eval_env=env, ref_point=np.zeros(env.unwrapped.reward_dim), eval_freq=10**12
    )
    seconds = time.perf_counter() - t0

    k = env.unwrapped.reward_dim - 1  # the objectives; the last entry is the penalty
    F, feasible = [], []
    for w in equally_spaced_weights(env.unwrapped.reward_dim, n=args.eval_weights, seed=args.seed):
        obs, _ = env.reset()
        _, r, _, _, info = env.step(agent.eval(obs, w))
        F.append(-np.asarray(r[:k]))
        feasible.append(bool(info["feasible"]))
    F = np.array(F)
    ok = np.array(feasible)
    front = F[ok][nondominated(F[ok])] if ok.any() else np.zeros((0, k))
    ref = ue.PlanningProblem(args.scenario).reference_point
    inside = in_box(front, ref) if len(front) else np.zeros(0, dtype=bool)
    result = {
        "algorithm": "capql (morl-baselines)",
        "env": "uavplan/MOUAVPathOneShot-v0",
        "scenario": args.scenario,
        "objectives": list(env.unwrapped.objective_names),
        "steps": args.steps,
        "learning_starts": args.learning_starts,
        "seed": args.seed,
        "eval_weights": args.eval_weights,
        "feasible_paths": int(ok.sum()),
        "front": front.tolist(),
        "reference": ref.tolist(),
        "hv": hypervolume(front[inside], ref) if inside.any() else 0.0,
        "train_seconds": round(seconds, 1),
        "command": ".venv/bin/python scripts/morl_front.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "front.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: v for k, v in result.items() if k != "front"}))
    return result


if __name__ == "__main__":
    main()
