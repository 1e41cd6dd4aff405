"""The fleet options MARL papers vary (teammate_radius, agent_id, team_reward, fleet_size, max_cycles): PettingZoo's
own checkers pass with each, and each does what its docstring says."""

from __future__ import annotations

import functools
import types

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, seed_test

from uavplan_env import multi_uav_v0
from uavplan_env.envs.config import EnvConfigError
from uavplan_env.envs.observation import observation_size

K = 6  # longer than max_cycles_test's 4 cycles, so the truncation is what ends its episodes
OPTIONS = [
    {},
    {"teammate_radius": 25.0},
    {"agent_id": True},
    {"team_reward": True},
    {"teammate_radius": 25.0, "agent_id": True, "team_reward": True},
    # fleet_size: max_cycles_test asserts on the MEDIAN step count over possible_agents, so more than
    # half of them must fly (2 or 3 of 3); the other checkers also run with single-UAV fleets below
    {"fleet_size": (2, 3)},
    {"fleet_size": (2, 3), "teammate_radius": 25.0, "agent_id": True, "team_reward": True},
]


def module(**options):
    """A stand-in for ``multi_uav_v0`` whose envs carry ``options`` (what PettingZoo's tests take)."""
    par = functools.partial(multi_uav_v0.parallel_env, n_waypoints=K, **options)
    aec = functools.partial(multi_uav_v0.env, n_waypoints=K, **options)
    return types.SimpleNamespace(parallel_env=par, env=aec)


# with fleet_size, UAVs that do not fly an episode never act, so they never terminate: parallel_api_test
# then warns "No agents present but not all possible_agents are terminated or truncated" (it assumes
# every possible agent takes part in every episode); that warning, and only it, is expected here
ABSENT_AGENTS = "ignore:No agents present but not all possible_agents are terminated or truncated"


@pytest.mark.filterwarnings(ABSENT_AGENTS)
@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: ",".join(o) or "defaults")
def test_pettingzoo_checkers_pass(options):
    mod = module(**options)
    parallel_api_test(mod.parallel_env(), num_cycles=20)
    api_test(mod.env(), num_cycles=20)
    seed_test(mod.env, num_cycles=20)
    parallel_seed_test(mod.parallel_env, num_cycles=20)
    max_cycles_test(mod)
    render_test(mod.env)


@pytest.mark.filterwarnings(ABSENT_AGENTS)
@pytest.mark.parametrize("options", [{}, {"teammate_radius": 25.0, "agent_id": True, "team_reward": True}])
def test_pettingzoo_checkers_pass_with_fleets_of_one_to_all(options):
    mod = module(fleet_size=(1, 3), **options)
    parallel_api_test(mod.parallel_env(), num_cycles=20)
    api_test(mod.env(), num_cycles=20)
    seed_test(mod.env, num_cycles=20)
    parallel_seed_test(mod.parallel_env, num_cycles=20)
    render_test(mod.env)


@pytest.mark.filterwarnings(ABSENT_AGENTS)
@pytest.mark.parametrize(
    "options",
    [{}, pytest.param({"fleet_size": (2, 3), "teammate_radius": 25.0, "agent_id": True}, marks=pytest.mark.slow)],
)
def test_pettingzoo_checkers_pass_on_the_one_shot_fleet_but_max_cycles_test_is_for_sequential_envs(options):
    """docs/envs.md: every checker but ``max_cycles_test`` passes on the one-shot fleet env; that one
    asserts an episode lasts ``max_cycles`` steps, and a one-shot episode is one step."""
    mod = module(one_shot=True, **options)
    parallel_api_test(mod.parallel_env(), num_cycles=20)
    api_test(mod.env(), num_cycles=20)
    seed_test(mod.env, num_cycles=20)
    parallel_seed_test(mod.parallel_env, num_cycles=20)
    render_test(mod.env)
    with pytest.raises(AssertionError):
        max_cycles_test(mod)


def test_max_cycles_truncates_and_the_return_is_minus_the_completed_fleet_cost():
    env = multi_uav_v0.parallel_env(n_waypoints=K, max_cycles=2)
    env.reset(seed=0)
    total = 0.0
    for step in range(2):
        _, rew, term, trunc, info = env.step({a: np.full(3, 0.5, np.float32) for a in env.agents})
        total += sum(rew.values())
        assert not any(term.values()) and all(trunc.values()) == (step == 1)
    assert env.agents == []
    # truncated: the return is minus the cost of the fleet completed straight from the placed waypoints
    assert total == pytest.approx(-info["uav_0"]["fleet_cost"], rel=1e-12)
    # a limit longer than the episode changes nothing: it terminates after K steps
    env = multi_uav_v0.parallel_env(n_waypoints=K, max_cycles=50)
    env.reset(seed=0)
    for _ in range(K):
        _, _, term, trunc, _ = env.step({a: np.zeros(3, np.float32) for a in env.agents})
    assert all(term.values()) and not any(trunc.values())


def test_teammate_radius_hides_far_teammates():
    near = multi_uav_v0.parallel_env(n_waypoints=K, teammate_radius=1e-3)
    far = multi_uav_v0.parallel_env(n_waypoints=K, teammate_radius=1e6)
    plain = multi_uav_v0.parallel_env(n_waypoints=K)
    size = observation_size(5, 3, 3)
    on, _ = near.reset(seed=0)
    of, _ = far.reset(seed=0)
    op, _ = plain.reset(seed=0)
    for a in plain.possible_agents:
        assert on[a].shape == of[a].shape == (size + 2,) and op[a].shape == (size,)
        np.testing.assert_array_equal(of[a][:size], op[a])  # all visible: the plain observation ...
        np.testing.assert_array_equal(of[a][size:], [1.0, 1.0])  # ... and two visibility flags of 1
        np.testing.assert_array_equal(on[a][size - 6 : size], np.zeros(6))  # hidden: offsets read 0
        np.testing.assert_array_equal(on[a][size:], [0.0, 0.0])
        np.testing.assert_array_equal(on[a][: size - 6], op[a][: size - 6])
        assert near.observation_space(a).contains(on[a])


def test_agent_id_is_a_one_hot_tail():
    env = multi_uav_v0.parallel_env(n_waypoints=K, agent_id=True)
    obs, _ = env.reset(seed=0)
    for i, a in enumerate(env.possible_agents):
        np.testing.assert_array_equal(obs[a][-3:], np.eye(3)[i])
    obs, *_ = env.step({a: np.zeros(3, np.float32) for a in env.agents})
    np.testing.assert_array_equal(obs["uav_2"][-3:], [0.0, 0.0, 1.0])


def test_team_reward_is_the_fleet_reward_shared_equally():
    team = multi_uav_v0.parallel_env(n_waypoints=K, team_reward=True)
    own = multi_uav_v0.parallel_env(n_waypoints=K)
    team.reset(seed=0)
    own.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(K):
        act = {a: rng.uniform(-1, 1, 3).astype(np.float32) for a in own.possible_agents}
        _, rt, *_ = team.step(act)
        _, ro, *_ = own.step(act)
        assert len(set(rt.values())) == 1
        assert sum(rt.values()) == pytest.approx(sum(ro.values()), rel=1e-12)


def test_bad_option_values_and_single_uav_envs_refuse_fleet_options():
    import gymnasium as gym

    with pytest.raises(EnvConfigError, match=r"teammate_radius must be None or a number in \(0, 1e\+10\]"):
        multi_uav_v0.parallel_env(teammate_radius=0)
    with pytest.raises(EnvConfigError, match="agent_id must be True or False"):
        multi_uav_v0.parallel_env(agent_id=1)
    with pytest.raises(EnvConfigError, match="team_reward is a fleet-env option"):
        gym.make("uavplan/UAVPath-v0", team_reward=True)
