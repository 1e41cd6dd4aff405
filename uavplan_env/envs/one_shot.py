"""``uavplan/UAVPathOneShot-v0``: one step, one whole path, one cost evaluation."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from uavplan_env.envs import _common as C
from uavplan_env.envs.config import EnvConfig
from uavplan_env.envs.core import OneShotDecoder
from uavplan_env.envs.info import cost_info
from uavplan_env.envs.single_uav import SingleUAVBase

if TYPE_CHECKING:
    from uavplan_env.scenario import Scenario


class UAVPathOneShotEnv(SingleUAVBase):
    """One UAV chooses its whole 3-D path in a single step (a contextual bandit).

    ## Description

    The same planning problem as ``uavplan/UAVPath-v0``, posed the way a metaheuristic sees it:
    the action is the whole normalised decision vector of :class:`uavplan_env.PlanningProblem`,
    the reward is minus its cost, and the episode ends. One step is one cost evaluation, so RL
    agents and optimizers can be compared at equal budgets.

    ## Action Space

    ``Box(-1, 1, (3K,), float32)`` with ``K = n_waypoints``, mapped affinely onto the problem's
    box, ``X = lower + (a + 1) / 2 * (upper - lower)``, then decoded by
    ``PlanningProblem.decode`` into ``K`` waypoints (the action 0 is the centre of the box).
    Actions outside [-1, 1] are clipped; NaN or infinite entries raise ``ValueError``; a wrong
    shape raises ``ValueError`` naming the expected shape ``(3K,)``.

    ## Observation Space

    The layout of ``UAVPath-v0`` (:mod:`uavplan_env.envs.observation`), describing the start (the
    scenario's context, which changes only with ``randomize=True`` or a scenario option). The final
    observation describes the UAV at the goal with all waypoints placed.

    ## Rewards

    ``-f(path)``: minus the total cost of the decoded path (:class:`uavplan_env.PathCost`).

    ## Starting State

    As ``UAVPath-v0``: the scenario's start; ``randomize=True`` draws a procedural scenario per
    reset from ``self.np_random``; ``reset(options={"scenario": ...})`` swaps it (other keys raise).

    ## Episode End

    ``terminated=True`` after the single step; never truncated. Stepping again raises an error
    asking for ``reset()``.

    ## Info

    As ``UAVPath-v0`` (flat and numeric by default): ``cost``, ``cost_<term>``, ``feasible``,
    ``reason_code``, ``is_success`` (= ``feasible``), ``step`` (1) and ``waypoints`` ``(K, 3)``
    in world units; ``info="rich"`` adds ``cost_terms`` and ``reason``.

    ## Arguments

    ```python
    gym.make("uavplan/UAVPathOneShot-v0", scenario="paper-single", n_waypoints=None,
             randomize=False, difficulty="easy", kind="mountain", terrain_grid=5, terrain_spacing=0.06,
             n_threats=3, render_mode=None, info="flat")
    ```

    The fields of :class:`uavplan_env.envs.config.EnvConfig`, as ``UAVPath-v0`` (``move_scale``
    is accepted and ignored). ``gym.make_vec(..., vectorization_mode="vector_entry_point")``
    gives :class:`uavplan_env.envs.vector.UAVPathOneShotVectorEnv`, which scores all copies with
    one batched cost call.

    ## Version History

    * v0: initial version.
    """

    def __init__(self, config: EnvConfig | dict | None = None, **kwargs: Any):
        super().__init__(config, **kwargs)
        self._shape = (3 * self.n_waypoints,)
        self.action_space = spaces.Box(-1.0, 1.0, self._shape, dtype=np.float32)
        self._done = True
        self._flown: np.ndarray | None = None  # (1, K, 3) waypoints of the last step

    def _set_scenario(self, sc: Scenario) -> None:
        super()._set_scenario(sc)
        self._decoder = OneShotDecoder(self.problem)
        self._start_obs = self._obs_builder.build(self._start, self._goal, np.zeros(1))[0]
        self._end_obs = self._obs_builder.build(self._goal, self._goal, np.ones(1))[0]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=C.check_seed(seed))
        sc = self._scenario_for_reset(options)
        if sc is not None:
            self._set_scenario(sc)
        self._done = False
        self._flown = None
        if self.render_mode == "human":
            self.render()
        return self._start_obs.copy(), {}

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._done:
            raise C.needs_reset(type(self).__name__)
        a = C.check_action(action, self._shape)
        wp = self._decoder.waypoints(a[None])
        res = self.cost(wp)
        info = cost_info(res, 0, rich=self.config.rich_info)
        info["is_success"] = info["feasible"]
        info["step"] = 1
        info["waypoints"] = np.array(wp[0, 0], dtype=np.float64)
        self._flown = wp[0]
        if self.config.fly_check:
            from uavplan_env.flight import flight_info

            info.update(flight_info(self.scenario, wp[0], rich=self.config.rich_info))
        self._done = True
        if self.render_mode == "human":
            self.render()
        return self._end_obs.copy(), -float(res.total[0]), True, False, info

    def _render_args(self) -> tuple[np.ndarray, np.ndarray | None]:
        if self._flown is not None:
            return np.array(self._flown), None
        return self.problem.straight_line(), None  # before the step: the straight reference
