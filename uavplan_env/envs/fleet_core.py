"""The fleet world behind both fleet envs, batched over copies and free of any env API.

:class:`FleetWorld` holds ``B`` copies of one ``M``-UAV scenario: its cost model, the sequential
planner (or the one-shot decoder), the observations and the per-agent step infos, all as arrays
with the copy axis first. The PettingZoo env (:class:`uavplan_env.envs.fleet.FleetParallelEnv`,
``B = 1``) and the batched env (:class:`uavplan_env.envs.fleet_vector.FleetVectorEnv`,
``B = num_envs``) are thin API layers over it (as PettingZoo's MPE2 separates its world from its
env classes), so the two cannot drift apart: ``tests/test_env_fleet_vector.py`` checks them copy
for copy.

Shapes: actions ``(B, M, A)`` (``A = 3``, or ``3K`` one-shot), observations ``(B, M, D)``
float32, rewards ``(B, M)`` float64, infos ``{key: (B, M)}`` (``waypoints``: ``(B, M, K, 3)``).

The options MARL papers vary (fields of :class:`uavplan_env.envs.config.EnvConfig`):

* ``teammate_radius`` (None: every teammate visible): a teammate farther than this (world units,
  3-D distance) is hidden: its offset reads ``(0, 0, 0)`` and its visibility flag 0. With a radius
  the observation gains ``M - 1`` flags (1 visible, 0 hidden), after the offsets.
* ``agent_id``: append the agent's one-hot index (``M`` entries) at the end of the observation.
* ``team_reward``: every agent receives the fleet's reward divided by ``M`` instead of its own
  share; either way the rewards sum over the agents to the fleet's reward, so the fleet's return
  is ``-(fleet cost)``.
* ``fleet_size`` (None: all M UAVs fly): each reset gives every copy a fleet, a bool mask ``(M,)``
  (:mod:`uavplan_env.envs.fleet_size`; :attr:`FleetWorld.active` ``(B, M)``). Shapes stay at the
  maximum M. The cost is that of the active UAVs alone (``PathCost(..., active=mask)``); a padded
  (absent) UAV's action is ignored (taken as 0), its observation reads zeros, its reward is 0 (the
  team reward is the fleet reward divided by the active count), and to every teammate it is
  absent: offset ``(0, 0, 0)`` and flag 0. With ``fleet_size`` the observation gains the
  ``M - 1`` flags (as with ``teammate_radius``; with both, a flag is 1 for a teammate that flies
  and is within the radius).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavplan_env.cost import TERMS
from uavplan_env.envs import _common as C
from uavplan_env.envs.config import EnvConfig, EnvConfigError, check_flag
from uavplan_env.envs.core import OneShotDecoder, SequentialPlanner
from uavplan_env.envs.fleet_obs import fleet_core
from uavplan_env.envs.fleet_size import FleetSize
from uavplan_env.envs.info import TERM_KEYS, uav_reason_codes
from uavplan_env.envs.observation import observation_bounds

__all__ = ["FLAT_KEYS", "FleetWorld", "check_max_cycles", "check_one_shot", "fleet_observation_bounds"]

#: the flat per-agent info keys, in order (``waypoints`` last; see :mod:`uavplan_env.envs.info`)
FLAT_KEYS = (
    "cost",
    *TERM_KEYS.values(),
    "feasible",
    "reason_code",
    "fleet_cost",
    "uav_feasible",
    "uav_reason_code",
    "is_success",
    "step",
    "waypoints",
)


def fleet_observation_bounds(config: EnvConfig, n_uav: int) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` float32 ``(D,)`` of one agent's fleet observation under ``config``'s options."""
    low, high = observation_bounds(config.terrain_grid, config.n_threats, n_uav)
    extra = (n_uav - 1 if has_flags(config) else 0) + (n_uav if config.agent_id else 0)
    return (
        np.concatenate([low, np.zeros(extra, dtype=np.float32)]),
        np.concatenate([high, np.ones(extra, dtype=np.float32)]),
    )


def has_flags(config: EnvConfig) -> bool:
    """Whether the fleet observation carries the ``M - 1`` teammate flags (``teammate_radius`` or ``fleet_size``)."""
    return config.teammate_radius is not None or config.fleet_size is not None


class FleetWorld:
    """``num_copies`` copies of a fleet scenario stepped together, one cost call per step.

    Args:
        config: the validated env config (observation layout, move scale, fleet options).
        one_shot: one step per episode (whole waypoint vectors) instead of one waypoint per step.
        num_copies: ``B >= 1``.
        scenario: the ``Scenario`` (M UAVs, K waypoints each).
    """

    def __init__(self, config: EnvConfig, one_shot: bool, num_copies: int, scenario: Any):
        self.config = config
        self.one_shot = bool(one_shot)
        self.B = int(num_copies)
        self.n_uav = m = int(scenario.n_uav)
        self.n_waypoints = int(scenario.n_waypoints)
        self.episode_length = 1 if self.one_shot else self.n_waypoints
        self.action_shape: tuple[int, ...] = (3 * self.n_waypoints,) if self.one_shot else (3,)
        self.low, self.high = fleet_observation_bounds(config, m)
        self.obs_size = int(self.low.size)
        self.others = np.array([[j for j in range(m) if j != i] for i in range(m)], dtype=np.int64).reshape(m, m - 1)
        self._ids = np.eye(m, dtype=np.float32)
        self.step_index = np.zeros(self.B, dtype=np.int64)  # one-shot: 0 or 1
        self.sizer = FleetSize(config.fleet_size, m)
        #: ``(B, M)`` bool: who flies in each copy's episode (None without ``fleet_size``: everyone)
        self.active: np.ndarray | None = np.ones((self.B, m), dtype=np.bool_) if self.sizer.enabled else None
        self.set_scenario(scenario)

    def set_scenario(self, sc: Any) -> None:
        """Switch every copy to scenario ``sc`` (same M and K) and reset them all."""
        self.scenario = sc
        self.cost, self.problem, self.builder = C.scenario_models(sc, self.config.layout, self.n_uav)
        self.starts = np.asarray(sc.starts, dtype=np.float64)
        self.goals = np.asarray(sc.goals, dtype=np.float64)
        if self.one_shot:
            self.decoder = OneShotDecoder(self.problem)
        else:
            self.planner = SequentialPlanner(self.cost, self.problem, sc, self.B, self.config.move_scale)
        self.start_obs = self.observe(self.starts[None], np.zeros(1))[0]  # (M, D)
        self.end_obs = self.observe(self.goals[None], np.ones(1))[0]  # (M, D): the one-shot step's
        self.reset()

    def reset(self, idx: Any = slice(None), active: np.ndarray | None = None) -> None:
        """Put copies ``idx`` back at their starts; with ``fleet_size``, ``active`` ``(b, M)`` bool
        (from :meth:`FleetSize.draw`) are their new fleets (None: keep them)."""
        self.step_index[idx] = 0
        if self.active is not None and active is not None:
            self.active[idx] = active
        if not self.one_shot:
            self.planner.reset(idx)

    def start_observations(self, idx: Any = slice(None)) -> np.ndarray:
        """First observations ``(b, M, D)`` float32 of copies ``idx`` (just reset)."""
        if self.active is None:
            b = np.arange(self.B)[idx].size
            return np.broadcast_to(self.start_obs, (b, *self.start_obs.shape)).copy()
        active = self.active[idx]
        b = active.shape[0]
        return self.observe(np.broadcast_to(self.starts, (b, self.n_uav, 3)), np.zeros(b), active)

    def observe(self, pos: np.ndarray, frac: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """Observations ``(b, M, D)`` float32 of fleets at positions ``pos`` ``(b, M, 3)``, ``frac``
        ``(b,)``; ``active`` ``(b, M)`` bool (``fleet_size``): absent UAVs read zeros and are absent
        to their teammates."""
        b, m = pos.shape[0], self.n_uav
        frac = np.asarray(frac, dtype=np.float64)
        if frac.shape != (b,):  # a step passes (b,) already (np.broadcast_to costs more than the kernel's call)
            frac = np.broadcast_to(frac, (b,))
        core = fleet_core(self.builder, pos, self.goals, frac, self.others)
        cfg = self.config
        flags = has_flags(cfg)
        if not flags and not cfg.agent_id:
            return core
        parts = [core]
        if flags:
            if cfg.teammate_radius is not None:
                d = pos[:, self.others] - pos[:, :, None, :]
                visible = np.einsum("bmjk,bmjk->bmj", d, d) <= cfg.teammate_radius**2  # (b, M, M-1)
            else:
                visible = np.ones((b, m, m - 1), dtype=np.bool_)
            if active is not None:
                visible &= active[:, self.others]  # an absent teammate is not visible
            col = core.shape[-1] - 3 * (m - 1)
            offsets = core[..., col:].reshape(b, m, m - 1, 3) * visible[..., None]  # hidden: (0, 0, 0)
            core[..., col:] = offsets.reshape(b, m, 3 * (m - 1))
            parts.append(visible.astype(np.float32))
        if cfg.agent_id:
            parts.append(np.broadcast_to(self._ids[None], (b, m, m)))
        out = np.concatenate(parts, axis=-1)
        if active is not None:
            out *= active[..., None]  # padded agents read zeros
        return out

    def step(
        self, actions: np.ndarray, idx: Any = slice(None)
    ) -> tuple[np.ndarray, np.ndarray, Any, np.ndarray, np.ndarray]:
        """Step copies ``idx`` (all of them by default) with checked, clipped actions ``(b, M, A)``.

        Returns ``(obs (b, M, D), reward (b, M), res, step (b,), flown (b, M, K, 3))``: ``res`` is
        the ``CostResult`` of the ``b`` completed fleets (one batched cost call) and ``flown`` the
        completed waypoints it scored (on the last step: the flown ones). With ``fleet_size`` the
        absent UAVs' actions are ignored and their rewards are 0.
        """
        active = None if self.active is None else self.active[idx]
        if active is not None:
            actions = np.where(active[..., None], actions, 0.0)
        if self.one_shot:
            flown = self.decoder.waypoints(actions.reshape(actions.shape[0], -1))
            res = self.cost(flown) if active is None else self.cost(flown, active=active)
            reward = -np.asarray(res.per_uav_total, dtype=np.float64)
            self.step_index[idx] = 1
            step = np.ones(actions.shape[0], dtype=np.int64)
            b = actions.shape[0]
            if active is None and self.n_uav > 1:  # every UAV at its goal: the same rows each step
                obs = np.empty((b, *self.end_obs.shape), dtype=np.float32)
                obs[:] = self.end_obs
            else:  # the builder's path depends on the row count (one row: scalar), masks on the draw
                obs = self.observe(np.broadcast_to(self.goals[None], (b, self.n_uav, 3)), np.ones(b), active)
        else:
            res, reward = self.planner.place(actions, idx, active)
            step = self.planner.step_index[idx].copy()
            self.step_index[idx] = step
            flown = self.planner.waypoints[idx].copy()
            obs = self.observe(self.planner.position[idx], step / self.n_waypoints, active)
        if active is not None:
            reward = np.where(active, reward, 0.0)
            if self.config.team_reward:
                reward = active * (reward.sum(axis=1, keepdims=True) / active.sum(axis=1, keepdims=True))
        elif self.config.team_reward:
            reward = np.repeat(reward.sum(axis=1, keepdims=True) / self.n_uav, self.n_uav, axis=1)
        return obs, reward, res, step, flown

    def infos(self, res: Any, step: np.ndarray, flown: np.ndarray, done: np.ndarray) -> dict[str, np.ndarray]:
        """The flat per-agent infos of a step as arrays ``{key: (b, M)}`` (``waypoints`` ``(b, M, K, 3)``).

        ``done`` ``(b,)``: the copies whose episode just terminated (for ``is_success``). With
        ``info="rich"`` also ``cost_terms`` (``{term: (b, M)}``), ``reason`` and ``uav_reason``
        (strings, ``(b, M)``).
        """
        m = self.n_uav
        feasible = np.asarray(res.feasible, dtype=np.bool_)

        def per_copy(v: Any) -> np.ndarray:
            return np.asarray(v)[:, None].repeat(m, axis=1)  # the method: np.repeat's wrapper costs more

        out: dict[str, Any] = {"cost": np.asarray(res.per_uav_total, dtype=np.float64).copy()}
        for t in TERMS:
            out[TERM_KEYS[t]] = np.asarray(res.per_uav_terms[t], dtype=np.float64).copy()
        uav_code = uav_reason_codes(res)
        out["feasible"] = per_copy(feasible)
        # the fleet's violated categories are its UAVs' (separation is in both UAVs of a pair); a
        # "non-finite" fleet has a "non-finite" UAV, which reason_codes refuses either way
        out["reason_code"] = per_copy(np.bitwise_or.reduce(uav_code, axis=1))
        out["fleet_cost"] = per_copy(np.asarray(res.total, dtype=np.float64))
        out["uav_feasible"] = np.asarray(res.per_uav_feasible, dtype=np.bool_).copy()
        out["uav_reason_code"] = uav_code
        out["is_success"] = per_copy(feasible & done)
        out["step"] = per_copy(step)
        out["waypoints"] = np.asarray(flown, dtype=np.float64).copy()
        if self.config.rich_info:
            out["cost_terms"] = {t: out[TERM_KEYS[t]].copy() for t in TERMS}
            out["reason"] = per_copy(np.asarray(res.reason, dtype=str))
            out["uav_reason"] = np.asarray(res.per_uav_reason, dtype=str).copy()
        return out


def check_one_shot(one_shot: Any) -> bool:
    return check_flag("one_shot", one_shot)


def check_max_cycles(max_cycles: Any) -> int | None:
    """``max_cycles``: None (episodes end only by themselves) or an int >= 1 (truncate after that many steps)."""
    if max_cycles is None:
        return None
    if isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) or max_cycles < 1:
        raise EnvConfigError(f"max_cycles must be None or an int >= 1, got {max_cycles!r}")
    return int(max_cycles)
