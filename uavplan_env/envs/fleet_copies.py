"""Fleet copies that each play their own scenario: :class:`FleetWorld`'s interface over one world per copy.

``FleetVectorEnv(randomize=True)`` draws a procedural scenario per copy and reset, so the copies no
longer share one cost model and cannot share one cost call. :class:`FleetCopies` holds ``B``
one-copy :class:`~uavplan_env.envs.fleet_core.FleetWorld` objects and answers the calls the
batched env makes on a ``FleetWorld`` (``reset``, ``start_observations``, ``step``, ``infos``,
``active``, ``step_index``) with the copies' results stacked along the copy axis: one cost call
per copy and step, as the single-UAV vector envs do with ``randomize=True``. Because every copy
is the world of a PettingZoo env, copy ``i`` gives exactly what ``multi_uav_v0.parallel_env``
gives with the same scenario, fleet and actions (``tests/test_env_fleet_size.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavplan_env.envs.config import EnvConfig
from uavplan_env.envs.fleet_core import FleetWorld

__all__ = ["FleetCopies"]


class FleetCopies:
    """``num_copies`` one-copy fleet worlds stepped in turn (each its own scenario and cost model).

    Args:
        config: the validated env config.
        one_shot: the one-step variant.
        num_copies: ``B >= 1``.
        scenario: every copy's first scenario (``set_scenario(i, sc)`` swaps copy ``i``'s).
    """

    def __init__(self, config: EnvConfig, one_shot: bool, num_copies: int, scenario: Any) -> None:
        self.worlds = [FleetWorld(config, one_shot, 1, scenario) for _ in range(int(num_copies))]
        first = self.worlds[0]
        self.config = config
        self.one_shot = first.one_shot
        self.B = len(self.worlds)
        self.n_uav = first.n_uav
        self.n_waypoints = first.n_waypoints
        self.episode_length = first.episode_length
        self.action_shape = first.action_shape
        self.low, self.high, self.obs_size = first.low, first.high, first.obs_size
        self.sizer = first.sizer
        self._stepped = np.arange(self.B)  # the copies of the last step (their infos come next)

    def _rows(self, idx: Any) -> np.ndarray:
        return np.arange(self.B)[idx]

    @property
    def active(self) -> np.ndarray | None:
        """``(B, M)`` bool fleets (``fleet_size``), or None."""
        if not self.sizer.enabled:
            return None
        return np.concatenate([w.active for w in self.worlds if w.active is not None])

    @property
    def step_index(self) -> np.ndarray:
        """``(B,)`` steps taken in each copy's episode."""
        return np.concatenate([w.step_index for w in self.worlds])

    @property
    def scenarios(self) -> list[Any]:
        """Each copy's ``Scenario``."""
        return [w.scenario for w in self.worlds]

    def set_scenario(self, i: int, sc: Any) -> None:
        """Switch copy ``i`` to scenario ``sc`` (same M and K) and reset it."""
        self.worlds[i].set_scenario(sc)

    def reset(self, idx: Any = slice(None), active: np.ndarray | None = None) -> None:
        """Reset copies ``idx``; ``active`` ``(b, M)`` their new fleets (``fleet_size``) or None."""
        for j, i in enumerate(self._rows(idx)):
            self.worlds[i].reset(active=None if active is None else active[j : j + 1])

    def start_observations(self, idx: Any = slice(None)) -> np.ndarray:
        """First observations ``(b, M, D)`` of copies ``idx`` (just reset)."""
        return np.concatenate([self.worlds[i].start_observations() for i in self._rows(idx)])

    def step(
        self, actions: np.ndarray, idx: Any = slice(None)
    ) -> tuple[np.ndarray, np.ndarray, Any, np.ndarray, np.ndarray]:
        """:meth:`FleetWorld.step` of copies ``idx``; ``res`` is the list of their ``CostResult``."""
        self._stepped = self._rows(idx)
        outs = [self.worlds[i].step(actions[j : j + 1]) for j, i in enumerate(self._stepped)]
        obs, reward, res, step, flown = zip(*outs, strict=True)
        return np.concatenate(obs), np.concatenate(reward), list(res), np.concatenate(step), np.concatenate(flown)

    def infos(self, res: Any, step: np.ndarray, flown: np.ndarray, done: np.ndarray) -> dict[str, Any]:
        """:meth:`FleetWorld.infos` of the copies of the last :meth:`step`, stacked along the copy axis."""
        parts = [
            self.worlds[i].infos(r, step[j : j + 1], flown[j : j + 1], done[j : j + 1])
            for j, (i, r) in enumerate(zip(self._stepped, res, strict=True))
        ]
        out: dict[str, Any] = {}
        for key, first in parts[0].items():
            if isinstance(first, dict):
                out[key] = {t: np.concatenate([p[key][t] for p in parts]) for t in first}
            else:
                out[key] = np.concatenate([p[key] for p in parts])
        return out
