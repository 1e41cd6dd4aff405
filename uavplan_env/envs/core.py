"""The simulation behind every env, batched and free of Gymnasium/PettingZoo.

Two ways to build a path, both scored by the one cost model :class:`uavplan_env.PathCost`:

* :class:`SequentialPlanner` -- waypoint by waypoint. At step ``k`` (0-based, ``k < K`` with
  ``K = n_waypoints``) every UAV of every copy stands at ``p`` (its start, or its last waypoint)
  and places waypoint ``k`` at::

      nominal = p + (goal - p) * (g[k+1] - g[k]) / (1 - g[k])
      w_k     = clip(nominal + a * max_move, lower_k, upper_k)

  with ``g[0..K+1]`` the Greville abscissae of the model's clamped B-spline over
  ``[start, w_0 .. w_{K-1}, goal]`` (``uavplan_env.world.spline.greville``), so ``nominal`` is where
  the straight line from ``p`` to the goal would put waypoint ``k``; ``a`` in [-1, 1]^3,
  ``max_move = move_scale * (map_upper - map_lower) / (K + 1)`` (world
  units, per axis) and ``[lower_k, upper_k]`` the :class:`uavplan_env.PlanningProblem` box of
  waypoint ``k``. The action 0 flies straight on; all-zero actions give exactly
  ``PlanningProblem.straight_line()`` (the straight segment flown at constant speed).

  The potential ``Phi(k)`` is the cost of the path *completed* from the waypoints placed so far:
  the waypoints not yet placed lie on the straight segment from the last placed waypoint to the
  goal, at the Greville fractions (exactly where zero actions would put them). The reward of
  step ``k`` is ``Phi(k-1) - Phi(k)`` for ``k >= 2`` and ``-Phi(1)`` for the first, so the undiscounted
  return telescopes to ``-Phi(K) = -f(flown path)``. To keep that identity exact in floating
  point, the reward is computed as ``-Phi(k) - G`` with ``G`` the float running sum of the rewards
  already paid (so ``G + reward`` reproduces ``-Phi(k)`` to one rounding, never accumulating).

* :class:`OneShotDecoder` -- the whole normalised decision vector at once, mapped affinely onto
  the :class:`uavplan_env.PlanningProblem` box and decoded to waypoints.

Shapes: a batch of ``B`` copies of an ``M``-UAV scenario with ``K`` waypoints holds waypoints
``(B, M, K, 3)`` in world units; positions ``(B, M, 3)``; rewards and returns ``(B, M)`` (the
per-UAV shares ``res.per_uav_total``, which sum over UAVs to the fleet cost).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from uavplan_env.world import spline

if TYPE_CHECKING:
    from uavplan_env.cost import CostResult, PathCost
    from uavplan_env.cost.problem import PlanningProblem
    from uavplan_env.scenario import Scenario


class SequentialPlanner:
    """Batched waypoint-by-waypoint path construction with potential-based rewards.

    Args:
        cost: the scenario's :class:`uavplan_env.PathCost`.
        problem: the scenario's :class:`uavplan_env.PlanningProblem` (its box bounds each waypoint).
        scenario: the ``Scenario`` (starts, goals, waypoint count, map box).
        num_copies: ``B``, the number of independent paths (fleets) built side by side.
        move_scale: the largest move per axis, as a multiple of the nominal step
            ``(map_upper - map_lower) / (K + 1)``; > 0 (checked by the envs).
    """

    def __init__(
        self, cost: PathCost, problem: PlanningProblem, scenario: Scenario, num_copies: int, move_scale: float
    ) -> None:
        self.cost = cost
        starts = np.asarray(scenario.starts, dtype=np.float64)
        goals = np.asarray(scenario.goals, dtype=np.float64)
        self.n_uav = m = starts.shape[0]
        self.K = k = int(scenario.n_waypoints)
        self.B = num_copies
        self.starts = starts
        self.goals = goals
        lower, upper = (np.asarray(b, dtype=np.float64) for b in (problem.lower, problem.upper))
        self.lower = lower.reshape(m, k, 3).transpose(1, 0, 2).copy()  # (K, M, 3)
        self.upper = upper.reshape(m, k, 3).transpose(1, 0, 2).copy()
        span = map_span(scenario)
        self.max_move = move_scale * span / (k + 1)  # (3,) world units
        # straight-line completion weights: row q (q waypoints placed, the last at control point
        # q; q = 0: the start) -> fraction (g[j+1] - g[q]) / (1 - g[q]) for waypoint j >= q
        g = spline.greville(k + 2)
        q = np.arange(k + 1)[:, None]
        j = np.arange(k)[None, :]
        self.completion = np.where(j >= q, (g[j + 1] - g[q]) / (1.0 - g[q]), 0.0)  # (K + 1, K)
        self.nominal = self.completion[np.arange(k), np.arange(k)]  # (K,): row k, waypoint k
        self.waypoints = np.empty((num_copies, m, k, 3))
        self.position = np.empty((num_copies, m, 3))
        self.step_index = np.zeros(num_copies, dtype=np.int64)
        self.returns = np.zeros((num_copies, m))
        self.reset()

    def reset(self, idx: slice | np.ndarray = slice(None)) -> None:
        """Put copies ``idx`` back at their starts with the straight-line completion."""
        self.step_index[idx] = 0
        self.returns[idx] = 0.0
        self.position[idx] = self.starts
        self.waypoints[idx] = self._completed_from(self.starts[None], np.zeros(1, dtype=np.int64))

    def _completed_from(self, p: np.ndarray, placed: np.ndarray) -> np.ndarray:
        """Straight-line completions ``(b, M, K, 3)`` from positions ``p`` ``(b, M, 3)``.

        ``placed[i]`` waypoints are already placed (``0``: completion from the start); only the
        entries after them are meaningful and they are what callers copy in.
        """
        w = self.completion[placed]  # (b, K)
        return p[:, :, None, :] + w[:, None, :, None] * (self.goals[None, :, None, :] - p[:, :, None, :])

    def place(
        self, actions: np.ndarray, idx: slice | np.ndarray = slice(None), active: np.ndarray | None = None
    ) -> tuple[CostResult, np.ndarray]:
        """Place the next waypoint of copies ``idx`` and score the completed paths.

        Args:
            actions: ``(b, M, 3)`` float64, already checked and clipped to [-1, 1].
            idx: which copies (a slice or an integer index array of length ``b``); every one of
                them must have ``step_index < K``.
            active: None (every UAV flies) or ``(b, M)`` bool: the cost is that of the active UAVs
                alone (``PathCost(..., active=active)``: an inactive UAV's share is 0).

        Returns:
            ``(res, reward)``: the ``CostResult`` of the ``b`` completed paths (one batched cost
            call) and the rewards ``(b, M)`` (per-UAV; they sum over UAVs to the fleet reward).
        """
        k = self.step_index[idx]  # (b,)
        p = self.position[idx]
        wp = self.waypoints[idx]  # a view for a slice, a copy for an index array
        goals = self.goals[None]
        if k.size == 1 or (k == k[0]).all():  # copies in step (always for one env): plain slices
            kk = int(k[0])
            nominal = p + (goals - p) * self.nominal[kk]
            w = np.minimum(np.maximum(nominal + actions * self.max_move, self.lower[kk]), self.upper[kk])
            wp[:, :, kk] = w
            # the later waypoints w + c_j * (goal - w), computed waypoint-major (K - kk - 1, b, M, 3)
            # so every ufunc runs over contiguous rows (the copy into wp is one strided pass)
            later = self.completion[kk + 1, kk + 1 :, None, None, None] * (goals - w)
            later += w
            wp[:, :, kk + 1 :] = later.transpose(1, 2, 0, 3)
        else:
            nominal = p + (goals - p) * self.nominal[k][:, None, None]
            w = np.minimum(np.maximum(nominal + actions * self.max_move, self.lower[k]), self.upper[k])
            later = np.arange(self.K)[None, :] > k[:, None]  # (b, K): waypoints still to place
            wp[:] = np.where(later[:, None, :, None], self._completed_from(w, k + 1), wp)
            wp[np.arange(wp.shape[0]), :, k] = w
        if not isinstance(idx, slice):
            self.waypoints[idx] = wp
        self.position[idx] = w
        self.step_index[idx] = k + 1
        res = self.cost(wp) if active is None else self.cost(wp, active=active)
        g = self.returns[idx]
        reward = -np.asarray(res.per_uav_total, dtype=np.float64) - g
        self.returns[idx] = g + reward
        return res, reward


class OneShotDecoder:
    """Affine map of normalised actions in [-1, 1]^dim onto the ``PlanningProblem`` box.

    ``X = lower + (a + 1) / 2 * (upper - lower)``, then ``problem.decode(X)`` gives waypoints
    ``(b, M, K, 3)``. The action 0 is the centre of the box.
    """

    def __init__(self, problem: PlanningProblem) -> None:
        self.problem = problem
        self.lower = np.asarray(problem.lower, dtype=np.float64)
        self.half = 0.5 * (np.asarray(problem.upper, dtype=np.float64) - self.lower)

    def waypoints(self, actions: np.ndarray) -> np.ndarray:
        """Waypoints ``(b, M, K, 3)`` from checked, clipped actions ``(b, dim)``."""
        return self.problem.decode(self.lower + (actions + 1.0) * self.half)


def map_span(scenario: Scenario) -> np.ndarray:
    """``map_upper - map_lower`` of a scenario, ``(3,)`` world units."""
    lo, hi = map_box(scenario)
    return hi - lo


def map_box(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """``(map_lower, map_upper)`` of a scenario, each ``(3,)`` world units."""
    box = np.asarray(scenario.box, dtype=np.float64)  # (3, 2)
    return box[:, 0].copy(), box[:, 1].copy()
