"""World: hand-built point and segment verdicts, clearance, and agreement with the cost model's
verdicts on thousands of random paths per built-in scenario (both verdicts represented)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.terms import BUILDING, CATEGORIES, CLIMB, NOFLY, OUT_OF_MAP, RADAR, TERRAIN
from uavplan_env.world import World

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))
BUILT_INS = ["paper-single", "paper-three", "crossing-fleet", "dense-threats", "hetero-three", "city-single"]


def threat_world(**kw) -> World:
    sc = ue.Scenario(
        starts=[[5.0, 5.0, 10.0]],
        goals=[[95.0, 95.0, 10.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        radars=[[50.0, 50.0, 10.0]],
        nofly=[[20.0, 80.0, 5.0, 30.0]],
        n_waypoints=4,
        n_samples=50,
    )
    return World(sc, **kw)


def test_points_hand_built():
    w = threat_world()
    P = np.array(
        [
            [50, 50, 9.9],
            [50, 50, 10.1],
            [20, 80, 29],
            [20, 80, 31],
            [10, 10, 0.5],
            [10, 10, 101],
            [10, 10, 50],
            [50, 50, 0.5],
        ],
        dtype=float,
    )
    v = w.points_free(P)
    assert list(v.reason) == ["radar", "", "no-fly", "", "terrain", "out-of-map", "", "terrain+radar"]
    np.testing.assert_array_equal(v.free, v.reason == "")
    assert v.flags.shape == (8, len(CATEGORIES))


def test_segments_exact_between_ends():
    w = threat_world()
    # both ends outside the radar sphere, the middle through it: caught exactly
    v = w.segments_free([[35, 50, 5], [30, 70, 20]], [[65, 50, 5], [10, 90, 20]])
    assert list(v.reason) == ["radar", "no-fly"]
    # over the no-fly zone and tangent-free above the radar
    v = w.segments_free([[10, 80, 31], [40, 50, 11]], [[30, 80, 31], [60, 50, 11]])
    assert v.free.all()


def test_segment_terrain_at_resolution():
    sc = ue.Scenario(
        starts=[[5.0, 50.0, 10.0]],
        goals=[[95.0, 50.0, 10.0]],
        min_clearance=1.0,
        height_grid=FLAT,
        peaks=[[50.0, 50.0, 20.0, 2.0, 2.0]],
        n_waypoints=4,
        n_samples=50,
    )
    w = World(sc)
    A, B = [[30.0, 50.0, 10.0]], [[70.0, 50.0, 10.0]]
    assert w.segments_free(A, B, resolution=None).free.all()  # ends only: the peak between them is missed
    v = w.segments_free(A, B, resolution=0.5)
    assert list(v.reason) == ["terrain"]


def test_climb_exactly_at_the_limit_passes():
    w = threat_world()
    v = w.segments_free([[10, 10, 40], [10, 10, 40]], [[11, 10, 41], [11, 10, 41.001]])
    assert list(v.reason) == ["", "climb"]


def test_margin_inflates():
    P = [[50, 50, 10.3], [25.2, 80, 10]]
    assert threat_world().points_free(P).free.all()
    assert list(threat_world(margin=0.5).points_free(P).reason) == ["radar", "no-fly"]
    with pytest.raises(ValueError, match="margin"):
        threat_world(margin=-1)


def test_clearance_sign_and_values():
    w = threat_world()
    P = np.array([[50, 50, 12], [20, 85, 40], [20, 80, 20], [60, 20, 40]], dtype=float)
    c = w.clearance(P)
    np.testing.assert_allclose(c[:3], [2.0, 10.0, -5.0])  # radar 12-10; no-fly above H by 10; 5 inside
    np.testing.assert_allclose(c[3], 20.0)  # nearest face: y = 20 from the box edge
    rng = np.random.default_rng(0)
    Q = rng.uniform([0, 0, 0], [100, 100, 100], (2000, 3))
    assert w.points_free(Q[w.clearance(Q) > 0]).free.all()


def test_bad_input_named():
    w = threat_world()
    with pytest.raises(ValueError, match="P: expected shape"):
        w.points_free(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="A, B"):
        w.segments_free(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="resolution"):
        w.segments_free(np.zeros((1, 3)), np.ones((1, 3)), resolution=0)


@functools.cache
def _random_paths(name, n, seed):
    """n random fleets: the straight line plus noise of spreads from tiny to map-wide."""
    import optimizers
    from uavplan_env.cost.calibration import reference_paths

    sc = ue.load_scenario(name)
    rng = np.random.default_rng(seed)
    prob = ue.PlanningProblem(sc)
    best = optimizers.minimize(
        prob.objective, prob.lower, prob.upper, algorithm="pso", pop_size=30, max_iter=150, seed=0
    ).x  # a feasible fleet to perturb (checked below)
    refs = np.concatenate([np.stack(list(reference_paths(sc).values())), prob.decode(best)])
    base = refs[rng.integers(0, len(refs), n)]
    spread = rng.choice([0.0, 0.3, 1.0, 3.0, 10.0, 30.0], n)[:, None, None, None]
    W = base + rng.normal(0.0, 1.0, base.shape) * spread
    return np.clip(W, sc.box[:, 0] - 2.0, sc.box[:, 1] + 2.0)


@pytest.mark.parametrize("name", BUILT_INS)
def test_world_backends_agree(name):
    rng = np.random.default_rng(11)
    sc = ue.load_scenario(name)
    lo, hi = sc.box[:, 0] - 3, sc.box[:, 1] + 3
    A = rng.uniform(lo, hi, (3000, 3))
    B = A + rng.normal(0, 1, (3000, 3)) * rng.choice([0.5, 5.0, 40.0], (3000, 1))
    for margin in (0.0, 0.5):
        a, b = World(sc, margin, backend="numpy"), World(sc, margin, backend="numba")
        for res in (None, 0.7):
            np.testing.assert_array_equal(a.segments_free(A, B, res).flags, b.segments_free(A, B, res).flags)
        np.testing.assert_array_equal(a.points_free(A).flags, b.points_free(A).flags)
        ok = np.array([b.segment_ok(x, y) for x, y in zip(A[:200], B[:200], strict=True)])
        np.testing.assert_array_equal(ok, a.segments_free(A[:200], B[:200]).free)
    assert 0.1 < a.segments_free(A, B).free.mean() < 0.9


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("name", BUILT_INS)
def test_cost_verdicts_agree_with_world(name, backend):
    sc = ue.load_scenario(name)
    n_fleets = -(-2000 // sc.n_uav)
    res = ue.PathCost(sc)(_random_paths(name, n_fleets, 7), return_samples=True)
    w = World(sc, backend=backend)
    # every UAV's paths, each against a World of that UAV (its own climb limit)
    S = res.samples.transpose(1, 0, 2, 3).reshape(-1, sc.n_samples, 3)  # UAV-major
    pts = w.points_free(S.reshape(-1, 3)).flags.reshape(S.shape[0], sc.n_samples, -1).any(axis=1)
    seg = np.concatenate(
        [
            w.for_uav(u)
            .segments_free(Su[:, :-1].reshape(-1, 3), Su[:, 1:].reshape(-1, 3), resolution=None)
            .flags.reshape(Su.shape[0], sc.n_samples - 1, -1)
            .any(axis=1)
            for u, Su in enumerate(res.samples.transpose(1, 0, 2, 3))
        ]
    )
    cost_reason = res.per_uav_reason.T.reshape(-1)
    for c, flags in ((TERRAIN, pts), (OUT_OF_MAP, pts), (RADAR, seg), (NOFLY, seg), (BUILDING, seg), (CLIMB, seg)):
        in_cost = np.array([CATEGORIES[c] in r.split("+") for r in cost_reason])
        np.testing.assert_array_equal(flags[:, c], in_cost, err_msg=f"{name}: {CATEGORIES[c]}")
    world_free = ~(pts | seg).any(axis=1)
    cost_free = np.array([not (set(r.split("+")) - {"", "turn", "separation"}) for r in cost_reason])
    np.testing.assert_array_equal(world_free, cost_free)
    assert S.shape[0] >= 2000
    assert world_free.sum() >= 50 and (~world_free).sum() >= 50, (world_free.sum(), (~world_free).sum())


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_cost_climb_and_turn_exactly_at_the_limit(backend):
    """A straight climb at exactly 45 degrees and 60-degree turns pass (tan/cos rounding)."""
    sc = ue.Scenario(
        starts=[[10.0, 50.0, 10.0]],
        goals=[[60.0, 50.0, 60.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        n_waypoints=4,
        n_samples=11,
        climb_max_deg=45.0,
    )
    W = np.linspace(sc.starts[0], sc.goals[0], 6)[1:-1][None]
    res = ue.PathCost(sc, backend=backend)(W)
    assert res.feasible[0], res.reason
    assert math.isclose(res.max_climb_deg[0, 0], 45.0, rel_tol=1e-12)
    steeper = sc.replace(goals=[[60.0, 50.0, 60.01]])
    W2 = np.linspace(steeper.starts[0], steeper.goals[0], 6)[1:-1][None]
    assert ue.PathCost(steeper, backend=backend)(W2).reason[0] == "climb"


# ---------------------------------------------------------------------- PathCost.score_polylines
@pytest.mark.parametrize("name", BUILT_INS)
def test_two_point_polyline_scores_like_the_straight_path(name):
    from uavplan_env.cost.calibration import reference_paths

    sc = ue.load_scenario(name)
    cost = ue.PathCost(sc)
    a = cost(reference_paths(sc)["straight"][None])  # what `uavplan plan --algorithm straight` scores
    b = cost.score_polylines([np.stack([s, g]) for s, g in zip(sc.starts, sc.goals, strict=True)])
    np.testing.assert_array_equal(a.per_uav_reason, b.per_uav_reason)
    np.testing.assert_allclose(b.total, a.total, rtol=1e-9)
    for k in ue.TERMS:
        np.testing.assert_allclose(b.per_uav_terms[k], a.per_uav_terms[k], rtol=1e-9, atol=1e-9)
    for k in ue.CATEGORIES:
        np.testing.assert_allclose(b.depth[k], a.depth[k], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.max_climb_deg, a.max_climb_deg, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.path_length, np.linalg.norm(sc.goals - sc.starts, axis=1)[None], rtol=1e-12)


def test_polyline_at_exactly_45_degrees_passes_the_climb_check():
    sc = ue.Scenario(
        starts=[[10.0, 50.0, 10.0]],
        goals=[[90.0, 50.0, 10.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        n_waypoints=4,
        n_samples=41,
        climb_max_deg=45.0,
        theta_max_deg=90.0,
    )
    cost = ue.PathCost(sc)
    up = [[10, 50, 10], [30, 50, 30], [70, 50, 30], [90, 50, 10]]  # 45 deg up, level, 45 deg down
    res = cost.score_polylines([np.array(up, dtype=float)])
    assert res.reason[0] in ("", "turn") and "climb" not in res.reason[0], res.reason
    assert math.isclose(res.max_climb_deg[0, 0], 45.0, abs_tol=1e-9)
    steep = [[10, 50, 10], [30, 50, 30.01], [70, 50, 30.01], [90, 50, 10]]
    assert "climb" in cost.score_polylines([np.array(steep)]).reason[0]


def test_polylines_batched_with_different_vertex_counts():
    sc = ue.load_scenario("paper-three")
    cost = ue.PathCost(sc)
    rng = np.random.default_rng(3)
    fleets = []
    for _ in range(4):
        fleets.append(
            [
                np.concatenate([s[None], rng.uniform(10, 90, (int(rng.integers(0, 6)), 3)), g[None]])
                for s, g in zip(sc.starts, sc.goals, strict=True)
            ]
        )
    batch = cost.score_polylines(fleets)
    for p, f in enumerate(fleets):
        one = cost.score_polylines(f)
        np.testing.assert_allclose(batch.per_uav_total[p], one.per_uav_total[0], rtol=1e-12)
        np.testing.assert_array_equal(batch.per_uav_reason[p], one.per_uav_reason[0])
        # the flown (sampled) length: the polyline's, less what the sample chords cut off its corners
        full = np.array([np.linalg.norm(np.diff(a, axis=0), axis=1).sum() for a in f])
        assert np.all(one.path_length[0] <= full + 1e-9) and np.all(one.path_length[0] >= 0.9 * full)
    with pytest.raises(ValueError, match=r"polylines\[0\]: must begin"):
        cost.score_polylines([np.array([[1.0, 1, 1], g]) for g in sc.goals])
    with pytest.raises(ValueError, match="one polyline per UAV"):
        cost.score_polylines([np.stack([sc.starts[0], sc.goals[0]])])
