"""The MO-Gymnasium envs: built by mo_gymnasium.make, Gymnasium's check_env, reward_space, the
vector's meaning (objectives and penalty of the flown path), LinearReward == the scalar env's
reward, and uavplan_env importable without mo_gymnasium."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uavplan_env as ue
from uavplan_env.registration import MO_SINGLE, SINGLE

mo_gym = pytest.importorskip("mo_gymnasium")
from mo_gymnasium.wrappers import LinearReward  # noqa: E402

IDS = list(MO_SINGLE.ids)


@pytest.mark.parametrize("env_id", IDS)
def test_mo_gymnasium_make_builds_it_and_check_env_passes(env_id):
    env = mo_gym.make(env_id)
    u = env.unwrapped
    assert u.reward_space.shape == (5,) and u.reward_names == ("length", "height", "turning", "threat", "penalty")
    np.testing.assert_array_equal(u.reward_weights, [0.4, 0.4, 0.2, 0.0, 1.0])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(u)
    # the only complaint of Gymnasium's checker: the reward is a vector (MO-Gymnasium's convention)
    assert all("reward returned by `step()` must be a float" in str(w.message) for w in caught)
    obs, _ = env.reset(seed=0)
    _, r, *_ = env.step(env.action_space.sample())
    assert r.shape == (5,) and u.reward_space.contains(r)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("env_id", IDS)
def test_linear_reward_with_the_scenario_weights_is_the_scalar_reward(env_id, seed):
    scalar = gym.make(SINGLE.id("oneshot" if "OneShot" in env_id else "sequential"))
    env = mo_gym.make(env_id)
    lin = LinearReward(mo_gym.make(env_id), weight=env.unwrapped.reward_weights)
    lin.reset(seed=seed)
    scalar.reset(seed=seed)
    rng = np.random.default_rng(seed)
    done, total, vec = False, 0.0, np.zeros(5)
    while not done:
        a = rng.uniform(-1, 1, scalar.action_space.shape).astype(np.float32)
        _, r_lin, done, _, info = lin.step(a)
        _, r, done_s, _, info_s = scalar.step(a)
        assert done == done_s and info["cost"] == info_s["cost"]
        # the same number to float rounding (a dot product sums in another order)
        assert r_lin == pytest.approx(r, rel=1e-12, abs=1e-12 * max(1.0, abs(info["cost"])))
        total += r
        vec += info["vector_reward"]
    # the vector return is minus (objectives, penalty) of the flown path
    p = ue.PlanningProblem(scalar.unwrapped.scenario, encoding="free")
    res = p.evaluate_objectives(p.encode(info["waypoints"][None, None]))
    np.testing.assert_allclose(-vec, np.append(res.F[0], res.penalty[0]), rtol=1e-9, atol=1e-9)
    assert -total == pytest.approx(res.cost.total[0], rel=1e-12)


def test_objectives_and_band_are_arguments_and_bad_ones_are_one_error():
    env = mo_gym.make(MO_SINGLE.oneshot, objectives="length-threat", band=5.0)
    assert env.unwrapped.reward_names == ("length", "threat", "penalty")
    from uavplan_env.errors import ArgumentError

    with pytest.raises(ArgumentError, match="unknown objective 'speed'"):
        mo_gym.make(MO_SINGLE.oneshot, objectives="length,speed")
    with pytest.raises(ArgumentError, match="band"):
        mo_gym.make(MO_SINGLE.oneshot, band=0.0)


def test_uavplan_env_imports_and_builds_scalar_envs_without_mo_gymnasium():
    code = (
        "import sys; sys.modules['mo_gymnasium'] = None\n"
        "import gymnasium as gym, uavplan_env\n"
        "env = gym.make('uavplan/MOUAVPathOneShot-v0'); env.reset(seed=0)\n"
        "print(env.step(env.action_space.sample())[1].shape)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(5,)"
