"""The fleet env behind :mod:`uavplan_env.multi_uav_v0`: M UAVs plan their paths together."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from uavplan_env.envs import _common as C
from uavplan_env.envs.config import EnvConfig, make_config
from uavplan_env.envs.fleet_core import FleetWorld, check_max_cycles, check_one_shot
from uavplan_env.envs.rendering import RENDER_FPS, RENDER_MODES, EnvRenderer

if TYPE_CHECKING:
    from uavplan_env.cost import PathCost
    from uavplan_env.cost.problem import PlanningProblem
    from uavplan_env.scenario import Scenario

RESET_OPTIONS = ("scenario",)
# PettingZoo's api_test / parallel_api_test probe reset's signature with options={"options": 1}:
# that one key is accepted and ignored, every other unknown key raises
PROBE_OPTIONS = ("options",)


class FleetParallelEnv(ParallelEnv):
    """M UAVs (``uav_0 .. uav_{M-1}``) plan collision-free 3-D paths together (PettingZoo ``ParallelEnv``).

    ## Description

    The paper's collaborative planning: every UAV flies from its start to its goal through
    ``K = n_waypoints`` waypoints, and the fleet is scored by :class:`uavplan_env.PathCost`, whose
    collision term J_m compares the UAVs on the shared clock (constant speed) and is split between
    the UAVs involved (``CostResult.per_uav_total`` / ``per_uav_terms``). Sequential by default: all
    agents place their next waypoint simultaneously each step. ``one_shot=True`` is the one-step
    variant: each agent sends its whole normalised waypoint vector once.

    ## Action Space

    Per agent ``Box(-1, 1, (3,), float32)`` (sequential; decoded as in ``UAVPath-v0``: a move of at
    most ``move_scale`` nominal steps per axis from where the straight line to its goal would put
    its next waypoint, clipped to the problem box) or ``Box(-1, 1, (3K,), float32)`` (``one_shot``: that UAV's block of the
    fleet's ``PlanningProblem`` decision vector, mapped affinely onto its box). Every live agent
    must act each step. Out-of-range entries are clipped; NaN/inf raise ``ValueError``; a wrong
    shape raises ``ValueError`` naming the expected shape.

    ## Observation Space

    Per agent the single-UAV layout (:mod:`uavplan_env.envs.observation`) plus the offsets of the
    other ``M - 1`` UAVs, ``Box(low, high, (8 + G*G + 5*T + 3(M-1),), float32)``, finite bounds;
    with ``teammate_radius`` also ``M - 1`` visibility flags, with ``agent_id`` the agent's one-hot
    id (``M``) (:mod:`uavplan_env.envs.fleet_core`); with ``fleet_size`` the ``M - 1`` flags also
    mark absent teammates (flag 0, offset zeros).
    ``state()`` (``state_space``) is all agents' observations concatenated in agent order (zero
    rows for UAVs that do not fly this episode).

    ## Rewards

    Sequential: ``Phi_m(k)`` is UAV m's share of the cost of the fleet completed straight to the
    goals from the waypoints placed so far; agent m receives ``-Phi_m(1)`` on the first step and
    ``Phi_m(k-1) - Phi_m(k)`` afterwards, so its return is ``-Phi_m(K)`` and the SUM of the agents'
    undiscounted returns is ``-(fleet cost)`` of the flown paths. One-shot: agent m receives
    ``-per_uav_total[m]``, again summing to ``-(fleet cost)``. ``team_reward=True``: every agent
    receives the fleet's reward divided by ``M`` (the same sums). With ``fleet_size`` the fleet is
    the UAVs that fly this episode, scored alone (``PathCost(..., active=mask)``), and the team
    reward is divided by their number.

    ## Starting State

    Every UAV at its start. ``randomize=True`` draws a procedural M-UAV scenario of ``difficulty``
    per ``reset(seed=...)``; ``reset(options={"scenario": ...})`` swaps it. ``fleet_size`` (None, an
    int or ``(lo, hi)``, ``1 <= lo <= hi <= M``): each reset then draws from ``np_random`` (after the
    scenario) how many and which UAVs fly (:mod:`uavplan_env.envs.fleet_size`); ``agents`` is that
    subset, in scenario order, ``mask`` its ``(M,)`` bool form, and only those agents act,
    observe and are rewarded. Other keys raise
    ``ValueError`` naming the allowed ones, except ``"options"``, the key PettingZoo's own API
    checkers probe ``reset`` with (accepted and ignored).

    ## Episode End

    All agents terminate together after ``K`` steps (one step for ``one_shot``) and leave
    ``agents``; with ``max_cycles`` below that they are truncated together after ``max_cycles``
    steps (the return is then minus the cost of the fleet completed straight from the waypoints
    placed). Stepping after the end raises an error asking for ``reset()``.

    ## Info

    Per agent, every step, flat and numeric by default (:mod:`uavplan_env.envs.info`): ``cost``
    and ``cost_<term>`` of *its own* path (its shares of the completed fleet's terms, collision
    split between the pair involved), ``fleet_cost``, ``feasible`` / ``reason_code`` (the fleet's
    verdict), ``uav_feasible`` / ``uav_reason_code`` (its own path's verdict, separation counted
    for both UAVs of a pair), ``is_success`` (True on the last step of a feasible fleet),
    ``step`` and ``waypoints`` ``(K, 3)``, its completed (on the last step: flown) waypoints.
    ``info="rich"`` adds ``cost_terms``, ``reason`` and ``uav_reason``.

    ## Arguments

    ```python
    uavplan_env.multi_uav_v0.parallel_env(scenario="paper-three", n_waypoints=None, one_shot=False,
        randomize=False, difficulty="easy", kind="mountain", move_scale=1.5, terrain_grid=5, terrain_spacing=0.06,
        n_threats=3, render_mode=None, info="flat", teammate_radius=None, agent_id=False,
        team_reward=False, fleet_size=None, max_cycles=None)
    ```

    The fields of :class:`uavplan_env.envs.config.EnvConfig` (``scenario``: name, TOML path or
    ``Scenario``; the fleet size M is the scenario's, and procedural scenarios keep it), plus
    ``one_shot`` and ``max_cycles`` (None or an int >= 1; PettingZoo's ``max_cycles_test`` passes).
    ``uavplan_env.FleetVectorEnv`` is this env batched over copies (the same world,
    :class:`uavplan_env.envs.fleet_core.FleetWorld`).

    ## Version History

    * v0: initial version.
    """

    metadata = {
        "name": "multi_uav_v0",
        "render_modes": RENDER_MODES,
        "render_fps": RENDER_FPS,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        config: EnvConfig | dict | None = None,
        one_shot: bool = False,
        max_cycles: int | None = None,
        **kwargs: Any,
    ):
        self.config = cfg = make_config(config, kwargs, type(self).__name__)
        self.one_shot = check_one_shot(one_shot)
        self.randomize = cfg.randomize
        self.difficulty = cfg.difficulty
        self.move_scale = cfg.move_scale
        self._renderer = EnvRenderer(cfg.render_mode)
        self.render_mode = self._renderer.mode
        sc = C.resolve_scenario(
            cfg.scenario_or_default("fleet"), n_waypoints=cfg.n_waypoints, n_uav=None, what="scenario"
        )
        self._world = world = FleetWorld(cfg, self.one_shot, 1, sc)
        self.n_uav = world.n_uav
        self.n_waypoints = world.n_waypoints
        self.episode_length = world.episode_length
        self.max_cycles = check_max_cycles(max_cycles)
        self.possible_agents = [f"uav_{i}" for i in range(self.n_uav)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        low, high = world.low, world.high
        self._action_shape = world.action_shape
        self.observation_spaces = {a: spaces.Box(low, high, dtype=np.float32) for a in self.possible_agents}
        self.action_spaces = {
            a: spaces.Box(-1.0, 1.0, world.action_shape, dtype=np.float32) for a in self.possible_agents
        }
        self.state_space = spaces.Box(np.tile(low, self.n_uav), np.tile(high, self.n_uav), dtype=np.float32)
        self._last_obs: np.ndarray | None = None
        self._np_random: np.random.Generator | None = None
        self._flown: np.ndarray | None = None

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator (seeded by ``reset(seed=...)``), used only to draw procedural scenarios."""
        if self._np_random is None:
            self._np_random, _ = seeding.np_random()
        return self._np_random

    @property
    def scenario(self) -> Scenario:
        """The ``Scenario`` in use."""
        return self._world.scenario

    @property
    def cost(self) -> PathCost:
        """The scenario's ``PathCost``."""
        return self._world.cost

    @property
    def problem(self) -> PlanningProblem:
        """The scenario's ``PlanningProblem`` (scored by :attr:`cost`)."""
        return self._world.problem

    def _observations(self, obs: np.ndarray, agents: list[str]) -> dict[str, np.ndarray]:
        self._last_obs = obs
        return {a: obs[self._index[a]].copy() for a in agents}

    @property
    def mask(self) -> np.ndarray:
        """``(M,)`` bool: which of ``possible_agents`` fly this episode (all True without ``fleet_size``)."""
        active = self._world.active
        return np.ones(self.n_uav, dtype=np.bool_) if active is None else active[0].copy()

    def state(self) -> np.ndarray:
        """The global state (for centralised critics): the agents' latest observations, concatenated
        in agent order, ``state_space`` ``(M * D,)`` float32."""
        if self._last_obs is None:
            raise C.needs_reset(type(self).__name__)
        return self._last_obs.reshape(-1).copy()

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        seed = C.check_seed(seed)
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        option = C.check_reset_options(options, RESET_OPTIONS, PROBE_OPTIONS).get("scenario")
        sc = C.scenario_for_reset(
            option,
            self.randomize,
            lambda: self.np_random,
            self.difficulty,
            self.n_waypoints,
            self.n_uav,
            self.config.kind,
        )
        if sc is not None:
            self._world.set_scenario(sc)
        w = self._world
        active = w.sizer.draw([self.np_random]) if w.sizer.enabled else None  # after the scenario's draw
        w.reset(active=active)
        self.agents = [a for a, on in zip(self.possible_agents, self.mask, strict=True) if on]
        self._flown = None
        if self.render_mode == "human":
            self.render()
        return self._observations(w.start_observations()[0], self.agents), {a: {} for a in self.agents}

    def _joint_action(self, actions: dict) -> np.ndarray:
        if not isinstance(actions, dict):
            raise C.ArgumentError(
                f"actions must be a dict agent -> array of shape {self._action_shape}, got {type(actions).__name__}"
            )
        missing = [a for a in self.agents if a not in actions]
        extra = [a for a in actions if a not in self.agents]
        if missing or extra:
            raise C.ArgumentError(
                f"actions must hold exactly one entry per live agent {self.agents}; missing {missing}, unexpected {extra}"
            )
        joint = np.zeros((self.n_uav, *self._action_shape))  # absent UAVs (fleet_size): ignored
        for a in self.agents:
            joint[self._index[a]] = C.check_action(actions[a], self._action_shape, f"actions[{a!r}]")
        return joint

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]]:
        if not self.agents:
            raise C.needs_reset(type(self).__name__)
        live = self.agents
        a = self._joint_action(actions)  # (M, 3) or (M, 3K)
        obs, reward, res, step, flown = self._world.step(a[None])
        done = bool(step[0] == self.episode_length)
        truncated = not done and self.max_cycles is not None and int(step[0]) >= self.max_cycles
        self._flown = flown[0]
        arrays = self._world.infos(res, step, flown, np.array([done]))
        infos = {agent: agent_info(arrays, 0, self._index[agent]) for agent in live}
        if done and self.config.fly_check:  # the fleet flies; every agent gets the fleet's verdict
            from uavplan_env.flight import flight_info

            idx = np.flatnonzero(self.mask)  # with fleet_size: the UAVs that flew, alone
            flight = flight_info(self.scenario.subfleet(idx), flown[0][idx], rich=self.config.rich_info)
            for agent in live:
                infos[agent].update(flight)
        rewards = {agent: float(reward[0, self._index[agent]]) for agent in live}
        terminations = {a: done for a in live}
        truncations = {a: truncated for a in live}
        if done or truncated:
            self.agents = []
        observations = self._observations(obs[0], live)
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        w = self._world
        positions = None if self.one_shot else w.planner.position[0].copy()
        if self._flown is not None:
            wp = self._flown
        elif self.one_shot:
            wp = w.problem.straight_line()  # before the step: the straight reference
        else:
            wp = w.planner.waypoints[0]
        return self._renderer.render(w.scenario, np.array(wp), positions, None if w.active is None else w.active[0])

    def close(self) -> None:
        self._renderer.close()


def agent_info(arrays: dict[str, Any], b: int, i: int) -> dict[str, Any]:
    """Agent ``i``'s info of copy ``b`` as fresh Python objects, from :meth:`FleetWorld.infos` arrays."""
    out: dict[str, Any] = {}
    for key, v in arrays.items():
        if key == "cost_terms":
            out[key] = {t: float(x[b, i]) for t, x in v.items()}
        elif key == "waypoints":
            out[key] = np.array(v[b, i], dtype=np.float64)
        elif v.dtype.kind in "US":
            out[key] = str(v[b, i])
        else:
            out[key] = v[b, i].item()  # float, bool or int
    return out
