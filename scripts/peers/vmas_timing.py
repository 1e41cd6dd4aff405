"""VMAS timing for scripts/bench_env.py; runs INSIDE the VMAS peers venv (.venv-peers-vmas).

VMAS 1.5.2 imports the old ``gym`` package (``from gym import spaces``), which the project's
environment does not carry; the peers venv holds vmas, gym 0.26.2, gym-notices and pyglet and
borrows torch and numpy from the project's venv through a ``.pth`` file (one torch for both).
Reads a JSON config from argv[1] (``num_envs``: an int or a list of ints, ``n_agents``, ``seconds``,
``seed``, ``threads``, default 1) and prints one JSON object: ``{"versions": {...}, "env_steps_per_s":
{num_envs: float}}``, env-steps/s = ``num_envs`` times the ``step`` calls per second of
``vmas.make_env("navigation", ...)`` on ``threads`` torch threads, each count timed for ``seconds``
after one untimed step, with actions sampled once (``get_random_action``) so only the env is timed.
"""

from __future__ import annotations

import json
import sys
import time

import torch
import vmas


def rate(n: int, cfg: dict) -> float:
    env = vmas.make_env("navigation", num_envs=n, device="cpu", continuous_actions=True,
                        n_agents=int(cfg["n_agents"]), seed=int(cfg["seed"]))
    env.reset()
    actions = [env.get_random_action(a) for a in env.agents]
    env.step(actions)
    calls, t0 = 0, time.perf_counter()
    while True:
        env.step(actions)
        calls += 1
        dt = time.perf_counter() - t0
        if dt >= float(cfg["seconds"]):
            return calls * n / dt


def main() -> None:
    cfg = json.loads(sys.argv[1])
    torch.set_num_threads(int(cfg.get("threads", 1)))
    counts = cfg["num_envs"] if isinstance(cfg["num_envs"], list) else [cfg["num_envs"]]
    rates = {str(int(n)): rate(int(n), cfg) for n in counts}
    print(json.dumps({"versions": {"vmas": vmas.__version__, "torch": torch.__version__}, "env_steps_per_s": rates}))


if __name__ == "__main__":
    main()
