"""``uavplan/UAVPath-v0``: one UAV places its waypoints one step at a time."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from uavplan_env.envs import _common as C
from uavplan_env.envs.config import EnvConfig, make_config
from uavplan_env.envs.core import SequentialPlanner
from uavplan_env.envs.info import cost_info
from uavplan_env.envs.observation import observation_bounds
from uavplan_env.envs.rendering import RENDER_FPS, RENDER_MODES, EnvRenderer

if TYPE_CHECKING:
    from uavplan_env.scenario import Scenario

RESET_OPTIONS = ("scenario",)


class SingleUAVBase(gym.Env):
    """Configuration and scenario handling shared by the two single-UAV envs (see their docstrings)."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": RENDER_FPS}

    def __init__(self, config: EnvConfig | dict | None = None, **kwargs: Any):
        self.config = cfg = make_config(config, kwargs, type(self).__name__)
        cfg.check_single(type(self).__name__)
        self.randomize = cfg.randomize
        self.difficulty = cfg.difficulty
        self._renderer = EnvRenderer(cfg.render_mode)
        self.render_mode = self._renderer.mode
        sc = C.resolve_scenario(
            cfg.scenario_or_default("single"), n_waypoints=cfg.n_waypoints, n_uav=1, what="scenario"
        )
        self.n_waypoints = int(sc.n_waypoints)
        low, high = observation_bounds(cfg.terrain_grid, cfg.n_threats)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._set_scenario(sc)

    @property
    def scenario(self) -> Scenario:
        """The ``Scenario`` in use (changes on ``reset`` when ``randomize=True`` or a scenario option is given)."""
        return self._scenario

    def _set_scenario(self, sc: Scenario) -> None:
        self._scenario = sc
        self.cost, self.problem, self._obs_builder = C.scenario_models(sc, self.config.layout, 1)
        self._goal = np.asarray(sc.goals, dtype=np.float64)[:1]  # (1, 3)
        self._start = np.asarray(sc.starts, dtype=np.float64)[:1]

    def _scenario_for_reset(self, options: dict[str, Any] | None) -> Scenario | None:
        """The new scenario a reset asks for, or None to keep the current one."""
        option = C.check_reset_options(options, RESET_OPTIONS).get("scenario")
        return C.scenario_for_reset(
            option, self.randomize, lambda: self.np_random, self.difficulty, self.n_waypoints, 1, self.config.kind
        )

    def _render_args(self) -> tuple[np.ndarray, np.ndarray | None]:
        """``(waypoints (1, K, 3), positions (1, 3) or None)`` of the current frame."""
        raise NotImplementedError

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:  # (gym.make's env checker warns about this call)
            return None
        return self._renderer.render(self._scenario, *self._render_args())

    def close(self) -> None:
        self._renderer.close()


class UAVPathEnv(SingleUAVBase):
    """One UAV plans its 3-D path waypoint by waypoint over terrain with radars and no-fly zones.

    ## Description

    The UAV flies from the scenario's start to its goal through ``K = n_waypoints`` waypoints,
    smoothed by the model's clamped cubic B-spline. Each step places the next waypoint; after the
    K-th the path closes at the goal and the episode ends. The flown path is scored by the one cost
    model, :class:`uavplan_env.PathCost` (length, height variation, turning, threat and collision
    terms), and the rewards are shaped so that the undiscounted return is exactly ``-f(path)``.

    ## Action Space

    ``Box(-1, 1, (3,), float32)``: a move relative to the *nominal* next waypoint, where the
    straight line from the current position ``p`` (the start, or the last waypoint) to the goal
    would put waypoint ``k`` (0-based)::

        w_k = clip(p + (goal - p) * (g[k+1] - g[k]) / (1 - g[k]) + a * max_move, lower_k, upper_k)

    with ``g`` the Greville abscissae of the model's clamped B-spline over start, K waypoints and
    goal (``uavplan_env.world.spline.greville(K + 2)``), ``max_move = move_scale * (map_upper -
    map_lower) / (K + 1)`` per axis (world units) and ``[lower_k, upper_k]`` the
    :class:`uavplan_env.PlanningProblem` box of waypoint ``k``. The action 0 keeps straight on;
    all-zero actions fly exactly ``PlanningProblem.straight_line()``. Actions outside [-1, 1] are
    clipped to it; NaN or infinite entries raise ``ValueError``; a wrong shape raises
    ``ValueError`` naming the expected shape ``(3,)``.

    ## Observation Space

    ``Box(low, high, (8 + G*G + 5*T,), float32)``, finite bounds (``G = terrain_grid``, ``T =
    n_threats``), documented field by field in :mod:`uavplan_env.envs.observation`: position in
    the map box, goal offset, fraction of waypoints placed, clearance above terrain, local terrain
    heights on a G x G grid around the UAV, and the T nearest threats (offset, top, radius, kind).

    ## Rewards

    ``Phi(k)`` is the cost of the path *completed* from the waypoints placed so far, the remaining
    ones on the straight segment to the goal at the Greville fractions (the path that zero actions
    from now on would fly). Step 1 pays ``-Phi(1)``, step ``k >= 2`` pays ``Phi(k-1) - Phi(k)``: the first
    reward states the cost of flying straight on, every later one the improvement of the
    completed path that this move made (a move into a radar or a peak is punished at once). The
    undiscounted return telescopes to ``-Phi(K) = -f(flown path)``; each reward is computed as
    ``-Phi(k) - G`` with ``G`` the float sum of the rewards paid so far, so the identity holds to
    one rounding (train with ``gamma = 1`` or report the undiscounted return).

    ## Starting State

    The UAV at the scenario's start, no waypoint placed. The scenario is fixed (``scenario``) unless
    ``randomize=True`` (a new procedural scenario of ``difficulty`` drawn from ``self.np_random`` at
    each ``reset``) or ``reset(options={"scenario": ...})`` swaps it; any other option key raises
    ``ValueError`` naming it and the allowed keys.

    ## Episode End

    Terminated after exactly ``K`` steps (the path closes at the goal); never truncated. Stepping
    after the end raises an error asking for ``reset()``.

    ## Info

    Flat and numeric by default (:mod:`uavplan_env.envs.info`), every step: ``cost`` (``Phi(k)``,
    the total cost of the completed path), ``cost_<term>`` for each term of
    ``uavplan_env.TERMS`` (before weights), ``feasible``, ``reason_code`` (bit mask of the violated
    ``uavplan_env.CATEGORIES``, 0 when feasible), ``is_success`` (True only on the last step of a
    feasible path), ``step`` (waypoints placed) and ``waypoints`` ``(K, 3)`` in world units, the
    completed path ``cost`` scores (on the last step the flown path:
    ``PathCost(env.unwrapped.scenario)(waypoints[None, None])`` re-scores it). ``info="rich"``
    adds ``cost_terms`` (term -> float) and ``reason`` ("" when feasible). ``reset`` returns an
    empty info.

    ## Arguments

    ```python
    gym.make("uavplan/UAVPath-v0", scenario="paper-single", n_waypoints=None, randomize=False,
             difficulty="easy", kind="mountain", move_scale=1.5, terrain_grid=5, terrain_spacing=0.06,
             n_threats=3, render_mode=None, info="flat")
    ```

    The fields of :class:`uavplan_env.envs.config.EnvConfig` (also accepted whole as
    ``config=EnvConfig(...)``), where their defaults and ranges are defined:

    * ``scenario``: a built-in name, a TOML path or a ``Scenario`` with one UAV.
    * ``n_waypoints``: waypoints per path (default: the scenario's); every scenario used later is
      copied with this count, so the spaces never change.
    * ``randomize``, ``difficulty``, ``kind``: draw a procedural scenario ("easy", "medium", "hard";
      of kind "mountain", "city", "suburb" or "ridge") on each reset, for generalisation studies.
    * ``move_scale``: the largest move per axis in nominal steps (> 0).
    * ``terrain_grid`` (odd), ``terrain_spacing`` (fraction of the x span), ``n_threats``: the
      observation layout.
    * ``render_mode``: ``"rgb_array"`` (uint8 H x W x 3 frame of the completed path) or ``"human"``
      (a matplotlib window when a display exists; nothing, silently, when headless).
    * ``info``: ``"flat"`` (numeric keys only) or ``"rich"`` (also ``cost_terms`` and ``reason``).

    ## Version History

    * v0: initial version.
    """

    def __init__(self, config: EnvConfig | dict | None = None, **kwargs: Any):
        super().__init__(config, **kwargs)
        self.move_scale = self.config.move_scale
        self.action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        self._done = True

    def _set_scenario(self, sc: Scenario) -> None:
        super()._set_scenario(sc)
        self._planner = SequentialPlanner(self.cost, self.problem, sc, 1, self.config.move_scale)

    def _observation(self) -> np.ndarray:
        p = self._planner
        return self._obs_builder.build(p.position[:, 0], self._goal, float(p.step_index[0]) / self.n_waypoints)[0]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=C.check_seed(seed))
        sc = self._scenario_for_reset(options)
        if sc is not None:
            self._set_scenario(sc)
        else:
            self._planner.reset()
        self._done = False
        if self.render_mode == "human":
            self.render()
        return self._observation(), {}

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._done:
            raise C.needs_reset(type(self).__name__)
        a = C.check_action(action, (3,))
        res, reward = self._planner.place(a[None, None, :])
        k = int(self._planner.step_index[0])
        terminated = k == self.n_waypoints
        info = cost_info(res, 0, rich=self.config.rich_info)
        info["is_success"] = bool(terminated and info["feasible"])
        info["step"] = k
        info["waypoints"] = self._planner.waypoints[0, 0].copy()
        if terminated and self.config.fly_check:
            from uavplan_env.flight import flight_info

            info.update(flight_info(self.scenario, self._planner.waypoints[0], rich=self.config.rich_info))
        self._done = terminated
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(reward[0, 0]), terminated, False, info

    def _render_args(self) -> tuple[np.ndarray, np.ndarray | None]:
        return self._planner.waypoints[0].copy(), self._planner.position[0].copy()
