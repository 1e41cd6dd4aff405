"""PathCost: hand-computed terms, threat and collision verdicts, penalties, identities,
batched == per-path, numba == numpy reference, PlanningProblem and calibration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env.cost.calibration import reference_paths

BACKENDS = ["numpy", "numba"]
FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))


def flat(starts, goals, **kw) -> ue.Scenario:
    """A threat-free world on flat ground at z = 0."""
    base = dict(starts=starts, goals=goals, height_grid=FLAT, min_clearance=1.0, n_waypoints=4, n_samples=50)
    base.update(kw)
    return ue.Scenario(**base)


def straight(sc):
    return ue.PlanningProblem(sc, backend="numpy").straight_line()


def polyline(sc, pts, n=None):
    """Waypoints spread along a polyline start -> pts -> goal (for one UAV)."""
    from uavplan_env.cost.calibration import via_waypoints

    return via_waypoints(sc, [pts])


# ---------------------------------------------------------------------- hand-computed terms
@pytest.mark.parametrize("backend", BACKENDS)
def test_straight_path_on_flat_terrain(backend):
    sc = flat([[0, 0, 10]], [[60, 80, 70]])  # climbs 60 over 100: 31 degrees
    res = ue.PathCost(sc, backend=backend)(straight(sc))
    n = sc.n_samples
    assert res.terms["path"][0] == pytest.approx(math.sqrt(60**2 + 80**2 + 60**2), rel=1e-12)
    # z uniform from 10 to 70 over n samples: variance = 60^2 (n + 1) / (12 (n - 1))
    assert res.terms["height"][0] == pytest.approx(60**2 * (n + 1) / (12 * (n - 1)), rel=1e-12)
    assert res.path_length[0, 0] == pytest.approx(res.terms["path"][0], rel=1e-15)
    assert res.max_climb_deg[0, 0] == pytest.approx(math.degrees(math.atan2(60, 100)), rel=1e-9)
    assert res.max_turn_deg[0, 0] == pytest.approx(0.0, abs=1e-5)
    assert res.terms["curve"][0] == pytest.approx(0.0, abs=1e-12)
    assert res.terms["threat"][0] == 0.0 and res.terms["collision"][0] == 0.0
    assert res.feasible[0] and res.reason[0] == ""
    w1, w2, w3 = sc.weights
    assert res.total[0] == pytest.approx(w1 * res.terms["path"][0] + w2 * res.terms["height"][0], rel=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_level_path_has_zero_height_cost(backend):
    sc = flat([[0, 0, 10]], [[30, 40, 10]])
    res = ue.PathCost(sc, backend=backend)(straight(sc))
    assert res.terms["path"][0] == pytest.approx(50.0, rel=1e-12)
    assert res.terms["height"][0] == pytest.approx(0.0, abs=1e-20)
    assert res.total[0] == pytest.approx(0.4 * 50.0)


def corner(phi, n_samples=31, theta_max=60.0):
    """A flown path with one exact corner of angle ``phi`` (radians) at P = (20, 0, 10).

    Control points start, P, P, P, Q, goal with Q and goal on one ray from P: the clamped cubic
    is then the segment start -> P for u in [0, 1/3] and the segment P -> goal for u in [1/3, 1],
    so the corner sits at u = 1/3, half-way along the path (arc length 20 of 40), which is
    sample 15 of 31 (samples are equally spaced along the path).
    """
    d = np.array([np.cos(phi), np.sin(phi), 0.0])
    P = np.array([20.0, 0.0, 10.0])
    goal = P + 20.0 * d
    sc = flat(
        [[0, 0, 10]],
        [goal.tolist()],
        n_waypoints=4,
        n_samples=n_samples,
        theta_max_deg=theta_max,
        x_range=(-50.0, 100.0),
        y_range=(-50.0, 100.0),
    )
    W = np.array([[P, P, P, P + 10.0 * d]])
    return sc, W


@pytest.mark.parametrize("backend", BACKENDS)
def test_turn_cost_hand_computed(backend):
    sc, W = corner(math.pi / 2, theta_max=120.0)
    S = ue.PathCost(sc, backend=backend).smooth(W)[0, 0]
    np.testing.assert_allclose(S[15], [20.0, 0.0, 10.0], atol=1e-9)  # the corner is sample 15
    res = ue.PathCost(sc, backend=backend)(W)
    assert res.terms["curve"][0] == pytest.approx(1.0, abs=1e-9)  # 1 - cos 90 at one vertex
    assert res.terms["path"][0] == pytest.approx(40.0)
    assert res.feasible[0]
    sc60 = sc.replace(theta_max_deg=60.0)
    res = ue.PathCost(sc60, backend=backend)(W)
    assert not res.feasible[0] and res.reason[0] == "turn"
    excess = math.pi / 2 - math.pi / 3
    assert res.depth["turn"][0, 0] == pytest.approx(excess, abs=1e-9)
    want_curve = 1.0 + (sc60.penalty + sc60.penalty_slope * excess) / sc60.weights[2]
    assert res.terms["curve"][0] == pytest.approx(want_curve)
    # the weighted total carries exactly the penalty constant (+ slope * depth)
    assert res.total[0] - (0.4 * res.terms["path"][0] + 0.4 * res.terms["height"][0] + 0.2 * 1.0) == pytest.approx(
        sc60.penalty + sc60.penalty_slope * excess
    )


@pytest.mark.parametrize("backend", BACKENDS)
def test_curve_cost_nonnegative_and_grows_with_turn(backend):
    # errata E1: J_curve >= 0, increasing in the turn angle, infeasible beyond theta_max
    # avoid the exact 60-degree tie, and angles past 165 (the goal would come back to the start)
    angles = np.radians(np.r_[0.0, np.arange(5, 170, 10)])
    curves, feasible = [], []
    for phi in angles:
        sc, W = corner(phi)
        res = ue.PathCost(sc, backend=backend)(W)
        curves.append(res.per_uav_terms["curve"][0, 0] if res.feasible[0] else 1 - math.cos(phi))
        feasible.append(bool(res.feasible[0]))
        if res.feasible[0]:
            assert res.terms["curve"][0] == pytest.approx(1 - math.cos(phi), abs=1e-9)
        else:
            assert res.reason[0] == "turn"
    np.testing.assert_array_equal(feasible, angles <= math.radians(60) + 1e-9)
    assert curves[0] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(curves) > 0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_corner_between_samples_is_split(backend):
    # with 30 samples the corner (arc length 20 of 40) falls inside a sample interval: its 90 degrees are
    # shared by the two vertices of that interval; the verdict follows the larger share
    sc, W = corner(math.pi / 2, n_samples=30)
    res = ue.PathCost(sc, backend=backend)(W)
    S = ue.PathCost(sc, backend=backend).smooth(W)[0, 0]
    a = np.diff(S, axis=0)
    cos = np.sum(a[:-1] * a[1:], -1) / np.linalg.norm(a[:-1], axis=-1) / np.linalg.norm(a[1:], axis=-1)
    theta = np.arccos(np.clip(cos, -1, 1))
    assert theta.sum() == pytest.approx(math.pi / 2, abs=1e-6)
    assert np.sum(theta > 1e-6) == 2
    assert res.feasible[0] == (theta.max() <= math.radians(60))
    assert ue.PathCost(sc.replace(theta_max_deg=120.0), backend=backend)(W).terms["curve"][0] == pytest.approx(
        np.sum(1 - cos), abs=1e-12
    )


# ---------------------------------------------------------------------- threats
@pytest.mark.parametrize("backend", BACKENDS)
def test_radar_inside_and_outside(backend):
    base = flat([[0, 0, 10]], [[40, 0, 10]])
    W = straight(base)
    for R, feasible in ((9.9, True), (9.999, True), (10.01, False), (20.0, False)):
        sc = base.replace(radars=[[20.0, 0.0, R]])
        res = ue.PathCost(sc, backend=backend)(W)
        assert res.feasible[0] == feasible, R
        assert res.reason[0] == ("" if feasible else "radar")
        assert (res.terms["threat"][0] == 0.0) == feasible
    # off to the side: horizontal miss distance 8, height 10 -> 3-D distance sqrt(164)
    for R, feasible in ((12.7, True), (12.9, False)):
        res = ue.PathCost(base.replace(radars=[[20.0, 8.0, R]]), backend=backend)(W)
        assert res.feasible[0] == feasible


@pytest.mark.parametrize("backend", BACKENDS)
def test_nofly_inside_outside_and_over(backend):
    base = flat([[0, 0, 10]], [[40, 0, 10]])
    W = straight(base)
    cases = [([20, 3, 2.9, 50], True), ([20, 3, 3.1, 50], False), ([20, 0, 2, 9.5], True), ([20, 0, 2, 10.5], False)]
    for cyl, feasible in cases:
        res = ue.PathCost(base.replace(nofly=[cyl]), backend=backend)(W)
        assert res.feasible[0] == feasible, cyl
        assert res.reason[0] == ("" if feasible else "no-fly")


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", ["nofly", "radar"])
def test_thin_obstacle_between_two_samples_is_caught(backend, kind):
    base = flat([[0, 0, 10]], [[40, 0, 10]], n_samples=11)  # samples 4 units apart: x = 0, 4, 8, ...
    W = straight(base)
    S = ue.PathCost(base, backend=backend).smooth(W)[0, 0]
    np.testing.assert_allclose(S[:, 0], np.linspace(0, 40, 11), atol=1e-9)
    if kind == "nofly":
        sc = base.replace(nofly=[[18.0, 0.0, 0.3, 50.0]])  # a thin mast between x = 16 and 20
        dist = np.hypot(S[:, 0] - 18.0, S[:, 1])
        R = 0.3
    else:
        sc = base.replace(radars=[[18.0, 0.0, 10.1]])  # top of the dome pokes up between samples
        dist = np.linalg.norm(S - [18.0, 0.0, 0.0], axis=1)
        R = 10.1
    assert np.all(dist > R)  # no sample is inside: a sample-only test would miss it
    res = ue.PathCost(sc, backend=backend)(W)
    assert not res.feasible[0]
    assert res.reason[0] == ("no-fly" if kind == "nofly" else "radar")


@pytest.mark.parametrize("backend", BACKENDS)
def test_terrain_clearance_and_out_of_map(backend):
    sc = flat([[0, 0, 10]], [[40, 0, 10]], min_clearance=4.0)
    W = straight(sc)
    cost = ue.PathCost(sc, backend=backend)
    assert cost(W).feasible[0]
    # a ridge of height 8 under the middle of the route: 10 - 8 = 2 < clearance 4
    z = np.zeros((3, 5))
    z[:, 2] = 8.0
    ridge = sc.replace(height_grid=ue.HeightGrid(z, (0.0, 40.0, -50.0, 50.0)))
    res = ue.PathCost(ridge, backend=backend)(W)
    assert res.reason[0] == "terrain"
    # depth: mean over samples of (4 - (10 - h))+, h the bilinear ridge (peak 8 at x = 20)
    S = ue.PathCost(ridge, backend=backend).smooth(W)[0, 0]
    h = np.interp(S[:, 0], [0, 10, 20, 30, 40], [0, 0, 8, 0, 0])
    assert res.depth["terrain"][0, 0] == pytest.approx(np.maximum(4 - (10 - h), 0).mean(), rel=1e-9)
    out = W.copy()
    out[..., 1] = -20.0
    assert "out-of-map" in cost(out).reason[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_less_violating_ranks_better(backend):
    # errata E4: finite, and deeper into a radar costs more
    base = flat([[0, 0, 10]], [[40, 0, 10]])
    W = straight(base)
    shifts = np.array([0.0, 2.0, 4.0, 6.0])
    Ws = np.stack([W + np.array([0.0, s, 0.0]) for s in shifts])
    res = ue.PathCost(base.replace(radars=[[20.0, 15.0, 20.0]]), backend=backend)(Ws)
    assert not res.feasible.any()
    assert np.all(np.isfinite(res.total))
    assert np.all(np.diff(res.total) > 0)  # moving toward the radar: deeper, costlier
    assert np.all(res.total > 1e4)


@pytest.mark.parametrize("backend", BACKENDS)
def test_strict_mode_gives_inf(backend):
    base = flat([[0, 0, 10]], [[40, 0, 10]], radars=[[20.0, 15.0, 18.0]])
    W = straight(base)
    Ws = np.stack([W, W + [0, 8.0, 0]])
    finite = ue.PathCost(base, backend=backend)(Ws)
    strict = ue.PathCost(base.replace(penalty_mode="strict"), backend=backend)(Ws)
    assert finite.feasible[0] and not finite.feasible[1]
    np.testing.assert_array_equal(strict.feasible, finite.feasible)
    assert strict.total[0] == finite.total[0]
    assert strict.total[1] == np.inf and strict.terms["threat"][1] == np.inf


# ---------------------------------------------------------------------- multi-UAV
def two_uav(b_start, b_goal, **kw):
    return flat([[0, 0, 10], b_start], [[40, 0, 10], b_goal], **kw)


@pytest.mark.parametrize("backend", BACKENDS)
def test_collision_on_shared_clock_hand_computed(backend):
    # A flies (0,0) -> (40,0), B (20,-30) -> (20,10); both at unit speed, level z = 10.
    # At time t: A = (t, 0), B = (20, t - 30): distance^2 = (t-20)^2 + (t-30)^2, min 50 at t = 25.
    for safe, feasible in ((7.0, True), (7.2, False)):
        sc = two_uav(
            [20, -30, 10],
            [20, 10, 10],
            safe_separation=safe,
            y_range=(-50.0, 50.0),
            height_grid=ue.HeightGrid(np.zeros((2, 2)), (0, 100, -50, 50)),
        )
        res = ue.PathCost(sc, backend=backend)(straight(sc))
        assert res.feasible[0] == feasible, safe
        if not feasible:
            assert res.reason[0] == "separation"
            assert list(res.per_uav_reason[0]) == ["separation", "separation"]
            c = res.per_uav_terms["collision"][0]
            assert c[0] == c[1] > 0 and res.terms["collision"][0] == pytest.approx(c.sum())
    # same crossing point, same time: A reaches (20, 0) at t = 20, and so does B from (20, -20)
    sc = two_uav(
        [20, -20, 10],
        [20, 20, 10],
        y_range=(-50.0, 50.0),
        height_grid=ue.HeightGrid(np.zeros((2, 2)), (0, 100, -50, 50)),
    )
    assert ue.PathCost(sc, backend=backend)(straight(sc)).reason[0] == "separation"
    # ... but 6 units higher it passes over A (safe separation 5)
    sc = two_uav(
        [20, -20, 16],
        [20, 20, 16],
        y_range=(-50.0, 50.0),
        height_grid=ue.HeightGrid(np.zeros((2, 2)), (0, 100, -50, 50)),
    )
    assert ue.PathCost(sc, backend=backend)(straight(sc)).feasible[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_arrived_uav_hovers_at_goal(backend):
    # A arrives at (10, 0) at t = 10 and stays; B passes that point at t = 30 -> conflict
    sc = flat(
        [[0, 0, 10], [10, -30, 10]],
        [[10, 0, 10], [10, 40, 10]],
        y_range=(-50.0, 50.0),
        height_grid=ue.HeightGrid(np.zeros((2, 2)), (0, 100, -50, 50)),
    )
    res = ue.PathCost(sc, backend=backend)(straight(sc))
    assert res.reason[0] == "separation"
    # with synchronous timing A(tau) = (10 tau, 0), B(tau) = (10, 70 tau - 30): closest 5.66 > 5
    res = ue.PathCost(sc.replace(timing="synchronous"), backend=backend)(straight(sc))
    assert res.feasible[0]


def test_one_uav_has_zero_collision():
    res = ue.PathCost("paper-single")(np.random.default_rng(0).uniform(0, 100, (5, 1, 10, 3)))
    assert np.all(res.terms["collision"] == 0)


# ---------------------------------------------------------------------- identities, batching
def random_fleets(sc, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = sc.box[:, 0], sc.box[:, 1]
    W = rng.uniform(lo, hi, (n, sc.n_uav, sc.n_waypoints, 3))
    # and some near the straight path, so that feasible and barely-infeasible fleets occur
    near = straight(sc)[None] + rng.normal(0, 2.0, (n, sc.n_uav, sc.n_waypoints, 3))
    ref = np.stack(list(reference_paths(sc).values()))  # straight + detours (feasible ones on paper-single)
    return np.concatenate([W, near, ref])


@pytest.mark.parametrize("name", ["paper-single", "paper-three", "crossing-fleet", "dense-threats"])
def test_identities(name):
    sc = ue.load_scenario(name)
    res = ue.PathCost(sc)(random_fleets(sc, 40, 1))
    w1, w2, w3 = sc.weights
    t = res.terms
    np.testing.assert_allclose(
        res.total, w1 * t["path"] + w2 * t["height"] + w3 * t["curve"] + t["threat"] + t["collision"], rtol=1e-12
    )
    p = res.per_uav_terms
    np.testing.assert_allclose(
        res.per_uav_total,
        w1 * p["path"] + w2 * p["height"] + w3 * p["curve"] + p["threat"] + p["collision"],
        rtol=1e-12,
    )
    np.testing.assert_allclose(res.per_uav_total.sum(axis=1), res.total, rtol=1e-12)
    for k in ue.TERMS:
        np.testing.assert_allclose(p[k].sum(axis=1), t[k], rtol=1e-12)
    np.testing.assert_array_equal(res.feasible, res.per_uav_feasible.all(axis=1))
    assert np.all((res.reason == "") == res.feasible)
    assert res.total.dtype == np.float64 and res.feasible.dtype == bool
    # infeasible always ranks below feasible
    if name == "paper-single":
        assert res.feasible.any()
    if res.feasible.any() and (~res.feasible).any():
        assert res.total[res.feasible].max() < res.total[~res.feasible].min()


@pytest.mark.parametrize("name", ["paper-single", "paper-three", "crossing-fleet", "dense-threats"])
def test_numba_kernel_matches_numpy_reference(name):
    sc = ue.load_scenario(name)
    W = random_fleets(sc, 150, 2)
    a = ue.PathCost(sc, backend="numpy")(W)
    b = ue.PathCost(sc, backend="numba")(W)
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_array_equal(a.per_uav_reason, b.per_uav_reason)
    np.testing.assert_allclose(a.total, b.total, rtol=1e-10)
    for k in ue.TERMS:
        np.testing.assert_allclose(a.per_uav_terms[k], b.per_uav_terms[k], rtol=1e-10, atol=1e-9)
    for k in ue.CATEGORIES:
        np.testing.assert_allclose(a.depth[k], b.depth[k], rtol=1e-10, atol=1e-9)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(["paper-single", "paper-three", "crossing-fleet"]),
    pop=st.integers(1, 6),
    seed=st.integers(0, 2**31 - 1),
    spread=st.sampled_from([0.5, 3.0, 40.0]),
    backend=st.sampled_from(BACKENDS),
)
def test_batched_equals_per_path(name, pop, seed, spread, backend):
    sc = ue.load_scenario(name)
    rng = np.random.default_rng(seed)
    W = straight(sc)[None] + rng.normal(0, spread, (pop, sc.n_uav, sc.n_waypoints, 3))
    cost = ue.PathCost(sc, backend=backend)
    batch = cost(W)
    for i in range(pop):
        one = cost(W[i])
        assert one.total.shape == (1,)
        assert one.total[0] == pytest.approx(batch.total[i], rel=1e-12)
        assert one.reason[0] == batch.reason[i]
        for k in ue.TERMS:
            np.testing.assert_allclose(one.per_uav_terms[k][0], batch.per_uav_terms[k][i], rtol=1e-12)


def test_bad_waypoints_rejected():
    cost = ue.PathCost("paper-three")
    with pytest.raises(ValueError, match=r"waypoints: expected shape \(pop, 3, 10, 3\)"):
        cost(np.zeros((5, 1, 10, 3)))
    with pytest.raises(ValueError, match="waypoints: contains NaN"):
        cost(np.full((3, 10, 3), np.nan))
    with pytest.raises(ValueError, match="backend"):
        ue.PathCost("paper-single", backend="gpu")


@pytest.mark.parametrize("backend", BACKENDS)
def test_waypoints_checked_once_per_call_even_in_chunks(backend, monkeypatch):
    """A call checks the user's waypoints once (not again per chunk), so a NaN in the last chunk
    still gets the one error before any chunk is scored, and control_points (public) still checks."""
    import uavplan_env.cost.path_cost as cost_mod

    sc = ue.load_scenario("paper-three")
    cost = ue.PathCost(sc, backend=backend)
    W = np.broadcast_to(straight(sc), (7, *straight(sc).shape)).copy()
    calls = []
    check = cost._check
    W += np.random.default_rng(3).normal(0.0, 2.0, W.shape)
    whole = cost(W)
    monkeypatch.setattr(cost, "_check", lambda w: calls.append(1) or check(w))
    monkeypatch.setattr(cost_mod, "CHUNK_PATHS", 2 * sc.n_uav)  # 2 fleets per chunk -> 4 chunks
    res = cost(W)
    assert len(calls) == 1
    np.testing.assert_array_equal(res.total, whole.total)
    np.testing.assert_array_equal(res.per_uav_reason, whole.per_uav_reason)
    W[6, 2, 9, 1] = np.nan
    raw = []
    monkeypatch.setattr(cost, "_raw", lambda *a, **k: raw.append(1))
    with pytest.raises(ue.ArgumentError, match="waypoints: contains NaN or inf; allowed: finite coordinates"):
        cost(W)
    assert not raw  # refused before any chunk is scored
    with pytest.raises(ue.ArgumentError, match="waypoints: contains NaN"):
        cost.control_points(W)
    with pytest.raises(ue.ArgumentError, match=r"waypoints: expected shape"):
        cost.control_points(W[:, :2])


@pytest.mark.parametrize("backend", BACKENDS)
def test_far_waypoints_are_scored_at_the_waypoint_limit(backend):
    from uavplan_env.world.compiled import WAYPOINT_LIMIT

    sc = ue.load_scenario("paper-three")
    cost = ue.PathCost(sc, backend=backend)
    W = np.broadcast_to(straight(sc), (3, *straight(sc).shape)).copy()
    W[1, 0, 4] = [1e15, -3e14, 40.0]  # one fleet far out, one coordinate exactly at the limit
    W[2, 2, 7, 2] = -WAYPOINT_LIMIT
    C = cost.control_points(W)
    want = W.clip(-WAYPOINT_LIMIT, WAYPOINT_LIMIT)
    np.testing.assert_array_equal(C[:, :, 1:-1], want)
    np.testing.assert_array_equal(C[:, :, 0], np.broadcast_to(sc.starts, (3, sc.n_uav, 3)))
    np.testing.assert_array_equal(C[:, :, -1], np.broadcast_to(sc.goals, (3, sc.n_uav, 3)))
    got, ref = cost(W), cost(want)
    np.testing.assert_array_equal(got.total, ref.total)
    assert not got.feasible[1] and "out-of-map" in got.reason[1]


def test_samples_returned_on_request():
    sc = ue.load_scenario("paper-three")
    cost = ue.PathCost(sc)
    W = straight(sc)
    res = cost(W, return_samples=True)
    assert res.samples.shape == (1, 3, sc.n_samples, 3)
    np.testing.assert_allclose(res.samples[0, :, 0], sc.starts)
    np.testing.assert_allclose(res.samples[0, :, -1], sc.goals)
    assert cost(W).samples is None


# ---------------------------------------------------------------------- PlanningProblem
def test_planning_problem_bounds_and_codec():
    sc = ue.load_scenario("paper-three")
    prob = ue.PlanningProblem(sc, encoding="free")
    assert prob.dim == 3 * 10 * 3
    assert prob.lower.shape == prob.upper.shape == (prob.dim,)
    np.testing.assert_array_equal(prob.lower.reshape(3, 10, 3)[..., 2], sc.z_range[0])
    np.testing.assert_array_equal(prob.upper.reshape(3, 10, 3)[..., 0], sc.x_range[1])
    X = np.random.default_rng(0).uniform(prob.lower, prob.upper, (7, prob.dim))
    W = prob.decode(X)
    assert W.shape == (7, 3, 10, 3)
    np.testing.assert_array_equal(prob.encode(W), X)
    np.testing.assert_array_equal(prob.objective(X), prob.evaluate(X).total)
    np.testing.assert_array_equal(prob.objective(X), ue.PathCost(sc)(W).total)
    assert prob.straight_line().shape == (3, 10, 3)
    with pytest.raises(ValueError, match=r"X: expected shape \(pop, 90\)"):
        prob.objective(np.zeros((2, 89)))


# ---------------------------------------------------------------------- calibration (errata E6)
def test_paper_single_calibration():
    sc = ue.load_scenario("paper-single")
    paths = reference_paths(sc)
    W = np.stack(list(paths.values()))
    res = ue.PathCost(sc)(W)
    w1, w2, w3 = sc.weights
    weighted = w1 * res.terms["path"] + w2 * res.terms["height"] + w3 * res.terms["curve"]
    # the straight climb: length 153.6, z-variance 306 -> about 184 before threats ...
    assert res.terms["path"][0] == pytest.approx(153.62, abs=0.01)
    assert 150 <= weighted[0] <= 250
    # ... but it crosses the terrain and a no-fly zone; the hand-made detours are clear
    assert not res.feasible[0]
    assert res.feasible[1:].all()
    assert np.all((150 <= res.total[1:]) & (res.total[1:] <= 250))


@pytest.mark.parametrize("backend", BACKENDS)
def test_waypoints_on_the_map_boundary_are_inside(backend):
    # optimizers clip to the bounds: control points exactly on the box must not be "out-of-map"
    sc = ue.load_scenario("paper-single").replace(peaks=[], radars=[], nofly=[], theta_max_deg=179.0)
    W = np.zeros((1, 1, 10, 3))
    W[..., 0] = np.linspace(0, 100, 10)
    W[..., 1] = 100.0
    W[..., 2] = 100.0
    res = ue.PathCost(sc, backend=backend)(W)
    assert "out-of-map" not in res.reason[0]
    assert "out-of-map" in ue.PathCost(sc, backend=backend)(W + [0, 0, 0.01]).reason[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_stacked_waypoints_cannot_hide_a_turn(backend):
    # the exploit an optimizer found: waypoints piled on one point, then a vertical drop to the
    # goal. Four coincident control points make the spline stall there in its parameter; sampled
    # along its length the path has no stall: every interval has the same length, and both the
    # 127-degree turn and the vertical drop are flagged.
    sc = flat([[0, 0, 10]], [[40, 0, 10]], n_waypoints=4, n_samples=31)
    P = [40.0, 0.0, 40.0]
    W = np.array([[P, P, P, P]])
    S = ue.PathCost(sc, backend=backend).smooth(W)[0, 0]
    seg = np.linalg.norm(np.diff(S, axis=0), axis=1)
    # no stall: equal intervals, but for the chord that cuts the corner
    np.testing.assert_allclose(np.sort(seg)[1:], 80.0 / 30, rtol=0.01)
    res = ue.PathCost(sc, backend=backend)(W)
    assert res.reason[0] == "turn+climb"
    # approach along (40, 0, 30), departure along (0, 0, -30): cos = -0.6, shared by the two
    # vertices of the interval that holds the corner
    assert res.max_turn_deg[0, 0] > 60.0 and res.max_climb_deg[0, 0] == pytest.approx(90.0)
    a = np.diff(S, axis=0)
    cos = np.sum(a[:-1] * a[1:], -1) / seg[:-1] / seg[1:]
    assert np.arccos(np.clip(cos, -1, 1)).sum() == pytest.approx(math.acos(-0.6), abs=1e-6)


def test_fast_kernel_survives_fork_and_threads():
    # multiprocessing forks on Linux: the kernel must work in a child after the parent used it
    import multiprocessing as mp
    import threading

    sc = ue.load_scenario("paper-three")
    cost = ue.PathCost(sc)
    W = random_fleets(sc, 150, 3)  # > 256 paths: the multi-threaded driver
    want = cost(W).total
    with mp.get_context("fork").Pool(1) as pool:
        got = pool.apply_async(_child_totals, (W,)).get(timeout=120)
    np.testing.assert_array_equal(got, want)
    out = []
    threads = [threading.Thread(target=lambda: out.append(cost(W).total)) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(out) == 3 and all(np.array_equal(o, want) for o in out)


def _child_totals(W):
    return ue.PathCost("paper-three")(W).total


@pytest.mark.parametrize("backend", BACKENDS)
def test_empty_population(backend):
    res = ue.PathCost("paper-three", backend=backend)(np.zeros((0, 3, 10, 3)))
    assert res.total.shape == (0,) and res.per_uav_total.shape == (0, 3) and res.reason.shape == (0,)
