"""Fly one episode of any uavplan env with any policy, and re-score the flown path.

The one rollout loop of the RL baselines: the arena's flight of a given path (:func:`replay`
of :func:`sequential_actions`), ``uavplan evaluate`` and the agents' greedy policy flights all
call :func:`fly`. It accepts a Gymnasium env or a PettingZoo ``ParallelEnv`` (the fleet; every
UAV acts with the same policy on its own observation) and returns a :class:`Flight` whose cost,
verdict and terms come from a fresh ``uavplan_env.PathCost`` on the flown waypoints
(:func:`rescore`), never from the env that flew them: ``gap = return + cost`` is 0 to rounding.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Flight", "Policy", "fly", "model_policy", "replay", "rescore", "sequential_actions"]

#: ``policy(obs) -> actions``: observations ``(n_agents, D)`` float32 -> actions ``(n_agents, A)``
#: (``n_agents`` = 1 for a single-UAV env).
Policy = Callable[[np.ndarray], np.ndarray]


@dataclass
class Flight:
    """One flown episode and its independent re-score.

    ``return_`` is the undiscounted episode return (fleet: summed over the UAVs);
    ``cost``/``feasible``/``reason``/``terms`` come from a fresh ``PathCost(scenario)`` on the flown
    ``waypoints`` (``(K, 3)`` or ``(n_uav, K, 3)``, world units; NaN / None when the env reports
    no waypoints, e.g. a non-uavplan id); ``gap = return_ + cost`` (0 to rounding).
    """

    return_: float
    waypoints: np.ndarray | None
    cost: float
    feasible: bool | None
    reason: str
    terms: dict[str, float]
    steps: int
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def gap(self) -> float:
        return self.return_ + self.cost


def rescore(scenario: Any, waypoints: Any) -> tuple[float, bool, str, dict[str, float]]:
    """``(total, feasible, reason, terms)`` of one path ``(K, 3)`` or fleet ``(n_uav, K, 3)``.

    A fresh ``uavplan_env.PathCost(scenario)``: the one cost model, independent of the env that flew it.
    """
    import uavplan_env as ue

    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim == 2:
        wp = wp[None]
    res = ue.PathCost(scenario)(wp[None])
    terms = {k: float(np.asarray(v)[0]) for k, v in res.terms.items()}
    return float(res.total[0]), bool(res.feasible[0]), str(res.reason[0]), terms


def fly(env: Any, policy: Policy, seed: int | None = None) -> Flight:
    """Fly one episode of ``env`` (reset with ``seed``) with ``policy``; re-score the flown path.

    ``env``: a ``gym.Env`` or a PettingZoo ``ParallelEnv`` (all ``possible_agents`` act every step,
    in that order, as in our fleet env). The env is not closed.
    """
    if hasattr(env, "possible_agents"):
        obs, _ = env.reset(seed=seed)
        agents = list(env.possible_agents)
        ret, steps, infos = 0.0, 0, {}
        while env.agents:
            actions = policy(np.stack([obs[a] for a in agents]))
            obs, rewards, _, _, infos = env.step({a: actions[i] for i, a in enumerate(agents)})
            ret += float(sum(rewards[a] for a in agents))
            steps += 1
        wps = [infos.get(a, {}).get("waypoints") for a in agents]
        waypoints = None if any(w is None for w in wps) else np.stack(wps)
    else:
        obs, info = env.reset(seed=seed)
        ret, steps, done = 0.0, 0, False
        while not done:
            action = policy(np.asarray(obs)[None])[0]
            obs, reward, terminated, truncated, info = env.step(action)
            ret += float(reward)
            steps += 1
            done = terminated or truncated
        waypoints = info.get("waypoints")
    scenario = getattr(env.unwrapped, "scenario", None)
    if waypoints is None or scenario is None:
        return Flight(ret, None, float("nan"), None, "", {}, steps)
    waypoints = np.array(waypoints, dtype=np.float64)
    cost, feasible, reason, terms = rescore(scenario, waypoints)
    return Flight(ret, waypoints, cost, feasible, reason, terms, steps)


def model_policy(model: Any, normalize_obs: Callable | None = None, deterministic: bool = True) -> Policy:
    """The policy of anything with SB3's ``predict`` (observations normalised first, if given)."""
    norm = normalize_obs if normalize_obs is not None else (lambda o: o)

    def act(obs: np.ndarray) -> np.ndarray:
        actions, _ = model.predict(norm(obs), deterministic=deterministic)
        return np.asarray(actions)

    return act


def replay(actions: np.ndarray) -> Policy:
    """A policy that plays ``actions`` ``(steps, n_agents, A)`` in order, whatever it observes."""
    actions = np.asarray(actions)
    step = iter(range(len(actions)))

    def act(obs: np.ndarray) -> np.ndarray:
        return actions[next(step)]

    return act


def sequential_actions(scenario: Any, waypoints: np.ndarray, move_scale: float) -> np.ndarray:
    """Actions ``(K, n_uav, 3)`` that make the sequential env place exactly ``waypoints``.

    ``waypoints`` ``(n_uav, K, 3)``. Inverts the documented decoding of ``uavplan_env.envs.core``,
    ``w_k = nominal_k + a * max_move`` with ``nominal_k = p + (goal - p) * (g[k+1] - g[k]) /
    (1 - g[k])`` (``g`` the Greville abscissae of the clamped spline over start, K waypoints and
    goal; ``p`` the previous waypoint) and ``max_move = move_scale * span / (K + 1)``. Entries are
    clipped to [-1, 1]; with ``move_scale >= K + 1`` no clipping is ever needed.
    ``tests/test_rl_agents.py`` checks that the flown waypoints equal the requested ones.
    """
    from uavplan_env.envs.core import map_span  # the env's own span, so max_move matches
    from uavplan_env.world import spline

    w = np.asarray(waypoints, dtype=np.float64)
    m, k_total, _ = w.shape
    goals = np.asarray(scenario.goals, dtype=np.float64)
    p = np.asarray(scenario.starts, dtype=np.float64).copy()
    max_move = move_scale * map_span(scenario) / (k_total + 1)
    g = np.asarray(spline.greville(k_total + 2), dtype=np.float64)
    step = (g[1:-1] - g[:-2]) / (1.0 - g[:-2])  # (K,)
    acts = np.empty((k_total, m, 3))
    for k in range(k_total):  # K steps of one path: the recursion p_k -> p_{k+1} is sequential
        nominal = p + (goals - p) * step[k]
        acts[k] = (w[:, k] - nominal) / max_move
        p = w[:, k]
    return np.clip(acts, -1.0, 1.0)
