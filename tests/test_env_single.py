"""The single-UAV Gymnasium envs: API checkers, the return = -cost identity, decoding, errors."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env.envs import UAVPathEnv
from uavplan_env.envs.config import EnvConfig, EnvConfigError
from uavplan_env.envs.info import reason_code, reason_codes, reason_string, reason_table
from uavplan_env.envs.observation import observation_size
from uavplan_env.world import spline

IDS = ["uavplan/UAVPath-v0", "uavplan/UAVPathOneShot-v0"]
K = 5  # waypoints in most tests: short episodes, same code paths


def rollout(env, actions, seed=None, options=None):
    """Run one episode; returns (obs list, rewards, infos, terminated flags)."""
    obs, info = env.reset(seed=seed, options=options)
    out_obs, rewards, infos, flags = [obs], [], [info], []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        assert trunc is False
        out_obs.append(obs)
        rewards.append(r)
        infos.append(info)
        flags.append(term)
        if term:
            break
    return out_obs, rewards, infos, flags


def undiscounted(rewards):
    g = 0.0
    for r in rewards:
        g += r  # the running sum, in order, as Monitor and every RL library computes it
    return g


def rescore(env, waypoints):
    return float(ue.PathCost(env.unwrapped.scenario)(np.asarray(waypoints)[None, None]).total[0])


# --------------------------------------------------------------------------------------- checkers
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_passes_without_warnings(env_id):
    env = gym.make(env_id, n_waypoints=K)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_registration_is_idempotent_and_make_works_with_module_prefix(env_id):
    from uavplan_env import registration

    spec = gym.spec(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # re-registering would warn "Overriding environment"
        registration.register_envs()
    assert gym.spec(env_id) is spec
    assert spec.vector_entry_point is not None
    env = gym.make(f"uavplan_env:{env_id}", n_waypoints=K)
    assert env.unwrapped.n_waypoints == K


# ------------------------------------------------------------------------------ return == -cost
@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3), min_size=K, max_size=K))
def test_sequential_return_equals_minus_cost_of_flown_path(actions):
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K)
    _, rewards, infos, flags = rollout(env, [np.array(a, dtype=np.float32) for a in actions], seed=0)
    assert flags == [False] * (K - 1) + [True]
    cost = rescore(env, infos[-1]["waypoints"])
    assert math.isclose(undiscounted(rewards), -cost, rel_tol=1e-9)
    assert infos[-1]["cost"] == pytest.approx(cost, rel=1e-12)
    terms = ue.PathCost(env.unwrapped.scenario)(infos[-1]["waypoints"][None, None]).terms
    assert {t: infos[-1][f"cost_{t}"] for t in ue.TERMS} == pytest.approx(
        {k: float(v[0]) for k, v in terms.items()}, rel=1e-12
    )


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3 * K, max_size=3 * K), st.integers(0, 2**31 - 1))
def test_one_shot_reward_is_minus_cost_of_decoded_path(action, seed):
    env = gym.make("uavplan/UAVPathOneShot-v0", n_waypoints=K)
    a = np.array(action, dtype=np.float32)
    _, rewards, infos, flags = rollout(env, [a], seed=seed)
    prob = ue.PlanningProblem(env.unwrapped.scenario, encoding="free")
    X = prob.lower + (a.astype(np.float64) + 1.0) / 2.0 * (prob.upper - prob.lower)
    np.testing.assert_allclose(infos[-1]["waypoints"], prob.decode(X)[0, 0], rtol=0, atol=1e-12)
    res = prob.evaluate(X[None])
    assert flags == [True]
    assert rewards[0] == pytest.approx(-float(res.total[0]), rel=1e-12)
    assert infos[-1]["feasible"] == bool(res.feasible[0])
    assert infos[-1]["is_success"] == infos[-1]["feasible"]
    assert reason_string(infos[-1]["reason_code"]) == str(res.reason[0])


def test_each_reward_is_the_drop_of_the_completed_path_cost():
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K)
    rng = np.random.default_rng(3)
    _, rewards, infos, _ = rollout(env, rng.uniform(-1, 1, (K, 3)).astype(np.float32), seed=0)
    phi = [i["cost"] for i in infos[1:]]
    assert rewards[0] == pytest.approx(-phi[0], rel=1e-12)
    for t in range(1, K):
        assert rewards[t] == pytest.approx(phi[t - 1] - phi[t], rel=1e-9, abs=1e-9 * abs(phi[t]))


def test_zero_actions_fly_the_problems_straight_line_and_pay_once():
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K)
    _, rewards, infos, _ = rollout(env, np.zeros((K, 3), dtype=np.float32), seed=0)
    prob = ue.PlanningProblem(env.unwrapped.scenario, encoding="free")
    line = prob.straight_line()[0]
    np.testing.assert_allclose(infos[-1]["waypoints"], line, rtol=0, atol=1e-12)
    cost = rescore(env, line)
    assert rewards[0] == pytest.approx(-cost, rel=1e-12)
    assert rewards[1:] == [0.0] * (K - 1)  # the completed path never changes


def test_first_action_decodes_to_a_bounded_move_from_the_nominal_waypoint():
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K, move_scale=1.5)
    sc = env.unwrapped.scenario
    env.reset(seed=0)
    a = np.array([1.0, -1.0, 0.5], dtype=np.float32)
    env.step(a)
    g = spline.greville(K + 2)
    start, goal = sc.starts[0], sc.goals[0]
    span = sc.box[:, 1] - sc.box[:, 0]
    want = start + (goal - start) * g[1] + a.astype(np.float64) * 1.5 * span / (K + 1)
    want = np.clip(want, sc.box[:, 0], sc.box[:, 1])
    got = env.unwrapped._planner.waypoints[0, 0, 0]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    # the UAV cannot leave the map: a full move down from the start is clipped to the floor
    env.reset()
    env.step(np.array([-1, -1, -1], dtype=np.float32))
    assert (env.unwrapped._planner.waypoints[0, 0, 0] >= sc.box[:, 0]).all()


def test_out_of_range_actions_are_clipped():
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K)
    big = np.array([[5.0, -3.0, 2.0]] * K, dtype=np.float32)
    _, r_big, i_big, _ = rollout(env, big, seed=0)
    _, r_one, i_one, _ = rollout(env, np.clip(big, -1, 1), seed=0)
    assert r_big == r_one
    np.testing.assert_array_equal(i_big[-1]["waypoints"], i_one[-1]["waypoints"])


# --------------------------------------------------------------------------------------- errors
@pytest.mark.parametrize("env_id,shape", [("uavplan/UAVPath-v0", (3,)), ("uavplan/UAVPathOneShot-v0", (3 * K,))])
def test_bad_actions_raise_clear_errors(env_id, shape):
    env = gym.make(env_id, n_waypoints=K).unwrapped
    env.reset(seed=0)
    bad = np.zeros(shape, dtype=np.float32)
    bad[0] = np.nan
    with pytest.raises(ValueError, match="NaN or infinite"):
        env.step(bad)
    bad[0] = np.inf
    with pytest.raises(ValueError, match="NaN or infinite"):
        env.step(bad)
    with pytest.raises(ValueError, match=rf"shape \({shape[0]},\)"):
        env.step(np.zeros(shape[0] + 1, dtype=np.float32))


@pytest.mark.parametrize("env_id", IDS)
def test_stepping_after_the_end_asks_for_reset(env_id):
    env = gym.make(env_id, n_waypoints=K).unwrapped
    env.reset(seed=0)
    term = False
    while not term:
        _, _, term, _, _ = env.step(env.action_space.sample())
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        env.step(env.action_space.sample())
    env.reset()
    env.step(env.action_space.sample())  # fine again


def test_bad_arguments_name_the_argument():
    with pytest.raises(ValueError, match="n_waypoints"):
        gym.make("uavplan/UAVPath-v0", n_waypoints=0)
    with pytest.raises(ValueError, match="difficulty"):
        gym.make("uavplan/UAVPath-v0", difficulty="extreme")
    with pytest.raises(ValueError, match="move_scale"):
        gym.make("uavplan/UAVPath-v0", move_scale=-1.0)
    with pytest.raises(ValueError, match="render_mode"):
        UAVPathEnv(render_mode="ansi")  # (gym.make would first warn that "ansi" is not listed)
    with pytest.raises(ValueError, match="terrain_grid"):
        gym.make("uavplan/UAVPath-v0", terrain_grid=4)
    with pytest.raises(ValueError, match="exactly 1"):
        gym.make("uavplan/UAVPath-v0", scenario="paper-three")
    with pytest.raises(ValueError, match="scenario"):
        gym.make("uavplan/UAVPath-v0", scenario="no-such-scenario")
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'bogus'; allowed: scenario, n_waypoints"):
        gym.make("uavplan/UAVPath-v0", bogus=1)
    with pytest.raises(ValueError, match="info must be one of"):
        gym.make("uavplan/UAVPathOneShot-v0", info="verbose")


@pytest.mark.parametrize("env_id", IDS)
def test_unknown_reset_option_names_it_and_the_allowed_keys(env_id):
    env = gym.make(env_id, n_waypoints=K)
    with pytest.raises(ValueError, match=r"unknown key 'bogus'; allowed keys: 'scenario'"):
        env.reset(options={"bogus": 1})
    with pytest.raises(ValueError, match="reset options must be a dict"):
        env.reset(options=["scenario"])
    env.reset(options={})  # empty is fine


def test_config_object_defaults_are_written_once():
    """gym.make kwargs, config=EnvConfig(...) and the signature defaults are one and the same."""
    a = gym.make("uavplan/UAVPath-v0").unwrapped
    assert a.config == EnvConfig()
    b = gym.make("uavplan/UAVPath-v0", config=EnvConfig(n_waypoints=K), move_scale=2.0).unwrapped
    assert b.config == EnvConfig(n_waypoints=K, move_scale=2.0) and b.n_waypoints == K
    assert EnvConfig(n_waypoints=np.int64(3)).n_waypoints == 3
    with pytest.raises(EnvConfigError, match="config must be an EnvConfig"):
        UAVPathEnv("paper-single")


@pytest.mark.parametrize("env_id", IDS)
def test_flat_info_is_numeric_and_rich_info_adds_the_readable_keys(env_id):
    flat = gym.make(env_id, n_waypoints=K, scenario="dense-threats")
    rich = gym.make(env_id, n_waypoints=K, scenario="dense-threats", info="rich")
    actions = np.random.default_rng(5).uniform(-1, 1, (K, *flat.action_space.shape)).astype(np.float32)
    _, _, fi, _ = rollout(flat, actions, seed=0)
    _, _, ri, _ = rollout(rich, actions, seed=0)
    for f, r in zip(fi[1:], ri[1:], strict=True):
        for key, value in f.items():  # flat: numbers and fixed-shape float arrays only
            assert isinstance(value, (bool, int, float, np.ndarray)), key
            np.testing.assert_array_equal(value, r[key])
        assert set(r) - set(f) == {"cost_terms", "reason"}
        assert r["cost_terms"] == {t: f[f"cost_{t}"] for t in ue.TERMS}
        assert r["reason"] == reason_string(f["reason_code"]) and f["feasible"] == (f["reason_code"] == 0)
        assert f["waypoints"].shape == (K, 3)
        # the info's path is the completed path its cost scores, at every step
        assert f["cost"] == pytest.approx(rescore(flat, f["waypoints"]), rel=1e-12)


def test_reason_codes_are_the_category_bits():
    table = reason_table()
    assert len(table) == 2 ** len(ue.CATEGORIES) and table[0] == ""
    for i, c in enumerate(ue.CATEGORIES):  # one bit per category, in CATEGORIES order
        assert reason_code(c) == 1 << i and reason_string(1 << i) == c
    both = f"{ue.CATEGORIES[0]}+{ue.CATEGORIES[-1]}"
    assert reason_code(both) == 1 | 1 << (len(ue.CATEGORIES) - 1)
    np.testing.assert_array_equal(reason_codes(np.array([["", both]])), [[0, reason_code(both)]])
    with pytest.raises(ValueError, match="unknown reason 'nope'"):
        reason_codes(np.array(["", "nope"]))
    # the code of every result string the cost model emits on a random population
    sc = ue.load_scenario("dense-threats")
    prob = ue.PlanningProblem(sc, encoding="free")
    X = prob.lower + np.random.default_rng(0).random((64, prob.dim)) * (prob.upper - prob.lower)
    res = prob.evaluate(X)
    codes = reason_codes(res.reason)
    assert [reason_string(c) for c in codes] == [str(r) for r in res.reason]
    assert ((codes == 0) == np.asarray(res.feasible)).all()


# ---------------------------------------------------------------------- scenarios, determinism
def test_reset_option_swaps_the_scenario_and_keeps_the_spaces():
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K)
    env.reset(seed=0)
    assert env.unwrapped.scenario.name == "paper-single"
    obs, _ = env.reset(options={"scenario": "dense-threats"})
    sc = env.unwrapped.scenario
    assert sc.name == "dense-threats" and sc.n_waypoints == K
    assert obs in env.observation_space
    _, rewards, infos, _ = rollout(env, np.zeros((K, 3), dtype=np.float32), options={"scenario": "dense-threats"})
    assert undiscounted(rewards) == pytest.approx(-rescore(env, infos[-1]["waypoints"]), rel=1e-9)
    env.reset()  # no option: the swapped scenario stays
    assert env.unwrapped.scenario.name == "dense-threats"


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_episode(env_id):
    actions = np.random.default_rng(0).uniform(-1, 1, (K,) + gym.spec(env_id).make(n_waypoints=K).action_space.shape)
    runs = []
    for _ in range(2):
        env = gym.make(env_id, n_waypoints=K)
        runs.append(rollout(env, actions.astype(np.float32), seed=7))
    (o1, r1, i1, _), (o2, r2, i2, _) = runs
    assert r1 == r2
    for a, b in zip(o1, o2, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(i1[-1]["waypoints"], i2[-1]["waypoints"])


# ---------------------------------------------------------------------------------- observation
def test_observation_fields_at_the_start_and_after_a_step():
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K, n_threats=2, terrain_grid=3)
    sc = env.unwrapped.scenario
    obs, _ = env.reset(seed=0)
    assert obs.shape == (observation_size(3, 2),) and obs.dtype == np.float32
    lo, hi = sc.box[:, 0], sc.box[:, 1]
    span = hi - lo
    s, g = sc.starts[0], sc.goals[0]
    np.testing.assert_allclose(obs[0:3], 2 * (s - lo) / span - 1, atol=1e-6)
    np.testing.assert_allclose(obs[3:6], (g - s) / span, atol=1e-6)
    assert obs[6] == 0.0
    h = float(ue.PathCost(sc).terrain_height(s[0], s[1]))
    assert obs[7] == pytest.approx((s[2] - h) / span[2], abs=5e-3)  # raster interpolation
    # the nearest threats, by horizontal distance minus radius, brute force
    rows = [(x, y, r, r, 1.0) for x, y, r in sc.radars] + [(x, y, r, hh, -1.0) for x, y, r, hh in sc.nofly]
    rows.sort(key=lambda t: math.hypot(t[0] - s[0], t[1] - s[1]) - t[2])
    feats = obs[8 + 9 :].reshape(2, 5)
    for (x, y, r, top, kind), f in zip(rows[:2], feats, strict=True):
        np.testing.assert_allclose(
            f,
            [(x - s[0]) / span[0], (y - s[1]) / span[1], np.clip((top - s[2]) / span[2], -1, 1), r / span[0], kind],
            atol=1e-6,
        )
    obs, *_ = env.step(np.zeros(3, dtype=np.float32))
    assert obs[6] == pytest.approx(1 / K)
    w = env.unwrapped._planner.waypoints[0, 0, 0]
    np.testing.assert_allclose(obs[0:3], 2 * (w - lo) / span - 1, atol=1e-6)
    assert obs in env.observation_space


# -------------------------------------------------------------------------------------- render
@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_frame_is_a_nonblank_uint8_image(env_id):
    env = gym.make(env_id, n_waypoints=K, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    rgb = env.render()
    assert rgb.dtype == np.uint8 and rgb.ndim == 3 and rgb.shape[2] == 3
    assert rgb.shape[0] > 50 and rgb.shape[1] > 50
    assert rgb.std() > 5  # not a blank canvas


@pytest.mark.parametrize("env_id", IDS)
def test_human_mode_is_silent_headless(env_id):
    env = gym.make(env_id, n_waypoints=K, render_mode="human")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.reset(seed=0)
        env.step(env.action_space.sample())
        assert env.render() is None
    env.close()
    env.close()


def test_local_terrain_grid_matches_the_models_terrain():
    from uavplan_env.envs.observation import ObservationBuilder

    sc = ue.load_scenario("paper-single")
    cost = ue.PathCost(sc)
    b = ObservationBuilder(sc, cost, terrain_grid=5, terrain_spacing=0.06, n_threats=3)
    rng = np.random.default_rng(0)
    lo, hi = sc.box[:, 0], sc.box[:, 1]
    pos = lo + rng.random((200, 3)) * (hi - lo)
    pos[:4, :2] = [[lo[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]], [hi[0], lo[1]]]  # corners: clamped grid
    got = b.terrain_heights(pos)
    ticks = (np.arange(5) - 2) * 0.06 * (hi[0] - lo[0])
    dx, dy = (a.ravel() for a in np.meshgrid(ticks, ticks, indexing="ij"))
    x = np.clip(pos[:, :1] + dx, lo[0], hi[0])
    y = np.clip(pos[:, 1:2] + dy, lo[1], hi[1])
    exact = cost.terrain_height(x, y)
    err = np.abs(got - exact)
    assert err.max() < 1.0 and err.mean() < 0.15  # bilinear on 1-unit cells over peaks of width >= 6.6
    # on raster nodes the interpolation is exact
    node = np.array([[lo[0] + 12 * b.cell, lo[1] + 30 * b.cell, 50.0]])
    x0 = np.clip(node[:, :1] + dx, lo[0], hi[0])
    y0 = np.clip(node[:, 1:2] + dy, lo[1], hi[1])
    np.testing.assert_allclose(b.terrain_heights(node), cost.terrain_height(x0, y0), rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- randomised scenarios
@pytest.mark.parametrize("env_id", IDS)
def test_randomized_scenarios_follow_the_seed(env_id):
    env = gym.make(env_id, n_waypoints=K, randomize=True)
    o1, _ = env.reset(seed=1)
    sc1 = env.unwrapped.scenario
    o1b, _ = env.reset(seed=1)
    assert env.unwrapped.scenario == sc1 and sc1.n_waypoints == K and sc1.n_uav == 1
    np.testing.assert_array_equal(o1, o1b)
    o2, _ = env.reset(seed=2)
    assert env.unwrapped.scenario != sc1
    assert not np.array_equal(o1, o2)
    env.reset()  # no seed: the generator moves on, a third scenario
    assert env.unwrapped.scenario not in (sc1,)
    rng = np.random.default_rng(0)
    _, rewards, infos, _ = rollout(env, rng.uniform(-1, 1, (K, *env.action_space.shape)).astype(np.float32), seed=5)
    assert math.isclose(undiscounted(rewards), -rescore(env, infos[-1]["waypoints"]), rel_tol=1e-9)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_randomized(env_id):
    env = gym.make(env_id, n_waypoints=K, randomize=True, difficulty="hard")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []


@settings(max_examples=20, deadline=None)
@given(
    st.integers(0, 2**31 - 1),
    st.sampled_from(["easy", "medium", "hard"]),
    st.lists(st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3), min_size=K, max_size=K),
)
def test_return_equals_minus_cost_on_random_scenarios(seed, difficulty, actions):
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K, randomize=True, difficulty=difficulty)
    _, rewards, infos, _ = rollout(env, [np.array(a, dtype=np.float32) for a in actions], seed=seed)
    assert math.isclose(undiscounted(rewards), -rescore(env, infos[-1]["waypoints"]), rel_tol=1e-9)


def test_scenario_without_threats_and_minimal_layout():
    sc = ue.load_scenario("paper-single").replace(radars=np.zeros((0, 3)), nofly=np.zeros((0, 4)))
    env = gym.make("uavplan/UAVPath-v0", scenario=sc, n_waypoints=K, terrain_grid=1, n_threats=2)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (observation_size(1, 2),)
    np.testing.assert_array_equal(obs[9:], 0.0)  # both threat slots empty
    assert obs[7] == pytest.approx(-obs[8])  # a 1 x 1 grid is the point under the UAV
    _, rewards, infos, _ = rollout(env, np.zeros((K, 3), dtype=np.float32))
    assert undiscounted(rewards) == pytest.approx(-rescore(env, infos[-1]["waypoints"]), rel=1e-9)
    env = gym.make("uavplan/UAVPath-v0", n_waypoints=K, n_threats=0)
    assert env.observation_space.shape == (observation_size(5, 0),)


def test_one_uav_terrain_path_equals_the_batched_path():
    from uavplan_env.envs.observation import ObservationBuilder

    sc = ue.load_scenario("paper-single")
    b = ObservationBuilder(sc, ue.PathCost(sc), terrain_grid=5, terrain_spacing=0.06, n_threats=3)
    pos = sc.box[:, 0] + np.random.default_rng(1).random((64, 3)) * (sc.box[:, 1] - sc.box[:, 0])
    pos[0, :2] = sc.box[:2, 1]  # the far corner: the last cell
    batched = b.terrain_heights(pos)
    one = np.concatenate([b.terrain_heights(pos[i : i + 1]) for i in range(len(pos))])
    np.testing.assert_allclose(one, batched, rtol=0, atol=1e-12)
