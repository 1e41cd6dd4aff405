"""RLlib multi-agent PPO on the fleet: one policy shared by every UAV, sampled by remote env runners.

``pip install -e '.[ray]'`` (Ray with RLlib's dependencies). The fleet env reaches RLlib as
``ParallelPettingZooEnv(uavplan_env.multi_uav_v0.parallel_env(**env_config))``, registered under
:data:`ENV_NAME`; the creator imports ``uavplan_env`` itself, so env runners in other processes
(or on other nodes of a Ray cluster) build it without any set-up of ours. A single-UAV id needs no
registration: ``PPOConfig().environment("uavplan_env:uavplan/UAVPath-v0")`` -- the
``uavplan_env:`` prefix makes ``gym.make`` import the package in each remote env runner first.
Without it a remote runner's ``gym.make`` raises ``NamespaceNotFound`` (the runner never imported
``uavplan_env``), and RLlib reports only ``IndexError: list index out of range`` from its empty
runner list; :func:`remote_env_id` gives the prefixed id and names the mistake before Ray starts.

    uavplan train --algo rllib-ppo --env uavplan/MultiUAVPath-v0 --timesteps 20000 --out out/rllib

:func:`train_rllib` builds ``PPOConfig`` with gamma 1 (the return is -cost), ``num_env_runners``
remote runners (default 1, so sampling runs out of process as it would on a cluster), one shared
module ``"shared"`` mapped to every agent, trains until ``timesteps`` env steps were sampled, and
writes ``run.json`` and ``progress.csv`` (env steps, mean fleet return per iteration) to ``out``.
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path
from typing import Any

from uavplan_env.registration import FLEET

__all__ = ["ENV_NAME", "PREFIX", "make_fleet_env", "ppo_config", "register", "remote_env_id", "train_rllib"]

#: the name the fleet env is registered under with ``ray.tune.registry.register_env``
ENV_NAME = "uavplan_fleet"
#: env steps an env runner samples per call on the one-shot fleet (each a whole episode)
ONE_SHOT_FRAGMENT = 50
#: seconds RLlib waits for an env runner's sample before dropping it (RLlib's default: 60)
SAMPLE_TIMEOUT_S = 600.0
#: training iterations in a row that may sample nothing before train_rllib gives up
MAX_EMPTY_ITERATIONS = 3

#: the ``module:`` prefix that makes ``gym.make`` in a fresh process import our package first
PREFIX = "uavplan_env:"


def remote_env_id(env_id: str) -> str:
    """The id to give RLlib (or any client that calls ``gym.make`` in other processes) for a single-UAV id.

    ``"uavplan/UAVPath-v0"`` and ``"uavplan_env:uavplan/UAVPath-v0"`` both give the prefixed id.
    A fleet id raises ``ValueError`` pointing to :func:`ppo_config` (it is a PettingZoo id, registered
    here as :data:`ENV_NAME`), and so does any other id in our ``uavplan/`` namespace, naming the
    known ones: in a remote runner such an id fails only as RLlib's ``IndexError``.
    """
    from uavplan_env.registration import SINGLE

    bare = env_id[len(PREFIX) :] if env_id.startswith(PREFIX) else env_id
    if bare in SINGLE.ids:
        return PREFIX + bare
    if bare in FLEET.ids:
        raise ValueError(
            f"{bare!r} is a PettingZoo fleet id, not a Gymnasium id: use ppo_config({bare!r}) "
            f"(registered for RLlib as {ENV_NAME!r})"
        )
    raise ValueError(
        f"unknown env id {env_id!r} for RLlib; the single-UAV ids are "
        f"{', '.join(PREFIX + i for i in SINGLE.ids)} (the {PREFIX!r} prefix makes each remote "
        "env runner import uavplan_env; without it RLlib shows only IndexError)"
    )


def make_fleet_env(env_config: dict[str, Any]):
    """The RLlib env of the fleet: ``ParallelPettingZooEnv`` over our ``parallel_env``.

    ``env_config``: the env's keyword arguments plus ``env_id`` (one of the fleet ids; default
    the sequential one). Imports everything itself (it runs inside remote env runners).
    """
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from uavplan_env.registration import make

    kw = dict(env_config)
    env_id = kw.pop("env_id", FLEET.sequential)
    return ParallelPettingZooEnv(make(env_id, **kw))


def register() -> str:
    """Register :func:`make_fleet_env` as :data:`ENV_NAME` (idempotent) and return the name."""
    from ray.tune.registry import register_env

    register_env(ENV_NAME, make_fleet_env)
    return ENV_NAME


def ppo_config(
    env_id: str = FLEET.sequential,
    env_kwargs: dict[str, Any] | None = None,
    seed: int = 0,
    num_env_runners: int = 1,
    train_batch_size: int = 2000,
    minibatch_size: int = 200,
    num_epochs: int = 5,
    lr: float = 3e-4,
    hidden: tuple[int, ...] = (64, 64),
):
    """``PPOConfig`` of shared-policy PPO on a fleet id (see the module docstring)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    if env_id not in FLEET.ids:
        from uavplan_env.registration import SINGLE

        bare = env_id[len(PREFIX) :] if env_id.startswith(PREFIX) else env_id
        hint = (
            (
                f"; a single-UAV id goes to PPOConfig().environment({PREFIX + bare!r}) (remote_env_id: the "
                f"{PREFIX!r} prefix makes each remote env runner import uavplan_env)"
            )
            if bare in SINGLE.ids
            else ""
        )
        raise ValueError(f"rllib-ppo trains the fleet ids ({', '.join(FLEET.ids)}), got {env_id!r}{hint}")
    if isinstance(num_env_runners, bool) or int(num_env_runners) < 0:
        raise ValueError(f"num_env_runners must be an int >= 0, got {num_env_runners!r}")
    return (
        PPOConfig()
        .environment(register(), env_config={**(env_kwargs or {}), "env_id": env_id})
        .env_runners(
            num_env_runners=int(num_env_runners),
            num_cpus_per_env_runner=1,
            # a one-shot episode is one env step: RLlib's per-episode work dominates, and a runner
            # asked for "auto" (train_batch_size / runners) steps of it outlived the 60 s default
            # sample_timeout_s on a loaded machine, so every iteration sampled 0 steps
            rollout_fragment_length=ONE_SHOT_FRAGMENT if env_id == FLEET.oneshot else "auto",
            sample_timeout_s=SAMPLE_TIMEOUT_S,
        )
        .multi_agent(policies={"shared"}, policy_mapping_fn=lambda agent_id, *args, **kwargs: "shared")
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=list(hidden)))
        .training(
            gamma=1.0,
            lr=lr,
            train_batch_size=int(train_batch_size),
            minibatch_size=int(minibatch_size),
            num_epochs=int(num_epochs),
        )
        .debugging(seed=int(seed))
    )


def train_rllib(
    env_id: str = FLEET.sequential,
    timesteps: int = 20_000,
    seed: int = 0,
    out: str | Path = "out/rllib",
    env_kwargs: dict[str, Any] | None = None,
    num_env_runners: int = 1,
    address: str | None = None,
    **settings: Any,
) -> dict[str, Any]:
    """Train shared-policy PPO with RLlib for ``timesteps`` sampled env steps; returns the ``run.json`` record.

    ``address``: an existing Ray cluster (None: a local Ray started here and shut down after).
    ``settings``: further :func:`ppo_config` arguments (``train_batch_size``, ``lr``, ...).
    """
    import ray

    if isinstance(timesteps, bool) or int(timesteps) < 1:
        raise ValueError(f"timesteps must be an integer >= 1, got {timesteps!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = not ray.is_initialized()
    if started:
        ray.init(
            address=address,
            num_cpus=None if address else max(2, num_env_runners + 1),
            include_dashboard=False,
            log_to_driver=False,
        )
    t0 = time.perf_counter()
    rows = []
    try:
        algo = ppo_config(env_id, env_kwargs, seed, num_env_runners, **settings).build_algo()
        sampled, empty = 0, 0
        while sampled < int(timesteps):
            result = algo.train()
            runners = result.get("env_runners", {})
            before, sampled = (
                sampled,
                int(result.get("num_env_steps_sampled_lifetime", runners.get("num_env_steps_sampled_lifetime", 0))),
            )
            empty = empty + 1 if sampled == before else 0
            if empty >= MAX_EMPTY_ITERATIONS:  # else the loop would run forever, writing nothing
                raise RuntimeError(
                    f"RLlib sampled no env steps in {empty} training iterations in a row (an env runner "
                    f"slower than sample_timeout_s = {SAMPLE_TIMEOUT_S:g} s, or failing)"
                )
            rows.append(
                {
                    "env_steps": sampled,
                    "episode_return_mean": runners.get("episode_return_mean", float("nan")),
                    "episodes": runners.get("num_episodes_lifetime", 0),
                }
            )
        remote = int(algo.env_runner_group.num_remote_env_runners())
        algo.stop()
    finally:
        if started:
            ray.shutdown()
    with open(out / "progress.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=["env_steps", "episode_return_mean", "episodes"])
        w.writeheader()
        w.writerows(rows)
    record = {
        "algo": "rllib-ppo",
        "env_id": env_id,
        "seed": int(seed),
        "timesteps": rows[-1]["env_steps"],
        "iterations": len(rows),
        "remote_env_runners": remote,
        "seconds": round(time.perf_counter() - t0, 1),
        "episode_return_mean": rows[-1]["episode_return_mean"],
        "ray": ray.__version__,
    }
    (out / "run.json").write_text(json.dumps(record, indent=2, default=float) + "\n", encoding="utf-8")
    return record
