"""fleet_size: the fleet drawn per reset within the scenario's maximum, with padding and masks.

The draws (uniform size, uniform subset, nothing drawn when nothing varies), the PettingZoo env
(agents = the drawn subset, rewards sum to minus the cost of the sub-fleet that flew, checked
against ``PathCost`` of the sub-scenario holding only those UAVs), the batched env copy for copy
against it (autoreset included), TorchRL's spec checker and the SB3 refusal.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env import multi_uav_v0
from uavplan_env.envs.config import EnvConfig, EnvConfigError
from uavplan_env.envs.fleet_size import check_fleet_size, draw_masks
from uavplan_env.envs.fleet_vector import FleetVectorEnv
from uavplan_env.envs.observation import observation_size

K = 4
M = 3  # paper-three
D = observation_size(5, 3, M)  # the plain fleet observation; fleet_size adds M - 1 flags


# ---------------------------------------------------------------- the option and the draws
@pytest.mark.parametrize(
    ("value", "want"), [(None, None), (2, (2, 2)), ((1, 3), (1, 3)), ([2, 3], (2, 3)), (np.int64(1), (1, 1))]
)
def test_fleet_size_values_normalise_to_a_range(value, want):
    assert check_fleet_size(value) == want
    assert EnvConfig(fleet_size=value).fleet_size == want


@pytest.mark.parametrize("bad", [0, -1, (2, 1), (0, 2), (1, 2, 3), 1.5, True, "3", (1.0, 2), [1]])
def test_bad_fleet_size_is_one_clear_error(bad):
    with pytest.raises(EnvConfigError, match=r"fleet_size must be None, an int n >= 1 or a pair \(lo, hi\)"):
        multi_uav_v0.parallel_env(fleet_size=bad)


def test_fleet_size_above_the_scenario_fleet_and_on_single_uav_envs_is_refused():
    import gymnasium as gym

    with pytest.raises(EnvConfigError, match="fleet_size .*the scenario has 3 UAVs, got \\(1, 4\\)"):
        multi_uav_v0.parallel_env(fleet_size=(1, 4))
    with pytest.raises(EnvConfigError, match="the scenario has 3 UAVs"):
        FleetVectorEnv(2, fleet_size=4)
    with pytest.raises(EnvConfigError, match="fleet_size is a fleet-env option"):
        gym.make("uavplan/UAVPath-v0", fleet_size=1)


def test_draws_are_uniform_over_sizes_and_subsets():
    rngs = [np.random.default_rng(s) for s in range(6000)]
    masks = draw_masks(rngs, 1, 3, 3)
    assert masks.shape == (6000, 3) and masks.any(axis=1).all()
    sizes = masks.sum(axis=1)
    counts = np.bincount(sizes, minlength=4)[1:]
    # each size has probability 1/3 (2000 expected; 5 sigma ~ 183)
    assert np.abs(counts - 2000).max() < 183, counts
    for n in (1, 2):  # within a size, the 3 subsets each have probability 1/3
        rows = masks[sizes == n]
        subsets = [tuple(r) for r in rows]
        got = [subsets.count(s) for s in {tuple(r) for r in rows}]
        assert len(got) == 3
        sd = np.sqrt(len(rows) * (1 / 3) * (2 / 3))
        assert max(abs(g - len(rows) / 3) for g in got) < 5 * sd, got


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 8).flatmap(
        lambda m: st.tuples(st.just(m), st.integers(1, m)).flatmap(
            lambda t: st.tuples(st.just(t[0]), st.just(t[1]), st.integers(t[1], t[0]))
        )
    ),
    st.lists(st.integers(0, 2**32 - 1), min_size=1, max_size=6),
)
def test_batched_draws_equal_one_copy_at_a_time_and_stay_in_range(mlh, seeds):
    m, lo, hi = mlh
    masks = draw_masks([np.random.default_rng(s) for s in seeds], lo, hi, m)
    assert masks.shape == (len(seeds), m) and masks.dtype == np.bool_
    assert ((masks.sum(axis=1) >= lo) & (masks.sum(axis=1) <= hi)).all()
    for row, s in zip(masks, seeds, strict=True):  # each copy's draw depends on its own generator only
        np.testing.assert_array_equal(row, draw_masks([np.random.default_rng(s)], lo, hi, m)[0])


def test_one_draw_per_copy_and_nothing_drawn_when_nothing_varies():
    rng = np.random.default_rng(7)
    mask = draw_masks([rng], 2, 2, 4)[0]
    u = np.random.default_rng(7).random(5)  # the documented draw: one random(M + 1)
    assert mask.sum() == 2 and mask.tolist() == (np.argsort(np.argsort(u[1:])) < 2).tolist()
    assert rng.random() == np.random.default_rng(7).random(6)[5]  # exactly M + 1 numbers were used
    rng = np.random.default_rng(7)
    assert draw_masks([rng], 3, 3, 3).all()
    assert rng.random() == np.random.default_rng(7).random()  # lo == M: the stream is untouched


# ---------------------------------------------------------------- the PettingZoo env
def sub_fleet_cost(scenario, mask: np.ndarray, waypoints: np.ndarray) -> float:
    """Cost of the fleet of only the ``mask`` UAVs (in order), from a sub-scenario: the reference."""
    sub = scenario.subfleet(np.flatnonzero(mask))
    return float(ue.PathCost(sub)(waypoints[None, mask]).total[0])


@pytest.mark.parametrize("one_shot", [False, True])
@pytest.mark.parametrize("team_reward", [False, True])
def test_agents_are_the_drawn_fleet_and_the_return_is_minus_its_cost(one_shot, team_reward):
    env = multi_uav_v0.parallel_env(n_waypoints=K, fleet_size=(1, 3), one_shot=one_shot, team_reward=team_reward)
    rng = np.random.default_rng(0)
    seen = set()
    for seed in range(12):
        obs, infos = env.reset(seed=seed)
        mask = env.mask
        seen.add(tuple(mask))
        assert env.agents == [a for a, on in zip(env.possible_agents, mask, strict=True) if on]
        assert set(obs) == set(infos) == set(env.agents)
        state = env.state().reshape(M, -1)
        np.testing.assert_array_equal(state[~mask], 0.0)  # absent UAVs: zero rows of the global state
        ret = 0.0
        while env.agents:
            live = list(env.agents)
            act = {a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32) for a in live}
            obs, rew, term, trunc, info = env.step(act)
            assert set(rew) == set(term) == set(trunc) == set(info) == set(obs) == set(live)
            if team_reward:
                assert len(set(rew.values())) == 1
            ret += sum(rew.values())
        wp = info[live[0]]["waypoints"]
        flown = np.zeros((M, K, 3))
        for a in live:
            flown[env.possible_agents.index(a)] = info[a]["waypoints"]
        assert wp.shape == (K, 3)
        want = sub_fleet_cost(env.scenario, mask, flown)
        assert ret == pytest.approx(-want, rel=1e-9)
        assert info[live[0]]["fleet_cost"] == pytest.approx(want, rel=1e-12)
    assert len(seen) > 3  # the fleets vary with the seed


def test_absent_teammates_read_zero_offsets_and_flag_zero():
    for radius in (None, 1e6):
        env = multi_uav_v0.parallel_env(n_waypoints=K, fleet_size=2, teammate_radius=radius)
        plain = multi_uav_v0.parallel_env(n_waypoints=K)
        obs, _ = env.reset(seed=3)
        ref, _ = plain.reset(seed=3)
        mask = env.mask
        absent = int(np.flatnonzero(~mask)[0])
        for a in env.agents:
            i = env.possible_agents.index(a)
            others = [j for j in range(M) if j != i]
            flags = obs[a][D:]
            assert obs[a].shape == (D + M - 1,) and env.observation_space(a).contains(obs[a])
            np.testing.assert_array_equal(flags, [float(mask[j]) for j in others])
            offsets = obs[a][D - 3 * (M - 1) : D].reshape(M - 1, 3)
            np.testing.assert_array_equal(offsets[others.index(absent)], 0.0)
            present = others.index(next(j for j in others if mask[j]))
            np.testing.assert_array_equal(offsets[present], ref[a][D - 3 * (M - 1) : D].reshape(M - 1, 3)[present])
            np.testing.assert_array_equal(obs[a][: D - 3 * (M - 1)], ref[a][: D - 3 * (M - 1)])


def test_the_whole_fleet_every_time_equals_no_fleet_size():
    """fleet_size=M draws nothing: rewards and infos of fleet_size=None, the observation plus all-1 flags."""
    full = multi_uav_v0.parallel_env(n_waypoints=K, fleet_size=M, randomize=True)
    none = multi_uav_v0.parallel_env(n_waypoints=K, randomize=True)
    of, _ = full.reset(seed=5)
    on, _ = none.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(K):
        for a in none.possible_agents:
            np.testing.assert_array_equal(of[a][:D], on[a])
            np.testing.assert_array_equal(of[a][D:], 1.0)
        act = {a: rng.uniform(-1, 1, 3).astype(np.float32) for a in none.possible_agents}
        of, rf, *_, inf_f = full.step(act)
        on, rn, *_, inf_n = none.step(act)
        assert rf == rn
        for a in none.possible_agents:
            for key, v in inf_n[a].items():
                np.testing.assert_array_equal(inf_f[a][key], v)
    assert full.reset(seed=9)[0]["uav_0"][:D].tolist() == none.reset(seed=9)[0]["uav_0"].tolist()


def test_render_draws_only_the_flying_uavs():
    env = multi_uav_v0.parallel_env(n_waypoints=K, fleet_size=1, render_mode="rgb_array")
    env.reset(seed=0)
    one = env.render()
    full = multi_uav_v0.parallel_env(n_waypoints=K, render_mode="rgb_array")
    full.reset(seed=0)
    assert one.shape == full.render().shape and (one != full.render()).any()


# ---------------------------------------------------------------- the batched env, copy for copy
def _compare(kwargs: dict, steps: int, one_shot: bool = False, seed: int = 0, n: int = 4) -> None:
    vec = FleetVectorEnv(n, one_shot=one_shot, n_waypoints=K, **kwargs)
    pzs = [multi_uav_v0.parallel_env(one_shot=one_shot, n_waypoints=K, **kwargs) for _ in range(n)]
    agents = vec.possible_agents
    vobs, vinfo = vec.reset(seed=seed)
    pobs = [p.reset(seed=seed + i)[0] for i, p in enumerate(pzs)]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        for i, p in enumerate(pzs):
            np.testing.assert_array_equal(vec.mask[i], p.mask)
            np.testing.assert_array_equal(vec.state()[i], p.state())
            for a in agents:
                assert vinfo[a]["mask"][i] == (a in p.agents)
                np.testing.assert_array_equal(vobs[a][i], pobs[i][a] if a in p.agents else np.zeros(vec._obs.shape[-1]))
        act = rng.uniform(-1.3, 1.3, (n, len(agents), *vec.action_shape))
        act[~vec.mask] = 99.0  # padded agents' actions are ignored (even far out of range)
        vobs, vrew, vterm, vtrunc, vinfo = vec.step({a: act[:, j] for j, a in enumerate(agents)})
        for i, p in enumerate(pzs):
            live = list(p.agents)
            o, r, te, tr, inf = p.step({a: act[i, agents.index(a)] for a in live})
            for a in agents:
                if a not in live:
                    assert vrew[a][i] == 0.0
                    continue
                assert vrew[a][i] == r[a] and vterm[a][i] == te[a] and vtrunc[a][i] == tr[a]
                for key, want in inf[a].items():
                    if isinstance(want, dict):
                        assert {t: x[i] for t, x in vinfo[a][key].items()} == want
                    else:
                        np.testing.assert_array_equal(vinfo[a][key][i], want)
                if te[a] or tr[a]:
                    np.testing.assert_array_equal(vinfo[a]["final_obs"][i], o[a])
                    assert vinfo[a]["final_mask"][i]
            if not p.agents:  # SameStep: the vector copy drew its next fleet already
                pobs[i] = p.reset()[0]
            else:
                pobs[i] = o


@pytest.mark.parametrize(
    "kwargs",
    [
        {"fleet_size": (1, 3)},
        {"fleet_size": (1, 2), "teammate_radius": 30.0, "agent_id": True, "team_reward": True, "info": "rich"},
        {"fleet_size": (1, 3), "randomize": True},
    ],
    ids=["fleet_size", "with-options", "randomize"],
)
def test_batched_env_matches_the_pettingzoo_env_copy_for_copy(kwargs):
    _compare(kwargs, steps=3 * K + 1)  # three episodes: autoreset draws new fleets


def test_batched_one_shot_matches_copy_for_copy():
    _compare({"fleet_size": (1, 3), "agent_id": True}, steps=4, one_shot=True)


def test_batched_env_array_form_carries_the_mask():
    vec = FleetVectorEnv(5, n_waypoints=K, fleet_size=(1, 3), autoreset_mode="Disabled")
    vec.reset(seed=2)
    mask = vec.mask
    assert mask.shape == (5, M) and mask.dtype == np.bool_ and mask.any(axis=1).all()
    for _ in range(K):
        obs, reward, term, _, info = vec.step_arrays(np.ones((5, M, 3)))
        np.testing.assert_array_equal(info["mask"], mask)
        np.testing.assert_array_equal(obs[~mask], 0.0)
        np.testing.assert_array_equal(reward[~mask], 0.0)
        np.testing.assert_array_equal(info["cost"][~mask], 0.0)
    assert term.all() and "final_mask" not in info
    # the fleet returns are minus the cost of each copy's active sub-fleet
    for i in range(5):
        assert info["fleet_cost"][i, 0] == pytest.approx(
            sub_fleet_cost(vec.scenario, mask[i], info["waypoints"][i]), rel=1e-12
        )
    vec.reset(options={"reset_mask": np.array([True, False, False, False, True])})
    np.testing.assert_array_equal(vec.mask[1:4], mask[1:4])  # only the reset copies draw again


def test_sb3_vec_env_refuses_fleet_size():
    pytest.importorskip("stable_baselines3")
    from baselines.rl.supersuit_fleet import FleetSB3VecEnv

    with pytest.raises(EnvConfigError, match="FleetSB3VecEnv: fleet_size is not supported"):
        FleetSB3VecEnv(2, {"n_waypoints": K, "fleet_size": (1, 3)})


# ---------------------------------------------------------------- TorchRL
@pytest.mark.parametrize(
    "kwargs",
    [{}, {"one_shot": True, "agent_id": True}, {"max_cycles": 2, "team_reward": True}, {"randomize": True}],
)
def test_torchrl_check_env_specs_passes_with_fleet_size(kwargs):
    pytest.importorskip("torchrl")
    from torchrl.envs.utils import check_env_specs

    from uavplan_env.torchrl import FleetTorchEnv

    env = FleetTorchEnv(num_envs=4, n_waypoints=K, fleet_size=(1, 3), **kwargs)
    check_env_specs(env, seed=0)
    td = env.rollout(2 * K, break_when_any_done=False)
    mask = td["uav", "mask"]  # (4, T, M): the PettingZooWrapper(use_mask=True) key
    assert mask.shape == (4, 2 * K, M) and mask.any(-1).all()
    assert (td["next", "uav", "reward"][..., 0][~td["next", "uav", "mask"]] == 0).all()
    assert (td["uav", "observation"][~mask] == 0).all()
    assert len({tuple(m) for m in itertools.chain.from_iterable(td["uav", "mask"].tolist())}) > 1
    if kwargs.get("randomize"):
        assert len(env.scenarios) == 4
        with pytest.raises(ValueError, match="each copy plays its own scenario"):
            _ = env.scenario


def test_the_fleet_size_example_of_docs_envs_runs_as_written(tmp_path, monkeypatch):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "envs.md").read_text(encoding="utf-8")
    code = next(b for b in re.findall(r"```python\n(.*?)```", text, flags=re.S) if "fleet_size=(1, 3)" in b)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/envs.md", "exec"), {"__name__": "docs_envs_fleet_size"})


def test_benchmarl_vector_task_feeds_only_observations_and_the_other_forms_refuse_fleet_size(tmp_path):
    pytest.importorskip("benchmarl")
    from baselines.rl.benchmarl_fleet import UAVFleetTask, UAVFleetVectorTask, train_benchmarl

    task = UAVFleetVectorTask.MULTI_UAV_PATH.get_task({"n_waypoints": K, "fleet_size": (1, 3)})
    env = task.get_env_fun(3, True, 0, "cpu")()
    assert ("uav", "mask") in env.observation_spec.keys(True, True)
    assert list(task.observation_spec(env)["uav"].keys()) == ["observation"]  # the models' only input
    pz = UAVFleetTask.MULTI_UAV_PATH.get_task({"n_waypoints": K, "fleet_size": (1, 3)})
    with pytest.raises(EnvConfigError, match="UAVFleetTask .*fleet_size is not supported"):
        pz.get_env_fun(1, True, 0, "cpu")
    with pytest.raises(EnvConfigError, match="train_benchmarl: fleet_size is not supported"):
        train_benchmarl("mappo", frames=2_000, out=tmp_path, env_kwargs={"fleet_size": 2})


@pytest.mark.parametrize("one_shot", [False, True])
def test_one_batched_cost_call_per_step_carries_the_mask(one_shot):
    vec = FleetVectorEnv(8, n_waypoints=K, fleet_size=(1, 3), one_shot=one_shot)
    vec.reset(seed=0)
    owner = vec._world if one_shot else vec._world.planner  # who holds the cost model it calls
    real, calls = owner.cost, []

    class Spy:
        def __call__(self, wp, **kw):
            calls.append((np.shape(wp), kw["active"].copy()))
            return real(wp, **kw)

    owner.cost = Spy()
    mask = vec.mask
    vec.step(np.zeros((8, M, *vec.action_shape)))
    assert len(calls) == 1 and calls[0][0] == (8, M, K, 3)  # all 8 fleets in one call ...
    np.testing.assert_array_equal(calls[0][1], mask)  # ... with each copy's fleet as the active mask
