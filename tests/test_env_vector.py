"""The native vector envs: same numbers as SyncVectorEnv, one batched cost call per step."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.envs import UAVPathOneShotVectorEnv, UAVPathVectorEnv
from uavplan_env.envs.config import EnvConfigError

K = 4
N = 3


def make_pair(env_id, autoreset_mode="NextStep", **kwargs):
    native = gym.make_vec(
        env_id, num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=autoreset_mode, **kwargs
    )
    sync = gym.make_vec(
        env_id, num_envs=N, vectorization_mode="sync", vector_kwargs={"autoreset_mode": autoreset_mode}, **kwargs
    )
    return native, sync


def assert_same(a, b, path="info"):
    """Equal structure; float arrays equal to 1e-12 relative (batched vs single matmuls)."""
    if isinstance(a, dict):
        assert set(a) == set(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}[{k!r}]")
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype, f"{path}: {a.shape} {a.dtype} != {b.shape} {b.dtype}"
    if a.dtype == object:
        for x, y in zip(a.ravel(), b.ravel(), strict=True):
            if x is None or y is None:
                assert x is None and y is None, path
            else:
                assert_same(x, y, path) if isinstance(x, (dict, np.ndarray)) else None
                assert isinstance(x, (dict, np.ndarray)) or x == y, f"{path}: {x!r} != {y!r}"
    elif a.dtype.kind == "f":
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, err_msg=path)
    else:
        np.testing.assert_array_equal(a, b, err_msg=path)


@pytest.mark.parametrize("info", ["flat", "rich"])
@pytest.mark.parametrize("autoreset_mode", ["NextStep", "SameStep"])
@pytest.mark.parametrize("env_id,n_steps", [("uavplan/UAVPath-v0", 2 * K + 3), ("uavplan/UAVPathOneShot-v0", 5)])
def test_native_vector_env_matches_sync_vector_env(env_id, n_steps, autoreset_mode, info):
    native, sync = make_pair(env_id, autoreset_mode, n_waypoints=K, info=info)
    assert isinstance(native.unwrapped, (UAVPathVectorEnv, UAVPathOneShotVectorEnv))
    assert native.single_observation_space == sync.single_observation_space
    assert native.single_action_space == sync.single_action_space
    o1, i1 = native.reset(seed=11)
    o2, i2 = sync.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    assert_same(i1, i2)
    rng = np.random.default_rng(0)
    for _ in range(n_steps):
        a = rng.uniform(-1.2, 1.2, native.action_space.shape).astype(np.float32)
        r1 = native.step(a)
        r2 = sync.step(a)
        assert r1[0].dtype == np.float32
        for x, y in zip(r1[:4], r2[:4], strict=True):
            assert x.dtype == y.dtype
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)
        assert_same(r1[4], r2[4])


def test_vector_returns_equal_minus_cost_per_copy():
    env = UAVPathVectorEnv(num_envs=N, n_waypoints=K)
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    ret = np.zeros(N)
    for _ in range(K):
        _, r, term, _, info = env.step(rng.uniform(-1, 1, (N, 3)).astype(np.float32))
        ret += r
    assert term.all()
    cost = ue.PathCost(env.scenarios[0])(info["waypoints"][:, None]).total
    for i in range(N):
        assert math.isclose(ret[i], -cost[i], rel_tol=1e-9)


@pytest.mark.parametrize("cls,shape", [(UAVPathVectorEnv, (3,)), (UAVPathOneShotVectorEnv, (3 * K,))])
def test_one_batched_cost_call_per_step(cls, shape):
    env = cls(num_envs=8, n_waypoints=K, autoreset_mode="SameStep")
    env.reset(seed=0)
    group = env._groups[0]
    calls = []
    inner = group.cost

    def counting(wp, **kw):
        calls.append(np.shape(wp))
        return inner(wp, **kw)

    group.cost = counting
    if cls is UAVPathVectorEnv:
        group.planner.cost = counting
    for _ in range(3):
        env.step(np.zeros((8, *shape), dtype=np.float32))
    assert calls == [(8, 1, K, 3)] * 3


def test_vector_errors():
    env = UAVPathOneShotVectorEnv(num_envs=N, n_waypoints=K)
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        env.step(np.zeros((N, 3 * K), dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=rf"shape \({N}, {3 * K}\)"):
        env.step(np.zeros((N, 3), dtype=np.float32))
    a = np.zeros((N, 3 * K), dtype=np.float32)
    a[1, 2] = np.nan
    with pytest.raises(ValueError, match="NaN or infinite"):
        env.step(a)
    with pytest.raises(ValueError, match="autoreset_mode"):
        UAVPathVectorEnv(num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="max_episode_steps"):
        UAVPathVectorEnv(num_envs=2, n_waypoints=K, max_episode_steps=K - 1)
    with pytest.raises(ValueError, match="num_envs"):
        UAVPathVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match=r"unknown key 'bogus'; allowed keys: 'scenario', 'reset_mask'"):
        env.reset(options={"bogus": 1})
    with pytest.raises(EnvConfigError, match=r"unexpected keyword argument 'bogus'"):
        UAVPathVectorEnv(num_envs=2, bogus=1)


def test_reset_option_scenario_applies_to_every_copy():
    env = UAVPathVectorEnv(num_envs=N, n_waypoints=K)
    env.reset(seed=0, options={"scenario": "dense-threats"})
    assert [sc.name for sc in env.scenarios] == ["dense-threats"] * N
    assert all(sc.n_waypoints == K for sc in env.scenarios)


def test_copies_out_of_step_match_single_envs():
    # a reset_mask puts copy 0 back at its start while the others are two steps in: the planner's
    # general (fancy-indexed) path must give what three independent single envs give
    from uavplan_env.envs import UAVPathEnv

    env = UAVPathVectorEnv(num_envs=N, n_waypoints=K)
    singles = [UAVPathEnv(n_waypoints=K) for _ in range(N)]
    env.reset(seed=0)
    for s in singles:
        s.reset(seed=0)
    rng = np.random.default_rng(4)
    mask = np.array([True] + [False] * (N - 1))
    for t in range(K):
        if t == 2:
            env.reset(options={"reset_mask": mask})
            singles[0].reset()
        a = rng.uniform(-1, 1, (N, 3)).astype(np.float32)
        obs, r, term, _, info = env.step(a)
        for i, s in enumerate(singles):
            o, rs, ts, _, inf = s.step(a[i])
            np.testing.assert_allclose(obs[i], o, rtol=0, atol=1e-6)
            assert r[i] == pytest.approx(rs, rel=1e-12, abs=1e-9)
            assert term[i] == ts and info["step"][i] == inf["step"]


@pytest.mark.parametrize("env_id,n_steps", [("uavplan/UAVPath-v0", 2 * K + 2), ("uavplan/UAVPathOneShot-v0", 4)])
def test_native_matches_sync_with_randomized_scenarios(env_id, n_steps):
    native, sync = make_pair(env_id, "NextStep", n_waypoints=K, randomize=True)
    o1, _ = native.reset(seed=3)
    o2, _ = sync.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    scen = native.unwrapped.scenarios
    assert len(set(scen)) == N  # every copy its own scenario
    assert list(scen) == [e.unwrapped.scenario for e in sync.unwrapped.envs]
    rng = np.random.default_rng(0)
    for _ in range(n_steps):
        a = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)
        assert_same(r1[4], r2[4])
    assert list(native.unwrapped.scenarios) == [e.unwrapped.scenario for e in sync.unwrapped.envs]


def test_vector_rgb_array_gives_one_frame_per_copy():
    env = UAVPathOneShotVectorEnv(num_envs=2, n_waypoints=K, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros((2, 3 * K), dtype=np.float32))
    frames = env.render()
    assert len(frames) == 2
    for f in frames:
        assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3 and f.std() > 5
    with pytest.raises(ValueError, match="render_mode"):
        UAVPathVectorEnv(num_envs=2, render_mode="human")


# ------------------------------------------------------------------ reset(seed=...) of the native vector envs
@pytest.mark.parametrize("cls", [UAVPathVectorEnv, UAVPathOneShotVectorEnv])
@pytest.mark.parametrize(
    "seed,name,kind",
    [
        (-1, "seed", ue.ArgumentError),
        (np.int64(-3), "seed", ue.ArgumentError),
        (1.5, "seed", ue.ArgumentTypeError),
        (True, "seed", ue.ArgumentTypeError),
        (np.bool_(False), "seed", ue.ArgumentTypeError),
        ("12", "seed", ue.ArgumentTypeError),
        ({0: 1, 1: 2}, "seed", ue.ArgumentTypeError),
        (np.zeros((2, 1), dtype=int), "seed", ue.ArgumentTypeError),
        ([0], "seed", ue.ArgumentError),  # wrong length (num_envs=2)
        ([0, 1, 2], "seed", ue.ArgumentError),
        ([0, -1], "seed[1]", ue.ArgumentError),
        ([0, 1.5], "seed[1]", ue.ArgumentTypeError),
        ([True, 0], "seed[0]", ue.ArgumentTypeError),
        ([0, "1"], "seed[1]", ue.ArgumentTypeError),
        (np.array([0.0, 1.0]), "seed[0]", ue.ArgumentTypeError),
    ],
)
def test_vector_reset_bad_seed_is_one_named_error(cls, seed, name, kind):
    env = cls(2, n_waypoints=K)
    with pytest.raises(kind) as exc:
        env.reset(seed=seed)
    msg = str(exc.value)
    assert msg.startswith(f"{name}:") and "\n" not in msg, msg
    assert "allowed" in msg or "num_envs=2 entries" in msg, msg
    env.reset(seed=0)  # the env is still usable


@pytest.mark.parametrize("env_id", ["uavplan/UAVPath-v0", "uavplan/UAVPathOneShot-v0"])
def test_vector_reset_takes_every_valid_seed_as_sync_does(env_id):
    """Huge ints (SeedSequence takes any int >= 0), numpy ints, None entries, tuples and 1-D integer arrays
    give the same copies as SyncVectorEnv reset with the same Python ints."""
    native, sync = make_pair(env_id, "NextStep", n_waypoints=K, randomize=True)
    for seed, plain in [
        (2**70, 2**70),
        (np.uint64(2**64 - 1), 2**64 - 1),
        ([np.int64(5), 10**30, 7], [5, 10**30, 7]),
        ((1, 2, 3), [1, 2, 3]),
        (np.array([4, 5, 6]), [4, 5, 6]),
    ]:
        o1, _ = native.reset(seed=seed)
        o2, _ = sync.reset(seed=plain)
        np.testing.assert_array_equal(o1, o2)
    o1, _ = native.reset(seed=[None, 9, None])  # a None entry keeps that copy's generator running
    assert np.isfinite(o1).all()
    a, _ = native.reset(seed=[3, 4, 5])
    b, _ = native.reset(seed=[3, 4, 6])
    np.testing.assert_array_equal(a[:2], b[:2])
    assert not np.array_equal(a[2], b[2])  # the seed reaches the copy: randomized scenarios differ
