"""PettingZoo module of the fleet env: ``parallel_env()``, ``env()`` (AEC) and ``raw_env``.

===================  ===========================================================================
Import               ``from uavplan_env import multi_uav_v0``
Registered as        ``pettingzoo.make("parallel", "uavplan/MultiUAVPath-v0")`` (and ``"aec"``);
                     one-shot: ``"uavplan/MultiUAVPathOneShot-v0"``
Agents               ``uav_0 .. uav_{M-1}`` (M from the scenario; default ``paper-three``: 3); with
                     ``fleet_size`` a subset drawn per reset (``possible_agents``: all M)
Parallel API         yes (native); AEC through ``pettingzoo.utils.parallel_to_aec``
Action shape         ``(3,)`` per agent and step (``one_shot=True``: ``(3 * n_waypoints,)`` once)
Action values        [-1, 1] (clipped), float32
Observation shape    ``(8 + G*G + 5*T + 3*(M-1),)`` float32, finite bounds (+ M - 1 flags with
                     ``teammate_radius`` or ``fleet_size``, + M with ``agent_id``)
Rewards              per agent its share of the fleet cost; the agents' returns sum to -(fleet cost)
Arguments            the fields of ``uavplan_env.envs.config.EnvConfig`` plus ``one_shot``,
                     ``max_cycles`` (defaults written once there)
===================  ===========================================================================

The implementation, with the full documentation, is :class:`uavplan_env.envs.fleet.FleetParallelEnv`.
"""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils.conversions import parallel_to_aec

from uavplan_env.envs.fleet import FleetParallelEnv

raw_env = FleetParallelEnv


def parallel_env(**kwargs: Any) -> FleetParallelEnv:
    """The fleet env as a PettingZoo ``ParallelEnv`` (keyword arguments: see ``FleetParallelEnv``)."""
    return FleetParallelEnv(**kwargs)


def env(**kwargs: Any) -> AECEnv:
    """The fleet env as a PettingZoo ``AECEnv`` (``parallel_to_aec`` of :func:`parallel_env`)."""
    return parallel_to_aec(parallel_env(**kwargs))


__all__ = ["env", "parallel_env", "raw_env"]
