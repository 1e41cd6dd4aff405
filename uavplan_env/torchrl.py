"""The batched fleet env as a TorchRL ``EnvBase``: the form BenchMARL and TorchRL's MARL examples consume.

The only module of ``uavplan_env`` that imports torch (and TorchRL, tensordict); import it
explicitly::

    from uavplan_env.torchrl import FleetTorchEnv
    env = FleetTorchEnv(num_envs=64, scenario="paper-three")
    td = env.rollout(10)                 # batch_size (64,) x 10 steps

:class:`FleetTorchEnv` wraps :class:`uavplan_env.envs.fleet_vector.FleetVectorEnv` (autoreset
``"Disabled"``: TorchRL resets ended copies through the ``"_reset"`` mask) with batch size
``(num_envs,)`` and one agent group, as TorchRL's ``VmasEnv``:

=============================  ==========================  ====================================
key                            shape                       meaning
=============================  ==========================  ====================================
``(group, "observation")``     ``(N, M, D)`` float32       each agent's observation
``"state"``                    ``(N, M * D)`` float32      the agents' observations concatenated
``(group, "action")``          ``(N, M, A)`` float32       in [-1, 1] (``A = 3``; one-shot 3K)
``(group, "reward")``          ``(N, M, 1)`` float32       the fleet env's per-agent rewards
``"done"``, ``"terminated"``,  ``(N, 1)`` bool             the copy's episode ended (terminated
``"truncated"``                                            after K steps, truncated at
                                                           ``max_cycles``)
=============================  ==========================  ====================================

With ``fleet_size`` (fleet size drawn per reset, :mod:`uavplan_env.envs.fleet_size`) the shapes stay
at the maximum M and the group also holds ``(group, "mask")`` ``(N, M)`` bool, True for the agents
that fly the copy's current episode (TorchRL's ``PettingZooWrapper(use_mask=True)`` key); a padded
agent reads a zero observation, gets reward 0 and its action is ignored (BenchMARL, which does not
read masks, sees padded agents as absorbing states).

``group`` is ``"uav"`` unless given; ``env.group_map`` is ``{group: ["uav_0", ...]}``. The
rewards are the fleet env's, so each copy's rewards summed over agents and steps are
``-(fleet cost)`` (to float32 rounding; the float64 values are the numpy env's).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from uavplan_env.envs.fleet_vector import FleetVectorEnv

__all__ = ["FleetTorchEnv"]


class FleetTorchEnv(EnvBase):
    """``num_envs`` fleets as one batched TorchRL env (batch size ``(num_envs,)``, one agent group).

    Args:
        num_envs: copies, >= 1.
        one_shot: the one-step variant (each agent sends its whole waypoint vector).
        max_cycles: None or an int >= 1: truncate episodes after that many steps.
        group: the agent group's name (``"uav"``).
        device: torch device of the tensors (the simulation itself runs in numpy).
        seed: if given, the env's seed (``set_seed``).
        **config: the fields of :class:`uavplan_env.envs.config.EnvConfig`.
    """

    batch_locked = True

    def __init__(
        self,
        num_envs: int = 1,
        one_shot: bool = False,
        max_cycles: int | None = None,
        group: str = "uav",
        device: Any = "cpu",
        seed: int | None = None,
        **config: Any,
    ):
        self.fleet = fleet = FleetVectorEnv(
            num_envs, one_shot=one_shot, max_cycles=max_cycles, autoreset_mode="Disabled", **config
        )
        super().__init__(batch_size=torch.Size([fleet.num_envs]), device=device)
        self.group = group
        self.group_map = {group: list(fleet.possible_agents)}
        n, m = fleet.num_envs, fleet.n_uav
        box = fleet.single_observation_spaces[fleet.possible_agents[0]]
        low, high = torch.as_tensor(box.low), torch.as_tensor(box.high)
        d, a = low.numel(), int(np.prod(fleet.action_shape))
        self.episode_length = fleet.episode_length
        self._masked = fleet.config.fleet_size is not None
        agent_obs: dict[str, Any] = {
            "observation": Bounded(
                low.expand(n, m, d).clone(),
                high.expand(n, m, d).clone(),
                (n, m, d),
                dtype=torch.float32,
                device=self.device,
            )
        }
        if self._masked:
            agent_obs["mask"] = Categorical(2, (n, m), dtype=torch.bool, device=self.device)
        self.observation_spec = Composite(
            {
                group: Composite(agent_obs, shape=(n, m), device=self.device),
                "state": Bounded(
                    low.repeat(m).expand(n, m * d).clone(),
                    high.repeat(m).expand(n, m * d).clone(),
                    (n, m * d),
                    dtype=torch.float32,
                    device=self.device,
                ),
            },
            shape=(n,),
            device=self.device,
        )
        self.action_spec = Composite(
            {
                group: Composite(
                    {"action": Bounded(-1.0, 1.0, (n, m, a), dtype=torch.float32, device=self.device)},
                    shape=(n, m),
                    device=self.device,
                )
            },
            shape=(n,),
            device=self.device,
        )
        self.reward_spec = Composite(
            {
                group: Composite(
                    {"reward": Unbounded((n, m, 1), dtype=torch.float32, device=self.device)},
                    shape=(n, m),
                    device=self.device,
                )
            },
            shape=(n,),
            device=self.device,
        )
        flag = Categorical(2, (n, 1), dtype=torch.bool, device=self.device)
        self.done_spec = Composite(
            {"done": flag.clone(), "terminated": flag.clone(), "truncated": flag.clone()},
            shape=(n,),
            device=self.device,
        )
        self._seed: int | None = None
        if seed is not None:
            self.set_seed(seed)

    @property
    def scenario(self) -> Any:
        """The ``Scenario`` every copy plays (``randomize=True``: none, see :attr:`scenarios`; a
        ValueError, since TorchRL's ``EnvBase.__getattr__`` would turn an AttributeError into a bare
        "no attribute")."""
        if self.fleet.config.randomize:
            raise ValueError("FleetTorchEnv(randomize=True): each copy plays its own scenario; use scenarios[i]")
        return self.fleet.scenario

    @property
    def scenarios(self) -> list[Any]:
        """Each copy's ``Scenario`` (``FleetVectorEnv.scenarios``)."""
        return self.fleet.scenarios

    def _out(self, obs: np.ndarray, extra: dict[str, torch.Tensor]) -> TensorDictBase:
        n = self.fleet.num_envs
        o = torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32))
        group: dict[str, torch.Tensor] = {"observation": o}
        if self._masked:
            group["mask"] = torch.from_numpy(self.fleet.mask)
        if "reward" in extra:
            group["reward"] = extra.pop("reward")
        return TensorDict(
            # the inner TensorDict on the env's device too: else the outer one moves each of its
            # tensors again (about 60 us of a 64-copy step)
            {
                self.group: TensorDict(group, batch_size=o.shape[:2], device=self.device),
                "state": o.reshape(n, -1),
                **extra,
            },
            batch_size=self.batch_size,
            device=self.device,
        )

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        n = self.fleet.num_envs
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():  # noqa: SIM118 (a TensorDict)
            mask = tensordict.get("_reset").reshape(n).cpu().numpy().astype(np.bool_)
        seed, self._seed = self._seed, None
        self.fleet.reset(seed=seed, options=None if mask is None else {"reset_mask": mask})
        false = torch.zeros((n, 1), dtype=torch.bool)
        obs = self.fleet.state().reshape(n, self.fleet.n_uav, -1)
        return self._out(obs, {"done": false, "terminated": false.clone(), "truncated": false.clone()})

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get((self.group, "action")).detach().cpu().numpy().astype(np.float64)
        obs, reward, term, trunc, _ = self.fleet.step_arrays(action, infos=False)  # TorchRL reads no infos
        t = torch.from_numpy(term[:, None].copy())
        u = torch.from_numpy(np.asarray(trunc)[:, None].copy())
        r = torch.from_numpy(reward[..., None].astype(np.float32))
        return self._out(obs, {"reward": r, "done": t | u, "terminated": t, "truncated": u})

    def _set_seed(self, seed: int | None) -> None:
        self._seed = None if seed is None else int(seed)  # used by the next reset
