"""BenchMARL on the fleet: tasks for the fleet envs, and MAPPO / IPPO runs on them.

BenchMARL (``pip install -e '.[marl]'`` then ``pip install --no-deps benchmarl==1.5.2``, see
pyproject.toml) trains multi-agent algorithms on TorchRL envs. Two task enums, each with our two
fleet ids (one group ``"uav"``, continuous actions, the agents' observations concatenated as the
``state`` for centralised critics):

* :class:`UAVFleetVectorTask` (the default of :func:`train_benchmarl`): the batched
  :class:`uavplan_env.torchrl.FleetTorchEnv`, ``n_envs`` fleets in one env with one cost call per
  step, as BenchMARL runs VMAS;
* :class:`UAVFleetTask`: ``uavplan_env.multi_uav_v0.parallel_env`` through TorchRL's
  ``PettingZooWrapper``, one env per fleet in a ``SerialEnv`` (the path before the batched env,
  kept for comparison: ``batched=False``).

For example (``docs/rl.md``, run by ``tests/test_rl_marl.py``)::

    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models import MlpConfig
    from baselines.rl.benchmarl_fleet import UAVFleetVectorTask

    task = UAVFleetVectorTask.MULTI_UAV_PATH.get_task({"scenario": "paper-three"})
    cfg = ExperimentConfig.get_from_yaml()
    cfg.loggers, cfg.gamma, cfg.max_n_frames, cfg.evaluation = ["csv"], 1.0, 4_000, False
    Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(), model_config=MlpConfig.get_from_yaml(),
               critic_model_config=MlpConfig.get_from_yaml(), seed=0, config=cfg).run()

:func:`train_benchmarl` is that with our settings (``uavplan train --algo mappo|ippo``): gamma 1
(the return is -cost), rewards divided by the scenario's ``penalty`` while training (one
violation ~ 1 reward unit; the curves and reports are converted back to raw cost), a CSV of the
finished training episodes' fleet costs against env steps, and the greedy policy's path flown
again in our env and re-scored (:func:`baselines.rl.rollout.fly`). One env step is one fleet step
(every UAV places a waypoint): one cost evaluation, as in ``bench versus``.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import functools
import json
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from benchmarl.environments.common import Task
from benchmarl.environments.pettingzoo.common import PettingZooClass
from benchmarl.experiment.callback import Callback

from baselines.rl.rollout import Flight, fly, replay
from uavplan_env.errors import EnvConfigError
from uavplan_env.registration import FLEET, make

__all__ = [
    "ALGORITHMS",
    "EpisodeLog",
    "UAVFleetClass",
    "UAVFleetTask",
    "UAVFleetVectorClass",
    "UAVFleetVectorTask",
    "greedy_flight",
    "task_for",
    "train_benchmarl",
]

#: ``uavplan train --algo`` names -> BenchMARL algorithm config classes (names in benchmarl.algorithms)
ALGORITHMS = {"mappo": "MappoConfig", "ippo": "IppoConfig"}

_IDS = {"MULTI_UAV_PATH": FLEET.sequential, "MULTI_UAV_PATH_ONE_SHOT": FLEET.oneshot}


class UAVFleetClass(PettingZooClass):
    """BenchMARL task class of the fleet envs; ``config`` holds the env's keyword arguments
    (:class:`uavplan_env.envs.config.EnvConfig` fields), plus optional ``reward_scale``."""

    @property
    def env_id(self) -> str:
        return _IDS[self.name]

    def env_kwargs(self) -> dict[str, Any]:
        return {k: v for k, v in self.config.items() if k != "reward_scale"}

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None, device) -> Callable:
        from torchrl.envs import PettingZooWrapper

        kwargs = copy.deepcopy(self.env_kwargs())
        if kwargs.get("fleet_size") is not None:
            # TorchRL's PettingZooWrapper wants every possible agent in reset's observations (agents
            # may only leave later), but a drawn fleet leaves the absent UAVs out from the start
            raise EnvConfigError(
                "UAVFleetTask (TorchRL's PettingZooWrapper): fleet_size is not supported; use the batched "
                "task UAVFleetVectorTask (FleetTorchEnv, with the ('uav', 'mask') entry), batched=True"
            )
        env_id = self.env_id

        def make_env():
            return PettingZooWrapper(
                env=make(env_id, **kwargs),
                use_mask=False,
                categorical_actions=False,
                return_state=True,
                seed=seed,
                device=device,
            )

        return make_env

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_state(self) -> bool:
        return True

    def has_render(self, env) -> bool:
        return False

    def max_steps(self, env) -> int:
        probe = make(self.env_id, **self.env_kwargs())
        return probe.episode_length

    def get_env_transforms(self, env) -> list:
        scale = self.config.get("reward_scale")
        if scale is None:
            return []
        from torchrl.envs import RewardScaling

        return [RewardScaling(loc=0.0, scale=float(scale), in_keys=[("uav", "reward")])]

    @staticmethod
    def env_name() -> str:
        return "uavplan"


class UAVFleetTask(Task):
    """The fleet ids as BenchMARL tasks: ``MULTI_UAV_PATH`` (``uavplan/MultiUAVPath-v0``, one
    waypoint per UAV and step) and ``MULTI_UAV_PATH_ONE_SHOT`` (``uavplan/MultiUAVPathOneShot-v0``)."""

    MULTI_UAV_PATH = None
    MULTI_UAV_PATH_ONE_SHOT = None

    @staticmethod
    def associated_class():
        return UAVFleetClass


class UAVFleetVectorClass(UAVFleetClass):
    """BenchMARL task class of the batched fleet env :class:`uavplan_env.torchrl.FleetTorchEnv`:
    BenchMARL's ``n_envs_per_worker`` copies live in one env (batch size ``(n_envs,)``), so the
    specs it reads are the unbatched ones, as for VMAS."""

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None, device) -> Callable:
        from uavplan_env.torchrl import FleetTorchEnv

        kwargs = copy.deepcopy(self.env_kwargs())
        one_shot = self.env_id == FLEET.oneshot
        return lambda: FleetTorchEnv(num_envs=num_envs, one_shot=one_shot, seed=seed, device=device, **kwargs)

    def max_steps(self, env) -> int:
        return int(env.episode_length)

    def state_spec(self, env):
        from torchrl.data import Composite

        return Composite({"state": env.full_observation_spec_unbatched["state"].clone()})

    def action_mask_spec(self, env):
        return None

    def observation_spec(self, env):
        # the models' inputs: each agent's "observation" only (not "state", nor the fleet_size
        # "mask": BenchMARL does not mask agents, so padded agents are absorbing states to it --
        # zero observation, reward 0, action ignored), as BenchMARL's own PettingZooClass does
        spec = env.full_observation_spec_unbatched.clone()
        del spec["state"]
        for key in [k for k in spec[env.group].keys() if k != "observation"]:
            del spec[env.group, key]
        return spec

    def info_spec(self, env):
        return None

    def action_spec(self, env):
        return env.full_action_spec_unbatched


class UAVFleetVectorTask(Task):
    """The fleet ids as BenchMARL tasks on the batched env (:class:`UAVFleetVectorClass`)."""

    MULTI_UAV_PATH = None
    MULTI_UAV_PATH_ONE_SHOT = None

    @staticmethod
    def associated_class():
        return UAVFleetVectorClass


def task_for(
    env_id: str, env_kwargs: dict[str, Any] | None = None, reward_scale: float | None = None, batched: bool = True
) -> UAVFleetClass:
    """The BenchMARL task of a fleet env id with these env kwargs (``batched``: on ``FleetTorchEnv``,
    else on the PettingZoo env through ``PettingZooWrapper``)."""
    name = {v: k for k, v in _IDS.items()}.get(env_id)
    if name is None:
        raise ValueError(f"BenchMARL trains the fleet ids only ({', '.join(FLEET.ids)}), got {env_id!r}")
    config = dict(env_kwargs or {})
    if reward_scale is not None:
        config["reward_scale"] = float(reward_scale)
    # benchmarl is untyped, so mypy cannot see that its Task is an Enum (indexed by member name)
    task = UAVFleetVectorTask[name] if batched else UAVFleetTask[name]  # type: ignore[misc]
    return task.get_task(config)


class EpisodeLog(Callback):
    """Appends each batch's finished fleet episodes (env steps so far, raw fleet cost) to a CSV."""

    def __init__(self, path: Path, reward_scale: float):
        super().__init__()
        self.path = Path(path)
        self.unscale = 1.0 / reward_scale
        self.frames = 0
        with open(self.path, "w", newline="", encoding="utf-8") as fh:
            csv.writer(fh).writerow(["env_steps", "fleet_cost"])

    def on_batch_collected(self, batch) -> None:
        done = batch["next", "done"].squeeze(-1)  # (envs, T)
        ret = batch["next", "uav", "episode_reward"].sum(dim=-2).squeeze(-1)  # (envs, T): summed over the UAVs
        self.frames += int(batch.numel())
        costs = (-ret[done] * self.unscale).double().numpy()
        with open(self.path, "a", newline="", encoding="utf-8") as fh:
            csv.writer(fh).writerows([[self.frames, f"{c:.9g}"] for c in costs])


def greedy_flight(experiment, task: UAVFleetClass, seed: int) -> Flight:
    """The trained policy's deterministic path, flown again in our fleet env and re-scored."""
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    env = task.get_env_fun(1, True, seed, "cpu")()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.rollout(task.max_steps(env), policy=experiment.policy, auto_reset=True)
    env.close()
    action = td["uav", "action"]
    actions = action.reshape(-1, *action.shape[-2:]).double().numpy()  # (T, M, A) (batched env: one copy)
    raw = make(task.env_id, **task.env_kwargs())
    try:
        return fly(raw, replay(actions), seed)
    finally:
        raw.close()


#: torchrl deprecations that BenchMARL 1.5.2's own calls trigger (not ours to act on), silenced in its run
BENCHMARL_DEPRECATIONS = ("SyncDataCollector has been deprecated", "Creating .*WeightUpdater which inherits")


@contextlib.contextmanager
def benchmarl_output(progress: bool, reward_scale: float) -> Iterator[None]:
    """What BenchMARL prints while the block runs: its tqdm bar (its module's ``tqdm``) disabled
    without ``progress``, else reading the mean return in cost units (BenchMARL reports the scaled
    reward, ``reward_scale`` = 1 / the scenario's penalty); the torchrl DeprecationWarnings that
    its own calls raise (:data:`BENCHMARL_DEPRECATIONS`) silenced."""
    import warnings

    import benchmarl.experiment.experiment as bx
    from tqdm import tqdm

    class CostUnitsBar(tqdm):
        def set_description(self, desc: str | None = None, refresh: bool = True) -> None:
            head, sep, value = (desc or "").partition("mean return = ")
            try:
                desc = f"{head}mean fleet return {float(value) / reward_scale:.1f}" if sep else desc
            except ValueError:
                pass
            super().set_description(desc, refresh)

    bar = CostUnitsBar if progress else functools.partial(tqdm, disable=True)
    kept = bx.tqdm
    bx.tqdm = bar
    try:
        with warnings.catch_warnings():
            for message in BENCHMARL_DEPRECATIONS:
                warnings.filterwarnings("ignore", message=message, category=DeprecationWarning)
            yield
    finally:
        bx.tqdm = kept


def train_benchmarl(
    algo: str,
    env_id: str = FLEET.sequential,
    frames: int = 100_000,
    seed: int = 0,
    out: str | Path = "out/benchmarl",
    env_kwargs: dict[str, Any] | None = None,
    frames_per_batch: int = 2_000,
    n_envs: int = 10,
    minibatch_size: int = 400,
    minibatch_iters: int = 20,
    lr: float = 3e-4,
    hidden: tuple[int, ...] = (64, 64),
    threads: int | None = 1,
    batched: bool = True,
    progress: bool = True,
) -> dict[str, Any]:
    """Train BenchMARL's ``algo`` (``mappo`` or ``ippo``) on a fleet id for ``frames`` env steps.

    ``batched`` (default): the ``n_envs`` fleets are one :class:`uavplan_env.torchrl.FleetTorchEnv`
    (one cost call per step); False: ``n_envs`` PettingZoo envs through ``PettingZooWrapper`` in a
    ``SerialEnv`` (the earlier path; same protocol, for timing it).

    Writes into ``out``: ``episodes.csv`` (env steps, fleet cost of every finished training
    episode), ``run.json`` (settings, versions, the greedy flight's cost/feasibility/return) and
    BenchMARL's own CSV logs. Returns the ``run.json`` record. ``progress``: BenchMARL's bar, its
    mean return in cost units (:func:`benchmarl_output`); False: none.
    """
    import benchmarl
    import torch
    import torchrl
    from benchmarl import algorithms
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models import MlpConfig

    from baselines.rl.train import set_torch_threads

    if algo not in ALGORITHMS:
        raise ValueError(f"unknown BenchMARL algorithm {algo!r}; allowed: {', '.join(ALGORITHMS)}")
    if isinstance(frames, bool) or int(frames) < frames_per_batch:
        raise ValueError(f"frames must be an integer >= frames_per_batch ({frames_per_batch}), got {frames!r}")
    set_torch_threads(threads)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    kw = dict(env_kwargs or {})
    if kw.get("fleet_size") is not None:
        raise EnvConfigError(
            "train_benchmarl: fleet_size is not supported (the greedy policy's path is flown again and "
            "re-scored as one whole fleet); train drawn fleets with BenchMARL's Experiment on UAVFleetVectorTask"
        )
    scenario = make(env_id, **kw).unwrapped.scenario
    reward_scale = 1.0 / float(scenario.penalty)
    task = task_for(env_id, kw, reward_scale, batched=batched)

    cfg = ExperimentConfig.get_from_yaml()
    cfg.gamma = 1.0  # the undiscounted return is -cost
    cfg.lr = lr
    cfg.max_n_frames = int(frames)
    cfg.on_policy_collected_frames_per_batch = int(frames_per_batch)
    cfg.on_policy_n_envs_per_worker = int(n_envs)
    cfg.on_policy_minibatch_size = int(minibatch_size)
    cfg.on_policy_n_minibatch_iters = int(minibatch_iters)
    cfg.evaluation = False  # we fly the greedy policy ourselves, in our env, re-scored
    cfg.render = False
    cfg.loggers = ["csv"]
    cfg.create_json = False
    cfg.checkpoint_at_end = False
    cfg.save_folder = str(out)
    model = MlpConfig.get_from_yaml()
    model.num_cells = list(hidden)
    algorithm = getattr(algorithms, ALGORITHMS[algo]).get_from_yaml()
    log = EpisodeLog(out / "episodes.csv", reward_scale)
    t0 = time.perf_counter()
    with benchmarl_output(progress, reward_scale):
        experiment = Experiment(
            task=task,
            algorithm_config=algorithm,
            model_config=model,
            critic_model_config=copy.deepcopy(model),
            seed=int(seed),
            config=cfg,
            callbacks=[log],
        )
        experiment.run()
    seconds = time.perf_counter() - t0
    flight = greedy_flight(experiment, task, int(seed))
    record = {
        "algo": algo,
        "env_id": env_id,
        "env_kwargs": {k: (v if isinstance(v, (int, float, str, bool)) else repr(v)) for k, v in kw.items()},
        "seed": int(seed),
        "frames": int(experiment.total_frames),
        "seconds": round(seconds, 1),
        "env_form": "FleetTorchEnv" if batched else "PettingZooWrapper",
        "settings": {
            "frames_per_batch": frames_per_batch,
            "n_envs": n_envs,
            "minibatch_size": minibatch_size,
            "minibatch_iters": minibatch_iters,
            "lr": lr,
            "hidden": list(hidden),
            "gamma": 1.0,
            "reward_scale": reward_scale,
        },
        "policy_cost": flight.cost,
        "policy_feasible": flight.feasible,
        "policy_reason": flight.reason,
        "policy_return": flight.return_,
        "gap": flight.gap,
        "versions": {"benchmarl": benchmarl.__version__, "torchrl": torchrl.__version__, "torch": torch.__version__},
    }
    (out / "run.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    assert flight.waypoints is not None, "our fleet env reports the flown waypoints"
    np.save(out / "policy_waypoints.npy", flight.waypoints)
    return record
