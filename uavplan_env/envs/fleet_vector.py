"""``num_envs`` fleets stepped together: the batched form of the PettingZoo fleet env.

:class:`FleetVectorEnv` is :class:`uavplan_env.envs.fleet.FleetParallelEnv` over ``num_envs``
copies with ONE batched ``PathCost`` call per step (``randomize=True``: one per copy; both are layers over
:class:`uavplan_env.envs.fleet_core.FleetWorld`), in numpy. Copy ``i`` of ``FleetVectorEnv(N,
**kw)`` gives, for the same actions, exactly the observations, rewards, flags and infos of a
``FleetParallelEnv(**kw)`` (``tests/test_env_fleet_vector.py``). The batched clients are layers
over this one: :class:`uavplan_env.torchrl.FleetTorchEnv` (TorchRL / BenchMARL) and
``baselines.rl.supersuit_fleet.FleetSB3VecEnv`` (SB3, one policy shared by the UAVs).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from uavplan_env._arrays import short
from uavplan_env.envs import _common as C
from uavplan_env.envs.config import EnvConfig, EnvConfigError, make_config
from uavplan_env.envs.fleet_copies import FleetCopies
from uavplan_env.envs.fleet_core import FleetWorld, check_max_cycles, check_one_shot

__all__ = ["AUTORESET_MODES", "MAX_NUM_ENVS", "FleetVectorEnv"]

#: ``"SameStep"``: a copy whose episode ends is reset inside that ``step`` (its last observation in
#: ``infos[agent]["final_obs"]``); ``"Disabled"``: ended copies wait for ``reset(options={"reset_mask": m})``
AUTORESET_MODES = ("SameStep", "Disabled")
RESET_OPTIONS = ("reset_mask",)
#: most fleet copies of one FleetVectorEnv: every step scores them in one cost call, whose
#: temporaries grow with num_envs x M x n_samples (10**7 copies ran out of memory)
MAX_NUM_ENVS = 65_536
#: ``(obs (N, M, D), reward (N, M), terminated (N,), truncated (N,), info {key: array})``
StepArrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]


class FleetVectorEnv:
    """``num_envs`` copies of the M-UAV fleet env, every step scored by one batched cost call.

    ## Spaces

    Agents ``uav_0 .. uav_{M-1}`` (``possible_agents``; every agent acts in every copy each step).
    ``single_observation_spaces[agent]`` / ``single_action_spaces[agent]`` are the PettingZoo
    env's per-agent boxes; ``observation_spaces[agent]`` ``(num_envs, D)`` and
    ``action_spaces[agent]`` ``(num_envs, A)`` their batches (``A = 3``, one-shot ``3K``).
    ``state()`` is ``(num_envs, M * D)``.

    ## Step

    ``step(actions)``: ``actions`` a dict ``agent -> (num_envs, A)`` or one array
    ``(num_envs, M, A)`` (agents in ``possible_agents`` order), clipped to [-1, 1]; NaN/inf or a
    wrong shape raise ``ValueError``. Returns ``(obs, rewards, terminations, truncations,
    infos)``: ``obs[agent]`` ``(num_envs, D)`` float32, ``rewards[agent]`` ``(num_envs,)`` float64,
    the flags ``(num_envs,)`` bool, ``infos[agent][key]`` ``(num_envs,)`` for each flat info key
    of the PettingZoo env (``waypoints``: ``(num_envs, K, 3)``). Rewards and infos are those of the
    PettingZoo env, so every copy's fleet return is ``-(fleet cost)`` of its flown paths.

    ## Fleet size (``fleet_size``)

    Each copy draws its fleet at every reset (autoreset included) from its own generator
    (:attr:`copy_generators`; ``reset(seed=s)`` seeds copy ``i`` with ``s + i``, as the PettingZoo
    env seeded with ``s + i`` draws). Shapes stay ``(num_envs, M, ...)``; padded agents (UAVs not
    flying) read zero observations, get reward 0 and their actions are ignored. :attr:`mask`
    ``(num_envs, M)`` bool; ``infos[agent]["mask"]`` ``(num_envs,)`` (reset and step; in
    :meth:`step_arrays` ``info["mask"]`` ``(num_envs, M)``) is the mask of the returned
    observations; under ``SameStep`` ``final_mask`` (beside ``final_obs``) is the fleet of the
    episode that just ended, whose rewards this step returns.

    ## Episode ends and autoreset

    A copy terminates after ``K`` steps (one-shot: 1) and is truncated after ``max_cycles`` steps
    if that comes first. ``autoreset_mode="SameStep"`` (default): the ending copies are reset in
    the same call, ``obs`` holds their first observation of the next episode and
    ``infos[agent]["final_obs"]`` ``(num_envs, D)`` the last one of the ended episode (rows of
    copies that did not end repeat ``obs``); so every call scores ``num_envs`` fleets.
    ``"Disabled"``: ended copies must be reset with ``reset(options={"reset_mask": mask})``
    (``mask`` ``(num_envs,)`` bool) before the next ``step`` (TorchRL's convention).

    ## Arguments

    ``num_envs`` >= 1, ``one_shot``, ``max_cycles`` (None or an int >= 1), ``autoreset_mode``
    and the fields of :class:`uavplan_env.envs.config.EnvConfig` (``render_mode`` must be None).
    ``randomize=True``: each copy draws its own procedural scenario at every reset (autoreset
    included) from its generator (:attr:`copy_generators`), so the copies no longer share one
    cost model: each step makes one cost call PER COPY (:class:`uavplan_env.envs.fleet_copies.
    FleetCopies`), as the single-UAV vector envs do; :attr:`scenarios` lists them (``scenario``
    then raises).
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "multi_uav_vector_v0", "render_modes": [None]}

    def __init__(
        self,
        num_envs: int,
        one_shot: bool = False,
        config: EnvConfig | dict | None = None,
        max_cycles: int | None = None,
        autoreset_mode: str = "SameStep",
        **kwargs: Any,
    ):
        if (
            isinstance(num_envs, (bool, np.bool_))
            or not isinstance(num_envs, (int, np.integer))
            or not 1 <= num_envs <= MAX_NUM_ENVS
        ):
            raise EnvConfigError(
                f"num_envs must be an int in [1, {MAX_NUM_ENVS}] (MAX_NUM_ENVS), got {short(num_envs)}"
            )
        self.num_envs = n = int(num_envs)
        self.config = cfg = make_config(config, kwargs, type(self).__name__)
        cfg.check_not_batched(type(self).__name__)
        if cfg.render_mode is not None:
            raise EnvConfigError(f"FleetVectorEnv: render_mode must be None, got {cfg.render_mode!r}")
        if autoreset_mode not in AUTORESET_MODES:
            raise EnvConfigError(f"autoreset_mode must be one of {AUTORESET_MODES}, got {autoreset_mode!r}")
        self.autoreset_mode = autoreset_mode
        self.one_shot = check_one_shot(one_shot)
        self.max_cycles = check_max_cycles(max_cycles)
        sc = C.resolve_scenario(
            cfg.scenario_or_default("fleet"), n_waypoints=cfg.n_waypoints, n_uav=None, what="scenario"
        )
        # randomize: a scenario per copy, hence a world (cost model, cost call) per copy
        self._world = world = (FleetCopies if cfg.randomize else FleetWorld)(cfg, self.one_shot, n, sc)
        self.n_uav = m = world.n_uav
        self.n_waypoints = world.n_waypoints
        self.episode_length = world.episode_length
        self.possible_agents = [f"uav_{i}" for i in range(m)]
        self.agents = list(self.possible_agents)
        self.action_shape = world.action_shape
        box = spaces.Box(world.low, world.high, dtype=np.float32)
        act = spaces.Box(-1.0, 1.0, world.action_shape, dtype=np.float32)
        self.single_observation_spaces = {a: box for a in self.possible_agents}
        self.single_action_spaces = {a: act for a in self.possible_agents}
        self.observation_spaces = {
            a: spaces.Box(np.tile(world.low, (n, 1)), np.tile(world.high, (n, 1)), dtype=np.float32)
            for a in self.possible_agents
        }
        self.action_spaces = {
            a: spaces.Box(-1.0, 1.0, (n, *world.action_shape), dtype=np.float32) for a in self.possible_agents
        }
        self.single_state_space = spaces.Box(np.tile(world.low, m), np.tile(world.high, m), dtype=np.float32)
        self._obs = np.zeros((n, m, world.obs_size), dtype=np.float32)
        self._live = np.zeros(n, dtype=np.bool_)  # between a reset and the episode's end
        self._np_random: np.random.Generator | None = None
        self._copy_rngs: list[np.random.Generator] | None = None  # fleet_size: copy i's draws

    @property
    def scenario(self) -> Any:
        """The ``Scenario`` every copy plays (with ``randomize=True`` there is none: see :attr:`scenarios`)."""
        if isinstance(self._world, FleetCopies):
            raise AttributeError("FleetVectorEnv(randomize=True): each copy plays its own scenario; use scenarios[i]")
        return self._world.scenario

    @property
    def scenarios(self) -> list[Any]:
        """Each copy's ``Scenario`` (one shared object without ``randomize``)."""
        w = self._world
        return w.scenarios if isinstance(w, FleetCopies) else [w.scenario] * self.num_envs

    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator (seeded by ``reset(seed=...)``); the fleet env draws nothing from it
        without ``randomize``, kept for the Gymnasium convention."""
        if self._np_random is None:
            self._np_random, _ = seeding.np_random()
        return self._np_random

    @property
    def copy_generators(self) -> list[np.random.Generator]:
        """The generators of the copies' draws (``randomize`` scenarios, then ``fleet_size`` fleets):
        ``reset(seed=s)`` seeds copy ``i``'s with ``s + i``, so copy ``i`` draws what
        ``multi_uav_v0.parallel_env`` seeded with ``s + i`` draws (Gymnasium's vector-env seeding)."""
        if self._copy_rngs is None:
            self._copy_rngs = [seeding.np_random()[0] for _ in range(self.num_envs)]
        return self._copy_rngs

    @property
    def mask(self) -> np.ndarray:
        """``(num_envs, M)`` bool: which agents fly in each copy's current episode (``fleet_size``;
        all True without it)."""
        active = self._world.active
        return np.ones((self.num_envs, self.n_uav), dtype=np.bool_) if active is None else active.copy()

    def _reset_rows(self, rows: Any) -> None:
        """Reset copies ``rows`` (a slice or an index array): draw their scenarios (``randomize``)
        and fleets (``fleet_size``) from their generators, in the PettingZoo env's order, and put
        them at their starts."""
        w = self._world
        picked = np.arange(self.num_envs)[rows]
        if isinstance(w, FleetCopies):
            cfg, gens = self.config, self.copy_generators
            for i in picked:

                def rng(g: np.random.Generator = gens[i]) -> np.random.Generator:
                    return g

                sc = C.scenario_for_reset(None, True, rng, cfg.difficulty, self.n_waypoints, self.n_uav, cfg.kind)
                w.set_scenario(int(i), sc)
        active = w.sizer.draw([self.copy_generators[i] for i in picked]) if w.sizer.enabled else None
        w.reset(rows, active)
        self._obs[rows] = w.start_observations(rows)

    @property
    def step_index(self) -> np.ndarray:
        """``(num_envs,)`` steps taken in each copy's current episode."""
        return self._world.step_index.copy()

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def state(self) -> np.ndarray:
        """``(num_envs, M * D)`` float32: each copy's agents' observations concatenated in agent order."""
        return self._obs.reshape(self.num_envs, -1).copy()

    def _split(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        return {a: obs[:, i].copy() for i, a in enumerate(self.possible_agents)}

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Reset every copy (or only ``options["reset_mask"]``'s); returns ``(obs, infos)`` of all copies."""
        seed = C.check_seed(seed)
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
            if self._world.sizer.enabled or self.config.randomize:
                self._copy_rngs = [seeding.np_random(seed + i)[0] for i in range(self.num_envs)]
        mask = C.check_reset_options(options, RESET_OPTIONS).get("reset_mask")
        if mask is None:
            rows: Any = slice(None)
        else:
            m = np.asarray(mask)
            if m.shape != (self.num_envs,) or m.dtype != np.bool_:
                raise C.ArgumentError(
                    f"options['reset_mask'] must be a bool array of shape ({self.num_envs},), got {m.dtype} {m.shape}"
                )
            rows = np.flatnonzero(m)
        self._reset_rows(rows)
        self._live[rows] = True
        active = self._world.active
        if active is None:
            return self._split(self._obs), {a: {} for a in self.possible_agents}
        return self._split(self._obs), {a: {"mask": active[:, i].copy()} for i, a in enumerate(self.possible_agents)}

    def _joint_action(self, actions: Any) -> np.ndarray:
        shape = (self.num_envs, *self.action_shape)
        if isinstance(actions, dict):
            missing = [a for a in self.possible_agents if a not in actions]
            extra = [a for a in actions if a not in self.possible_agents]
            if missing or extra:
                raise C.ArgumentError(
                    f"actions must hold one entry per agent {self.possible_agents}; "
                    f"missing {missing}, unexpected {extra}"
                )
            return np.stack(
                [C.check_action(actions[a], shape, f"actions[{a!r}]") for a in self.possible_agents], axis=1
            )
        return C.check_action(actions, (self.num_envs, self.n_uav, *self.action_shape), "actions")

    def step(self, actions: Any) -> tuple[dict, dict, dict, dict, dict]:
        obs, reward, terminated, truncated, arrays = self._step_joint(self._joint_action(actions))
        agents = self.possible_agents
        infos: dict[str, dict[str, Any]] = {a: {} for a in agents}
        for key, v in arrays.items():
            for i, agent in enumerate(agents):
                infos[agent][key] = {t: x[:, i] for t, x in v.items()} if key == "cost_terms" else v[:, i]
        rewards = {agent: reward[:, i] for i, agent in enumerate(agents)}
        terms = {agent: terminated.copy() for agent in agents}
        truncs = {agent: truncated.copy() for agent in agents}
        return self._split(obs), rewards, terms, truncs, infos

    def step_arrays(self, actions: Any, infos: bool = True) -> StepArrays:
        """The array form of :meth:`step` for batched clients: ``actions`` ``(num_envs, M, A)`` ->
        ``(obs (N, M, D), reward (N, M), terminated (N,), truncated (N,), info)`` with ``info`` the
        info arrays ``{key: (N, M)}`` (``waypoints`` ``(N, M, K, 3)``; under ``SameStep`` also
        ``final_obs`` ``(N, M, D)``). ``obs`` is the env's own buffer: copy it to keep it.
        ``infos=False``: a client that reads no infos (TorchRL's ``FleetTorchEnv``) skips building
        them; ``info`` then holds only ``final_obs``, ``final_mask`` and ``mask`` where they apply."""
        a = C.check_action(actions, (self.num_envs, self.n_uav, *self.action_shape), "actions")
        return self._step_joint(a, infos)

    def _step_joint(self, a: np.ndarray, infos: bool = True) -> StepArrays:
        if not self._live.all():
            idle = np.flatnonzero(~self._live)
            raise C.NotResetError(
                f"FleetVectorEnv: copies {idle[:8].tolist()} have ended (or were never reset); "
                "call reset() (or reset(options={'reset_mask': mask})) before step()"
            )
        w = self._world
        obs, reward, res, step, flown = w.step(a)
        terminated = step == self.episode_length
        truncated = (
            ~terminated & (step >= self.max_cycles) if self.max_cycles is not None else np.zeros_like(terminated)
        )
        arrays = w.infos(res, step, flown, terminated) if infos else {}
        ended = terminated | truncated
        self._obs = obs
        if ended.any():
            if self.autoreset_mode == "SameStep":
                arrays["final_obs"] = obs.copy()
                if w.active is not None:
                    arrays["final_mask"] = w.active.copy()
                self._reset_rows(np.flatnonzero(ended))
            else:
                self._live[ended] = False
        if w.active is not None:
            arrays["mask"] = w.active.copy()
        return obs, reward, terminated, truncated, arrays

    def close(self) -> None:
        """Nothing to release (kept for the env protocol)."""
