"""The envs on real ground in metres: the official checkers pass and the observations stay in their
box (they are scaled by the map's span, so metres need nothing else)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uavplan_env  # noqa: F401  (registers the ids)


@pytest.mark.parametrize("env_id", ["uavplan/UAVPath-v0", "uavplan/UAVPathOneShot-v0"])
def test_single_uav_envs_on_the_real_builtin(env_id):
    env = gym.make(env_id, scenario="jacksboro-single")
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    done, ret, cost = False, 0.0, None
    while not done:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(r)
        ret, done, cost = ret + r, term or trunc, info["cost"]
    assert ret == pytest.approx(-cost, rel=1e-9)  # the return is minus the cost, in the scenario's units


def test_the_fleet_env_on_the_real_fleet_builtin():
    from pettingzoo.test import parallel_api_test

    from uavplan_env import multi_uav_v0

    env = multi_uav_v0.parallel_env(scenario="jacksboro-fleet")
    parallel_api_test(env, num_cycles=12)
    obs, _ = env.reset(seed=1)
    assert len(obs) == 4 and all(np.abs(o).max() <= 1.0 for o in obs.values())
