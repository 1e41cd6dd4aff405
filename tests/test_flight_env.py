"""``fly_check=True`` (issue 25): the flown verdict in ``info`` at episode end, never in the reward."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uavplan_env  # noqa: F401  (registers the ids)
from uavplan_env.envs.config import EnvConfig, EnvConfigError

pytest.importorskip("rotorpy")


def test_default_is_off_and_batched_envs_refuse_it() -> None:
    assert EnvConfig().fly_check is False
    with pytest.raises(EnvConfigError, match="fly_check"):
        EnvConfig(fly_check=1)
    from uavplan_env.envs.fleet_vector import FleetVectorEnv

    with pytest.raises(EnvConfigError, match="fly_check"):
        FleetVectorEnv(num_envs=2, fly_check=True)


@pytest.mark.slow
def test_one_shot_episode_end_carries_the_flown_verdict() -> None:
    plain = gym.make("uavplan/UAVPathOneShot-v0")
    env = gym.make("uavplan/UAVPathOneShot-v0", fly_check=True, info="rich")
    action = np.zeros(env.action_space.shape)  # the centre of the decision box
    plain.reset(seed=0)
    env.reset(seed=0)
    _o, r_plain, _t, _tr, info_plain = plain.step(action)
    _o, r, term, _tr, info = env.step(action)
    assert term and r == r_plain  # the verdict never enters the reward
    assert "flight_feasible" not in info_plain
    assert isinstance(info["flight_feasible"], bool) and info["flight_tracking_error_max"] > 0
    assert np.isnan(info["flight_time"]) == info["flight_feasible"]
    assert (info["flight_reason"] == "") == info["flight_feasible"]
