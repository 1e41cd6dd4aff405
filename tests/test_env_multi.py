"""The PettingZoo fleet env: official API tests, return sums = -(fleet cost), per-agent infos."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import numpy as np
import pettingzoo
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils.conversions import parallel_to_aec

import uavplan_env as ue
from uavplan_env import multi_uav_v0
from uavplan_env.envs.info import reason_string

K = 4
M = 3  # paper-three


def no_warnings(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn(*args, **kwargs)
    assert [str(w.message) for w in caught] == []


def rollout(env, actions, seed=0):
    obs, infos = env.reset(seed=seed)
    rewards = {a: [] for a in env.possible_agents}
    last = None
    for joint in actions:
        obs, rew, term, trunc, infos = env.step(joint)
        for a, r in rew.items():
            rewards[a].append(r)
        last = infos
        if not env.agents:
            break
    return rewards, last, obs


@pytest.mark.parametrize("one_shot", [False, True])
def test_parallel_api_test(one_shot):
    no_warnings(parallel_api_test, multi_uav_v0.parallel_env(n_waypoints=K, one_shot=one_shot), num_cycles=50)


@pytest.mark.parametrize("one_shot", [False, True])
def test_aec_api_test(one_shot):
    no_warnings(api_test, multi_uav_v0.env(n_waypoints=K, one_shot=one_shot), num_cycles=50)
    no_warnings(api_test, parallel_to_aec(multi_uav_v0.parallel_env(n_waypoints=K, one_shot=one_shot)), num_cycles=50)


def test_pettingzoo_registry_makes_both_variants():
    env = pettingzoo.make("parallel", "uavplan/MultiUAVPath-v0", n_waypoints=K)
    assert isinstance(env, multi_uav_v0.raw_env) and not env.one_shot
    env = pettingzoo.make("parallel", "uavplan/MultiUAVPathOneShot-v0", n_waypoints=K)
    assert env.one_shot
    aec = pettingzoo.make("aec", "uavplan/MultiUAVPath-v0", n_waypoints=K)
    assert isinstance(aec, pettingzoo.AECEnv)


def test_pettingzoo_ids_registered_after_an_installed_check():
    # importlib.util.find_spec("pettingzoo") (an "is it installed" check, as baselines.extras makes)
    # before the first import must not lose the registration (it did: NamespaceNotFound)
    code = (
        "import importlib.util, uavplan_env\n"
        "assert importlib.util.find_spec('pettingzoo') is not None\n"
        "import pettingzoo\n"
        "assert 'uavplan/MultiUAVPath-v0' in pettingzoo.parallel_registry\n"
        "assert 'uavplan/MultiUAVPathOneShot-v0' in pettingzoo.aec_registry\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


@pytest.mark.parametrize("env_id", ["uavplan/MultiUAVPath-v0", "uavplan/MultiUAVPathOneShot-v0"])
def test_gym_make_of_a_fleet_id_says_it_is_a_pettingzoo_env(env_id):
    import gymnasium as gym

    from uavplan_env.errors import EnvConfigError

    with pytest.raises(EnvConfigError, match=r"PettingZoo envs.*multi_uav_v0\.parallel_env.*uavplan_env\.make"):
        gym.make(env_id)
    from uavplan_env.registration import make

    assert make(env_id, n_waypoints=K).one_shot == env_id.endswith("OneShot-v0")


def test_agents_and_cached_spaces():
    env = multi_uav_v0.parallel_env(n_waypoints=K)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2"]
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.action_space(a) is env.action_space(a)
        assert env.action_space(a).shape == (3,)
    assert multi_uav_v0.parallel_env(n_waypoints=K, one_shot=True).action_space("uav_1").shape == (3 * K,)


@settings(max_examples=20, deadline=None)
@given(st.lists(st.lists(st.floats(-2.0, 2.0), min_size=3 * M, max_size=3 * M), min_size=K, max_size=K))
def test_sequential_returns_sum_to_minus_fleet_cost(actions):
    env = multi_uav_v0.parallel_env(n_waypoints=K)
    joint = [{f"uav_{m}": np.array(a[3 * m : 3 * m + 3], dtype=np.float32) for m in range(M)} for a in actions]
    rewards, infos, _ = rollout(env, joint)
    assert env.agents == []
    wp = np.stack([infos[f"uav_{m}"]["waypoints"] for m in range(M)])  # (M, K, 3)
    res = ue.PathCost(env.scenario)(wp[None])
    returns = {a: sum(r, 0.0) for a, r in rewards.items()}
    assert math.isclose(sum(returns.values()), -float(res.total[0]), rel_tol=1e-9)
    for m in range(M):
        info = infos[f"uav_{m}"]
        assert math.isclose(returns[f"uav_{m}"], -float(res.per_uav_total[0, m]), rel_tol=1e-9, abs_tol=1e-9)
        assert info["cost"] == pytest.approx(float(res.per_uav_total[0, m]), rel=1e-12)
        assert {t: info[f"cost_{t}"] for t in ue.TERMS} == pytest.approx(
            {k: float(v[0, m]) for k, v in res.per_uav_terms.items()}, rel=1e-12
        )
        assert info["fleet_cost"] == pytest.approx(float(res.total[0]), rel=1e-12)
        assert info["feasible"] == bool(res.feasible[0]) and reason_string(info["reason_code"]) == str(res.reason[0])
        assert info["uav_feasible"] == bool(res.per_uav_feasible[0, m])
        assert reason_string(info["uav_reason_code"]) == str(res.per_uav_reason[0, m])


def test_one_shot_rewards_are_the_per_uav_costs():
    env = multi_uav_v0.parallel_env(n_waypoints=K, one_shot=True)
    rng = np.random.default_rng(2)
    acts = {a: rng.uniform(-1, 1, 3 * K).astype(np.float32) for a in env.possible_agents}
    rewards, infos, _ = rollout(env, [acts])
    prob = ue.PlanningProblem(env.scenario, encoding="free")
    X = np.concatenate([acts[a] for a in env.possible_agents]).astype(np.float64)
    X = prob.lower + (X + 1) / 2 * (prob.upper - prob.lower)
    res = prob.evaluate(X[None])
    wp = prob.decode(X[None])[0]
    for m, a in enumerate(env.possible_agents):
        assert rewards[a] == [pytest.approx(-float(res.per_uav_total[0, m]), rel=1e-12)]
        np.testing.assert_allclose(infos[a]["waypoints"], wp[m], atol=1e-12)
    assert sum(r[0] for r in rewards.values()) == pytest.approx(-float(res.total[0]), rel=1e-9)


def test_collision_is_charged_to_the_pair_involved():
    # two UAVs crossing at the same time: their shared J_m shows in their infos, not the third's
    sc = ue.load_scenario("paper-three")
    env = multi_uav_v0.parallel_env(scenario=sc, n_waypoints=K)
    rewards, infos, _ = rollout(env, [{a: np.zeros(3, np.float32) for a in env.possible_agents}] * K)
    coll = [infos[f"uav_{m}"]["cost_collision"] for m in range(M)]
    res = ue.PathCost(env.scenario)(np.stack([infos[f"uav_{m}"]["waypoints"] for m in range(M)])[None])
    np.testing.assert_allclose(coll, res.per_uav_terms["collision"][0], rtol=1e-12)
    assert sum(coll) == pytest.approx(float(res.terms["collision"][0]), rel=1e-12)


def test_same_seed_same_episode():
    rng = np.random.default_rng(5)
    joint = [{f"uav_{m}": rng.uniform(-1, 1, 3).astype(np.float32) for m in range(M)} for _ in range(K)]
    r1, i1, o1 = rollout(multi_uav_v0.parallel_env(n_waypoints=K), joint, seed=3)
    r2, i2, o2 = rollout(multi_uav_v0.parallel_env(n_waypoints=K), joint, seed=3)
    assert r1 == r2
    for a in r1:
        np.testing.assert_array_equal(o1[a], o2[a])
        np.testing.assert_array_equal(i1[a]["waypoints"], i2[a]["waypoints"])


def test_other_uav_offsets_in_observation():
    env = multi_uav_v0.parallel_env(n_waypoints=K, terrain_grid=3, n_threats=1)
    obs, _ = env.reset(seed=0)
    sc = env.scenario
    span = sc.box[:, 1] - sc.box[:, 0]
    o = obs["uav_1"]
    np.testing.assert_allclose(o[-6:-3], (sc.starts[0] - sc.starts[1]) / span, atol=1e-6)
    np.testing.assert_allclose(o[-3:], (sc.starts[2] - sc.starts[1]) / span, atol=1e-6)


def test_fleet_errors():
    env = multi_uav_v0.parallel_env(n_waypoints=K)
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        env.step({a: np.zeros(3, np.float32) for a in env.possible_agents})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing \\['uav_2'\\]"):
        env.step({"uav_0": np.zeros(3, np.float32), "uav_1": np.zeros(3, np.float32)})
    with pytest.raises(ValueError, match=r"actions\['uav_1'\] must have shape \(3,\)"):
        env.step({"uav_0": np.zeros(3), "uav_1": np.zeros(4), "uav_2": np.zeros(3)})
    with pytest.raises(ValueError, match="NaN or infinite"):
        env.step({"uav_0": np.zeros(3), "uav_1": np.array([0, np.nan, 0]), "uav_2": np.zeros(3)})
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="max_cycles must be None or an int >= 1"):
            multi_uav_v0.parallel_env(n_waypoints=K, max_cycles=bad)


def test_reset_option_swaps_the_fleet_scenario():
    env = multi_uav_v0.parallel_env(n_waypoints=K)
    wider = ue.load_scenario("paper-three").replace(name="wider", safe_separation=8.0)
    env.reset(seed=0, options={"scenario": wider})
    assert env.scenario.name == "wider" and env.scenario.safe_separation == 8.0
    assert env.scenario.n_waypoints == K
    with pytest.raises(ValueError, match="has 4 UAVs but this env needs exactly 3"):
        env.reset(options={"scenario": "crossing-fleet"})  # the agents are fixed at construction


def test_fleet_reset_options_and_rich_info():
    env = multi_uav_v0.parallel_env(n_waypoints=K, info="rich")
    with pytest.raises(ValueError, match=r"unknown key 'bogus'; allowed keys: 'scenario'"):
        env.reset(options={"bogus": 1})
    with pytest.raises(ValueError, match=r"unexpected keyword argument 'nope'"):
        multi_uav_v0.parallel_env(nope=1)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({a: np.ones(3, np.float32) for a in env.agents})
    for info in infos.values():
        assert info["reason"] == reason_string(info["reason_code"])
        assert info["uav_reason"] == reason_string(info["uav_reason_code"])
        assert info["cost_terms"] == {t: info[f"cost_{t}"] for t in ue.TERMS}
    flat = multi_uav_v0.parallel_env(n_waypoints=K)
    flat.reset(seed=0)
    _, _, _, _, fi = flat.step({a: np.ones(3, np.float32) for a in flat.agents})
    assert set(infos["uav_0"]) - set(fi["uav_0"]) == {"cost_terms", "reason", "uav_reason"}
    assert all(isinstance(v, (bool, int, float, np.ndarray)) for v in fi["uav_0"].values())


def test_randomized_fleet_scenarios_follow_the_seed():
    env = multi_uav_v0.parallel_env(n_waypoints=K, randomize=True)
    env.reset(seed=4)
    sc = env.scenario
    assert sc.n_uav == M and sc.n_waypoints == K
    env.reset(seed=4)
    assert env.scenario == sc
    env.reset(seed=5)
    assert env.scenario != sc
    joint = [{a: np.zeros(3, np.float32) for a in env.possible_agents}] * K
    rewards, infos, _ = rollout(env, joint, seed=6)
    wp = np.stack([infos[f"uav_{m}"]["waypoints"] for m in range(M)])
    total = float(ue.PathCost(env.scenario)(wp[None]).total[0])
    assert math.isclose(sum(sum(r, 0.0) for r in rewards.values()), -total, rel_tol=1e-9)
    no_warnings(parallel_api_test, multi_uav_v0.parallel_env(n_waypoints=K, randomize=True), num_cycles=20)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**31 - 1), st.lists(st.floats(-1.5, 1.5), min_size=3 * M * K, max_size=3 * M * K))
def test_fleet_returns_sum_to_minus_cost_on_random_scenarios(seed, flat):
    env = multi_uav_v0.parallel_env(n_waypoints=K, randomize=True, difficulty="medium")
    a = np.array(flat, dtype=np.float32).reshape(K, M, 3)
    rewards, infos, _ = rollout(env, [{f"uav_{m}": a[t, m] for m in range(M)} for t in range(K)], seed=seed)
    wp = np.stack([infos[f"uav_{m}"]["waypoints"] for m in range(M)])
    total = float(ue.PathCost(env.scenario)(wp[None]).total[0])
    assert math.isclose(sum(sum(r, 0.0) for r in rewards.values()), -total, rel_tol=1e-9)


def test_state_is_the_agents_observations_concatenated():
    env = multi_uav_v0.parallel_env(n_waypoints=K)
    obs, _ = env.reset(seed=0)
    s = env.state()
    assert s in env.state_space
    np.testing.assert_array_equal(s, np.concatenate([obs[a] for a in env.possible_agents]))
    obs, *_ = env.step({a: np.ones(3, np.float32) for a in env.agents})
    np.testing.assert_array_equal(env.state(), np.concatenate([obs[a] for a in env.possible_agents]))


@pytest.mark.parametrize("one_shot", [False, True])
def test_fleet_rgb_array_frame_and_silent_human_mode(one_shot):
    env = multi_uav_v0.parallel_env(n_waypoints=K, one_shot=one_shot, render_mode="rgb_array")
    env.reset(seed=0)
    rgb = env.render()
    assert rgb.dtype == np.uint8 and rgb.ndim == 3 and rgb.shape[2] == 3 and rgb.std() > 5
    env.step({a: env.action_space(a).sample() for a in env.agents})
    assert env.render().shape == rgb.shape
    human = multi_uav_v0.parallel_env(n_waypoints=K, one_shot=one_shot, render_mode="human")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        human.reset(seed=0)
        assert human.render() is None
    human.close()
    human.close()
