"""``uavplan/MOUAVPath-v0`` and ``uavplan/MOUAVPathOneShot-v0``: the single-UAV envs with a vector reward.

MO-Gymnasium's convention: ``step`` returns a reward vector, ``env.unwrapped.reward_space`` is
its ``Box``; ``mo_gymnasium.make(id)`` builds them (these ids are ordinary Gymnasium ids, so
``gym.make`` does too; nothing here imports mo_gymnasium).

The reward vector has one entry per objective of
:class:`uavplan_env.PlanningProblem` (``objectives=``, default "default": length, height,
turning, threat exposure; :mod:`uavplan_env.cost.objectives`) and a last entry ``penalty``, the
scalar cost's penalty part (0 on a feasible path), all negated: ``-(F_1, ..., F_k, penalty)`` of
the path. ``env.unwrapped.reward_names`` names them and ``env.unwrapped.reward_weights`` is
``(w1, w2, w3, 0, ..., 1)``: the scenario's weights for length, height and turning, 0 for the
exposures (J_o and J_m vanish on feasible paths) and 1 for the penalty, so that
``mo_gymnasium.wrappers.LinearReward(env, weight=env.unwrapped.reward_weights)`` pays the scalar
env's reward, ``-f(path)``, to float rounding (``reward . w`` sums the same numbers in another
order).

* ``MOUAVPathOneShot-v0`` (one step = the whole path = one cost evaluation): the vector of the
  decoded path, from one cost call.
* ``MOUAVPath-v0`` (one waypoint a step): the scalar env's potential-based shaping applied per
  entry: with ``V(k)`` the vector of the path completed after k placed waypoints, step 1 pays
  ``-V(1)`` and step k pays ``V(k-1) - V(k)`` (computed as ``-V(k) - sum of the vectors paid so
  far``), so the undiscounted vector return is ``-V(K)`` of the flown path to one rounding. A step
  costs one more cost call than the scalar env's (the exposures read the sampled path).

Arguments: the scalar env's (``EnvConfig``), plus ``objectives`` (a set name or a list of
names) and ``band`` (the exposure band, world units; None: 10 % of the map's horizontal span,
checked at construction). Observations, actions, episode ends,
``info`` (``cost``, ``cost_<term>``, ``feasible``, ...) are the scalar env's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from uavplan_env.cost import objectives as mo
from uavplan_env.envs import _common as C
from uavplan_env.envs.config import EnvConfig
from uavplan_env.envs.info import cost_info
from uavplan_env.envs.one_shot import UAVPathOneShotEnv
from uavplan_env.envs.single_uav import UAVPathEnv
from uavplan_env.scenario import Scenario

__all__ = ["MOUAVPathEnv", "MOUAVPathOneShotEnv"]


class _VectorReward:
    """The reward vector's names, weights and space, for one UAV (mixed into both envs)."""

    scenario: Scenario
    cost: Any

    def _init_objectives(self, objectives: Any, band: float | None) -> None:
        self.objective_names = mo.resolve_objectives(objectives, 1)
        self._band = band
        self.reward_names = (*self.objective_names, "penalty")
        n = len(self.reward_names)
        self.reward_space = spaces.Box(-np.inf, 0.0, (n,), dtype=np.float64)
        self.reward_dim = n

    @property
    def reward_weights(self) -> np.ndarray:
        """(k + 1,) the scalar env's weights of the reward vector (module docstring)."""
        return np.append(mo.objective_weights(self.scenario.weights, self.objective_names), 1.0)

    def _vector(self, waypoints: np.ndarray) -> tuple[np.ndarray, Any]:
        """(k + 1,) ``(F, penalty)`` of one path's waypoints (1, 1, K, 3), and its CostResult."""
        r = mo.evaluate_objectives(self.cost, waypoints, self.objective_names, self.band)
        return np.append(r.F[0], r.penalty[0]), r.cost

    @property
    def band(self) -> float:
        """The exposure band of the current scenario, world units (``band=None``: 10 % of its map's span)."""
        return mo.resolve_band(self._band, self.scenario)


class MOUAVPathOneShotEnv(_VectorReward, UAVPathOneShotEnv):
    """``uavplan/MOUAVPathOneShot-v0``: ``UAVPathOneShot-v0`` with the reward vector
    ``-(F, penalty)`` of the path (:mod:`uavplan_env.envs.multi_objective`)."""

    def __init__(
        self,
        config: EnvConfig | dict | None = None,
        objectives: Any = "default",
        band: float | None = None,
        **kw: Any,
    ):
        self._init_objectives(objectives, band)
        super().__init__(config, **kw)
        self.band  # noqa: B018 (checked now: one clear error at construction)

    def step(self, action: ArrayLike) -> tuple[np.ndarray, np.ndarray, bool, bool, dict[str, Any]]:  # type: ignore[override]
        if self._done:
            raise C.needs_reset(type(self).__name__)
        a = C.check_action(action, self._shape)
        wp = self._decoder.waypoints(a[None])
        v, res = self._vector(wp)
        info = cost_info(res, 0, rich=self.config.rich_info)
        info["is_success"] = info["feasible"]
        info["step"] = 1
        info["waypoints"] = np.array(wp[0, 0], dtype=np.float64)
        self._flown = wp[0]
        self._done = True
        if self.render_mode == "human":
            self.render()
        return self._end_obs.copy(), -v, True, False, info


class MOUAVPathEnv(_VectorReward, UAVPathEnv):
    """``uavplan/MOUAVPath-v0``: ``UAVPath-v0`` with the shaped reward vector whose undiscounted
    sum is ``-(F, penalty)`` of the flown path (:mod:`uavplan_env.envs.multi_objective`)."""

    def __init__(
        self,
        config: EnvConfig | dict | None = None,
        objectives: Any = "default",
        band: float | None = None,
        **kw: Any,
    ):
        self._init_objectives(objectives, band)
        super().__init__(config, **kw)
        self.band  # noqa: B018 (checked now: one clear error at construction)
        self._paid = np.zeros(self.reward_dim)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        self._paid = np.zeros(self.reward_dim)
        return super().reset(seed=seed, options=options)

    def step(self, action: ArrayLike) -> tuple[np.ndarray, np.ndarray, bool, bool, dict[str, Any]]:  # type: ignore[override]
        obs, _, terminated, truncated, info = super().step(action)
        v, _ = self._vector(info["waypoints"][None, None])
        reward = -v - self._paid
        self._paid = self._paid + reward
        return obs, reward, terminated, truncated, info
