"""The PettingZoo fleet env for stable-baselines3 (shared policy) and for batched search.

Shared-policy PPO through SuperSuit: every UAV is one sub-env of an SB3 vector env, all acting
with the same policy on their own observations (which include the other UAVs' offsets). The
recipe is SuperSuit's ``pettingzoo_env_to_vec_env_v1`` (one ``MarkovVectorEnv`` per fleet copy),
then the two parts of ``concat_vec_envs_v1(..., num_cpus=0, base_class="stable_baselines3")``:
``ConcatVecEnv`` and ``SB3VecEnvWrapper``. We call those two ourselves because
``concat_vec_envs_v1`` clones ONE env into every copy with cloudpickle, which would give each copy
its own Monitor file handle and its own copy of the evaluation ledger; building the copies from a
factory keeps one shared ledger.

SuperSuit's known defects and what they do here:

* ``PPO(seed=...)`` crashes on its vector env (SB3 calls ``env.seed``, which ``ConcatVecEnv``
  lacks). We pass ``seed=None`` to SB3, call ``set_random_seed(seed)`` before building the model,
  and seed the fleet copies through ``reset(seed=seed)`` (copy ``i`` gets ``seed + i``) before
  ``learn``; SB3's own later ``reset()`` passes no seed and keeps those streams.
* Timeouts count as terminal (``SB3VecEnvWrapper`` folds ``truncated`` into ``done`` and drops
  ``TimeLimit.truncated``), so SB3 would not bootstrap the value at a time limit. Our fleet
  episodes (by default, without ``max_cycles``) *terminate* after exactly ``n_waypoints`` steps (one for the
  one-shot variant), which is the true end of the path, so treating the end as terminal is
  correct and the defect changes nothing. It would bias the value targets with a ``max_cycles``
  shorter than the episode; :class:`FleetSB3VecEnv` marks those steps ``TimeLimit.truncated``.
* Rewards pass through SuperSuit as float32: the learner sees rewards rounded to ~1e-7 relative;
  every reported number (Monitor file, ledger, re-score) is taken before that, in float64.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper

from uavplan_env.errors import EnvConfigError
from uavplan_env.registration import FLEET

__all__ = ["FleetMonitor", "FleetOneShotVector", "FleetSB3VecEnv", "vec_env_from_factories"]


class FleetMonitor(BaseParallelWrapper):
    """Writes one SB3-Monitor-format row per fleet episode: ``r`` = fleet return (= -fleet cost), ``l``, ``t``."""

    def __init__(self, env, filename: str | Path, env_id: str = "") -> None:
        from stable_baselines3.common.monitor import ResultsWriter

        super().__init__(env)
        self.t0 = time.time()
        self.writer = ResultsWriter(str(filename), header={"t_start": self.t0, "env_id": env_id})
        self._ret, self._len = 0.0, 0

    def reset(self, seed=None, options=None):
        self._ret, self._len = 0.0, 0
        return self.env.reset(seed=seed, options=options)

    def step(self, actions):
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        self._ret += float(sum(rewards.values()))
        self._len += 1
        if not self.env.agents:
            self.writer.write_row({"r": round(self._ret, 6), "l": self._len, "t": round(time.time() - self.t0, 6)})
            self._ret, self._len = 0.0, 0
        return obs, rewards, terms, truncs, infos

    def close(self):
        self.writer.close()
        return self.env.close()


def vec_env_from_factories(factories: list[Callable[[], Any]], seed: int | None):
    """SuperSuit's pettingzoo_env_to_vec_env_v1 per copy + ConcatVecEnv + SB3VecEnvWrapper (+ VecMonitor)."""
    import supersuit as ss
    from stable_baselines3.common.vec_env import VecMonitor
    from supersuit.vector import ConcatVecEnv
    from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

    vec = ConcatVecEnv([lambda f=f: ss.pettingzoo_env_to_vec_env_v1(f()) for f in factories])
    if seed is not None:
        vec.reset(seed=int(seed))  # the seeding that PPO(seed=...) cannot do on this vector env

    class _SB3Wrapper(SB3VecEnvWrapper):
        def get_attr(self, attr_name, indices=None):
            # ConcatVecEnv cannot answer get_attr("render_mode"), so every SB3 wrapper on top would
            # warn that it is undefined; it is the fleet env's own render_mode (None here)
            if attr_name == "render_mode":
                return [self.render_mode] * self.num_envs
            return super().get_attr(attr_name, indices)

    return VecMonitor(_SB3Wrapper(vec))  # VecMonitor: per-UAV episode stats for SB3's logger


class FleetOneShotVector(gym.vector.VectorEnv):
    """``n`` copies of the one-shot fleet env scored with ONE batched ``PathCost`` call per step.

    The joint action ``(n, n_uav * 3K)`` is the concatenation of the agents' one-shot actions in
    ``possible_agents`` order (the fleet's ``PlanningProblem`` layout), decoded by the env
    package's public ``uavplan_env.envs.core.OneShotDecoder`` (the documented affine map onto the
    ``PlanningProblem`` box) and scored by ``PathCost``; the reward is ``-(fleet cost)``, exactly
    the sum of the agents' rewards in ``FleetParallelEnv(one_shot=True)`` (cross-checked in
    ``tests/test_rl_agents.py``). Every step ends every copy's episode (``SameStep`` autoreset:
    the next step scores a fresh batch). ``info``: ``waypoints`` ``(n, n_uav, K, 3)``,
    ``feasible`` ``(n,)``, ``cost`` ``(n,)``.
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int, env_kwargs: dict[str, Any] | None = None) -> None:
        from gymnasium import spaces

        import uavplan_env as ue
        from uavplan_env.envs.core import OneShotDecoder
        from uavplan_env.registration import make

        self._env = make(FLEET.oneshot, **(env_kwargs or {}))  # observations and the scenario
        self.num_envs = int(num_envs)
        self.scenario = self._env.scenario
        agent = self._env.possible_agents[0]
        problem = ue.PlanningProblem(self.scenario, encoding="free")  # the one-shot env acts in x, y, z
        self._decoder = OneShotDecoder(problem)
        self._cost = ue.PathCost(self.scenario)
        self._dim = int(problem.dim)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self._dim,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (self.num_envs, self._dim), dtype=np.float32)
        self.single_observation_space = self._env.observation_space(agent)
        from gymnasium.vector.utils import batch_space

        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._obs = None

    def reset(self, *, seed=None, options=None):
        obs, _ = self._env.reset(seed=seed, options=options)
        self._obs = np.repeat(obs[self._env.possible_agents[0]][None], self.num_envs, axis=0)
        return self._obs.copy(), {}

    def step(self, actions):
        A = np.asarray(actions, dtype=np.float64)
        if A.shape != (self.num_envs, self._dim):
            raise ValueError(f"actions must have shape ({self.num_envs}, {self._dim}), got {A.shape}")
        if not np.isfinite(A).all():
            raise ValueError("actions contain NaN or infinite values")
        wp = self._decoder.waypoints(np.clip(A, -1.0, 1.0))  # (n, M, K, 3)
        res = self._cost(wp)
        total = np.asarray(res.total, dtype=np.float64)
        done = np.ones(self.num_envs, dtype=bool)
        info = {"waypoints": np.array(wp), "feasible": np.asarray(res.feasible, dtype=bool), "cost": total.copy()}
        return self._obs.copy(), -total, done, np.zeros(self.num_envs, dtype=bool), info

    def close(self, **kwargs):
        self._env.close()


def _sb3_vec_env_base():
    from stable_baselines3.common.vec_env import VecEnv

    return VecEnv


class FleetSB3VecEnv(_sb3_vec_env_base()):  # type: ignore[misc]
    """The batched fleet env as an SB3 ``VecEnv`` for one policy shared by the UAVs (no SuperSuit needed).

    What SuperSuit's ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` build from ``N``
    PettingZoo envs, but over ONE :class:`uavplan_env.FleetVectorEnv` (one cost call per step):
    sub-env ``i * M + j`` is UAV ``j`` of fleet copy ``i`` (``num_envs = N * M``), with that agent's
    observation ``(D,)``, action ``(A,)`` and reward (its share, or the team reward: the fleet env's
    rewards). All UAVs of a copy end together and the copy is reset in the same step
    (``SameStep``), so an ended sub-env's info holds ``terminal_observation`` (SB3's convention) and,
    for every UAV, the fleet env's flat info of that last step (``fleet_cost``, ``feasible``,
    ``is_success``, ...); other steps' infos are empty dicts (SB3 wants a list of ``N * M`` dicts:
    that list is the only per-sub-env Python work, and it is filled only at episode ends).
    ``TimeLimit.truncated`` marks the ``max_cycles`` truncations so SB3 bootstraps them.
    ``fleet_size`` is refused: an SB3 ``VecEnv`` has no per-agent mask, so PPO would learn from the
    padded agents' rows (``FleetVectorEnv`` and ``FleetTorchEnv`` carry the mask).

    Args:
        num_fleets: ``N``, fleet copies (>= 1).
        env_kwargs: keyword arguments of ``FleetVectorEnv`` (``one_shot``, ``max_cycles`` and the
            ``EnvConfig`` fields).
    """

    def __init__(self, num_fleets: int, env_kwargs: dict[str, Any] | None = None) -> None:
        from uavplan_env.envs.fleet_vector import FleetVectorEnv

        self.fleet = FleetVectorEnv(num_fleets, autoreset_mode="SameStep", **(env_kwargs or {}))
        if self.fleet.config.fleet_size is not None:
            raise EnvConfigError(
                "FleetSB3VecEnv: fleet_size is not supported (an SB3 VecEnv has no per-agent mask, so PPO "
                "would learn from the padded agents' rows); use FleetVectorEnv or "
                "uavplan_env.torchrl.FleetTorchEnv, which carry the mask"
            )
        agent = self.fleet.possible_agents[0]
        self.n_uav = self.fleet.n_uav
        self.render_mode = None
        super().__init__(
            self.fleet.num_envs * self.n_uav,
            self.fleet.single_observation_spaces[agent],
            self.fleet.single_action_spaces[agent],
        )
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if getattr(self, "_seeds", None) else None
        self.fleet.reset(seed=seed)
        self._reset_seeds()
        return self.fleet.state().reshape(self.num_envs, -1)  # (N, M*D) -> (N*M, D)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        a = self._actions.reshape(self.fleet.num_envs, self.n_uav, -1)
        self._actions = None
        obs, reward, term, trunc, info = self.fleet.step_arrays(a)
        m = self.n_uav
        ended = term | trunc
        dones = np.repeat(ended, m)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if ended.any():
            final = info["final_obs"].reshape(self.num_envs, -1)
            keys = [k for k in info if k not in ("final_obs", "cost_terms")]
            for row in np.flatnonzero(dones):
                c, u = divmod(int(row), m)
                d = {k: info[k][c, u] for k in keys}
                d["terminal_observation"] = final[row].copy()
                d["TimeLimit.truncated"] = bool(trunc[c])
                infos[row] = d
        return (obs.reshape(self.num_envs, -1).copy(), reward.reshape(-1).astype(np.float32), dones, infos)

    def close(self) -> None:
        self.fleet.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [
            getattr(self, attr_name) if attr_name == "render_mode" else getattr(self.fleet, attr_name)
            for _ in self._get_indices(indices)
        ]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"FleetSB3VecEnv: the sub-envs are one batched fleet env; cannot set {attr_name!r}")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise AttributeError(f"FleetSB3VecEnv: the sub-envs are one batched fleet env; no per-env {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
