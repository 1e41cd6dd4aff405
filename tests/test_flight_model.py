"""The flight model (issue 9): arc-length sampling, the climb limit, flight diagnostics, waypoint
encodings, verdicts that cannot lie, chunked scoring."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env.cost import path_cost as cost_mod
from uavplan_env.cost.calibration import reference_paths
from uavplan_env.world import spline

BACKENDS = ["numpy", "numba"]
FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))
STRAIGHT_VAR_100 = 60**2 * 101 / (12 * 99)  # 306.06: z equally spaced from 10 to 70


def flat(**kw) -> ue.Scenario:
    base = dict(starts=[[0, 0, 10]], goals=[[60, 80, 70]], height_grid=FLAT, min_clearance=1.0)
    base.update(kw)
    return ue.Scenario(**base)


def on_axis(sc, fractions):
    """Waypoints on the straight start-goal segment at the given fractions (collinear controls)."""
    s, e = sc.starts[0], sc.goals[0]
    return (s + np.asarray(fractions)[:, None] * (e - s))[None]


# ---------------------------------------------------------------------- arc-length sampling
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("spacing", ["greville", "bunched-start", "bunched-goal", "random"])
def test_straight_path_cost_is_invariant_to_waypoint_spacing(backend, spacing):
    sc = flat()
    n = sc.n_waypoints
    rng = np.random.default_rng(7)
    fractions = {
        "greville": spline.greville(n + 2)[1:-1],
        "bunched-start": np.linspace(0.01, 0.2, n) ** 2,
        "bunched-goal": 1 - np.linspace(0.01, 0.2, n)[::-1] ** 2,
        "random": np.sort(rng.uniform(0, 1, n)),
    }[spacing]
    res = ue.PathCost(sc, backend=backend)(on_axis(sc, fractions), return_samples=True)
    ref = ue.PathCost(sc, backend=backend)(on_axis(sc, spline.greville(n + 2)[1:-1]))
    # J_height = the variance of n_samples equally spaced heights from 10 to 70, to 0.1 %
    assert res.terms["height"][0] == pytest.approx(STRAIGHT_VAR_100, rel=1e-3)
    assert res.terms["path"][0] == pytest.approx(math.sqrt(60**2 + 80**2 + 60**2), rel=1e-9)
    assert res.total[0] == pytest.approx(ref.total[0], rel=1e-3)
    assert res.feasible[0]
    seg = np.linalg.norm(np.diff(res.samples[0, 0], axis=0), axis=1)
    np.testing.assert_allclose(seg, seg.mean(), rtol=1e-3)


def test_parameter_sampling_would_have_been_gamed():
    # the artefact this model removes: the same bunched straight path sampled evenly in the spline
    # parameter has a height variance far from the path's own (the old model's 58.9 vs 160.7)
    sc = flat()
    W = on_axis(sc, np.linspace(0.01, 0.2, sc.n_waypoints) ** 2)
    S_param = spline.smooth(ue.PathCost(sc).control_points(W), sc.n_samples)[0, 0]
    assert abs(S_param[:, 2].var() - STRAIGHT_VAR_100) / STRAIGHT_VAR_100 > 0.3
    assert ue.PathCost(sc)(W).terms["height"][0] == pytest.approx(STRAIGHT_VAR_100, rel=1e-3)


@pytest.mark.parametrize("name", ["paper-single", "paper-three"])
def test_samples_equally_spaced_along_flyable_paths(name):
    sc = ue.load_scenario(name)
    W = np.stack(list(reference_paths(sc).values()))
    S = ue.PathCost(sc)(W, return_samples=True).samples
    seg = np.linalg.norm(np.diff(S, axis=-2), axis=-1)
    ratio = seg / seg.mean(axis=-1, keepdims=True)
    assert np.abs(ratio - 1).max() < 0.01
    np.testing.assert_allclose(S[:, :, 0], np.broadcast_to(sc.starts, S[:, :, 0].shape))
    np.testing.assert_allclose(S[:, :, -1], np.broadcast_to(sc.goals, S[:, :, -1].shape), atol=1e-9)


def test_arc_length_samples_match_a_dense_scipy_reference():
    # against an independent computation: scipy's BSpline, 20,000 points, arc length by chords
    from scipy.interpolate import BSpline

    sc = ue.load_scenario("paper-single")
    rng = np.random.default_rng(3)
    W = ue.PlanningProblem(sc).straight_line()[None] + rng.normal(0, 8.0, (4, 1, sc.n_waypoints, 3))
    cost = ue.PathCost(sc)
    S = cost(W, return_samples=True).samples[:, 0]
    C = cost.control_points(W)[:, 0]
    u = np.linspace(0, 1, 20_001)
    for p in range(len(W)):
        D = BSpline(spline.knots(sc.n_waypoints + 2), C[p], 3)(u)
        cum = np.r_[0, np.cumsum(np.linalg.norm(np.diff(D, axis=0), axis=1))]
        s = np.linspace(0, cum[-1], sc.n_samples)
        ref = np.stack([np.interp(s, cum, D[:, k]) for k in range(3)], axis=1)
        np.testing.assert_allclose(S[p], ref, atol=2e-3 * cum[-1] / sc.n_samples)


# ---------------------------------------------------------------------- climb limit
@pytest.mark.parametrize("backend", BACKENDS)
def test_one_over_steep_interval_is_flagged_climb(backend):
    # level at z = 10, then a climb to z = 10 + h over 20 horizontal units, then level again
    for rise, steep in ((12.0, False), (16.0, False), (30.0, True), (40.0, True)):
        sc = flat(
            goals=[[100, 0, 10 + rise]],
            y_range=(-50.0, 50.0),
            climb_max_deg=45.0,
            theta_max_deg=179.0,
            height_grid=ue.HeightGrid(np.zeros((2, 2)), (0, 100, -50, 50)),
            n_waypoints=10,
            n_samples=200,
        )
        from uavplan_env.cost.calibration import via_waypoints

        W = via_waypoints(sc, [[(40.0, 0.0, 10.0), (60.0, 0.0, 10.0 + rise), (100.0, 0.0, 10.0 + rise)]])
        res = ue.PathCost(sc, backend=backend)(W)
        # the spline rounds the polyline's corners: its steepest interval is a little below the
        # polyline's atan(rise / 20), never above it
        assert res.max_climb_deg[0, 0] <= math.degrees(math.atan2(rise, 20)) + 1e-6
        assert ("climb" in res.reason[0]) == steep, rise
        if steep:
            assert not res.feasible[0] and res.depth["climb"][0, 0] > 0
            # carried by J_curve, divided by w3 (the weighted total holds the plain constant)
            gentle = ue.PathCost(sc.replace(climb_max_deg=89.0), backend=backend)(W)
            extra = res.total[0] - gentle.total[0]
            assert extra == pytest.approx(sc.penalty + sc.penalty_slope * res.depth["climb"][0, 0], rel=1e-9)
        else:
            assert res.feasible[0] and res.depth["climb"][0, 0] == 0


def test_dives_count_like_climbs_and_limit_90_disables():
    sc = flat(
        starts=[[0, 0, 70]],
        goals=[[20, 0, 10]],
        y_range=(-50.0, 50.0),
        height_grid=ue.HeightGrid(np.zeros((2, 2)), (0, 100, -50, 50)),
    )
    W = ue.PlanningProblem(sc).straight_line()
    res = ue.PathCost(sc)(W)
    assert res.reason[0] == "climb"
    assert res.max_climb_deg[0, 0] == pytest.approx(math.degrees(math.atan2(60, 20)), rel=1e-9)
    assert ue.PathCost(sc.replace(climb_max_deg=90.0))(W).feasible[0]


@pytest.mark.parametrize("bad", [-5.0, 0.0, 90.5, 180.0, float("nan"), "steep"])
def test_bad_climb_limit_is_one_clear_error(bad):
    with pytest.raises(ue.ScenarioError, match=r"climb_max_deg \(TOML path\.climb_max_deg\)"):
        flat(climb_max_deg=bad)


def test_climb_limit_in_toml_round_trip(tmp_path):
    sc = ue.load_scenario("paper-single").replace(climb_max_deg=30.0)
    ue.save_scenario(sc, tmp_path / "s.toml")
    assert "climb_max_deg = 30.0" in (tmp_path / "s.toml").read_text()
    assert ue.load_scenario(tmp_path / "s.toml") == sc
    for name in ue.list_scenarios():  # the paper's world keeps the default; real worlds give their own
        sc = ue.load_scenario(name)
        assert sc.climb_max_deg == ue.DEFAULTS["climb_max_deg"] == 45.0 or sc.units == "m"


# ---------------------------------------------------------------------- diagnostics
@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    spread=st.sampled_from([1.0, 10.0, 40.0]),
    name=st.sampled_from(["paper-single", "paper-three"]),
)
def test_diagnostics_match_the_samples(seed, spread, name):
    sc = ue.load_scenario(name)
    rng = np.random.default_rng(seed)
    W = ue.PlanningProblem(sc).straight_line()[None] + rng.normal(0, spread, (3, sc.n_uav, sc.n_waypoints, 3))
    res = ue.PathCost(sc)(W, return_samples=True)
    a = np.diff(res.samples, axis=-2)
    np.testing.assert_allclose(res.path_length, np.linalg.norm(a, axis=-1).sum(-1), rtol=1e-12)
    np.testing.assert_allclose(res.path_length, res.per_uav_terms["path"], rtol=0)
    climb = np.degrees(np.arctan2(np.abs(a[..., 2]), np.hypot(a[..., 0], a[..., 1]))).max(-1)
    np.testing.assert_allclose(res.max_climb_deg, climb, atol=1e-9)
    cos = (
        np.sum(a[..., :-1, :] * a[..., 1:, :], -1)
        / np.linalg.norm(a[..., :-1, :], axis=-1)
        / np.linalg.norm(a[..., 1:, :], axis=-1)
    )
    np.testing.assert_allclose(res.max_turn_deg, np.degrees(np.arccos(np.clip(cos, -1, 1))).max(-1), atol=1e-6)
    np.testing.assert_array_equal(
        np.char.find(res.per_uav_reason.astype(str), "climb") >= 0, res.max_climb_deg > sc.climb_max_deg
    )


# ---------------------------------------------------------------------- verdicts, memory
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("far", [1e154, 1e200, -1e300])
def test_far_waypoints_keep_a_finite_penalty(backend, far):
    sc = ue.load_scenario("paper-single")
    W = np.full((1, 1, sc.n_waypoints, 3), 50.0)
    W[0, 0, 4, 0] = far
    res = ue.PathCost(sc, backend=backend)(W)
    assert np.isfinite(res.total[0]) and not res.feasible[0]
    assert "out-of-map" in res.reason[0]


@pytest.mark.parametrize(
    "field,value",
    [("z_range", (0.0, 1e200)), ("x_range", (-1e12, 100.0)), ("radars", [[50.0, 50.0, 1e100]]), ("penalty", 1e300)],
)
def test_overflowing_worlds_are_rejected_at_load(field, value):
    with pytest.raises(ue.ScenarioError, match=field.split("_")[0]):
        ue.load_scenario("paper-single").replace(**{field: value})


def test_non_finite_cost_is_never_feasible():
    sc = ue.load_scenario("paper-single")
    cost = ue.PathCost(sc)
    W = ue.PlanningProblem(sc).straight_line()[None]
    raw, _ = cost._raw(cost.control_points(W))
    raw.length[:] = np.nan  # what an overflow would produce, with no violation flagged
    raw.viol[:] = False
    res = cost._assemble(raw, None)
    assert not res.feasible[0] and res.reason[0] == "non-finite"
    assert not res.per_uav_feasible[0, 0] and res.per_uav_reason[0, 0] == "non-finite"


@pytest.mark.parametrize("backend", BACKENDS)
def test_chunked_scoring_equals_one_call(backend, monkeypatch):
    sc = ue.load_scenario("paper-three")
    rng = np.random.default_rng(5)
    W = rng.uniform(sc.box[:, 0], sc.box[:, 1], (23, sc.n_uav, sc.n_waypoints, 3))
    whole = ue.PathCost(sc, backend=backend)(W, return_samples=True)
    monkeypatch.setattr(cost_mod, "CHUNK_PATHS", 10)  # 3 fleets per chunk -> 8 chunks
    parts = ue.PathCost(sc, backend=backend)(W, return_samples=True)
    np.testing.assert_array_equal(parts.total, whole.total)
    np.testing.assert_array_equal(parts.reason, whole.reason)
    np.testing.assert_array_equal(parts.samples, whole.samples)
    np.testing.assert_array_equal(parts.max_climb_deg, whole.max_climb_deg)


# ---------------------------------------------------------------------- encodings
def test_corridor_encoding_round_trip_and_straight_line():
    sc = ue.load_scenario("paper-three")
    prob = ue.PlanningProblem(sc, encoding="corridor")
    assert prob.dim == sc.n_uav * sc.n_waypoints * 2
    X0 = prob.encode(prob.straight_line())
    np.testing.assert_allclose(X0.reshape(sc.n_uav, sc.n_waypoints, 2)[..., 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(prob.decode(X0)[0], prob.straight_line(), atol=1e-12)
    X = np.random.default_rng(0).uniform(prob.lower, prob.upper, (6, prob.dim))
    np.testing.assert_allclose(prob.encode(prob.decode(X)), X, atol=1e-9)
    # waypoints stay on their station: the along-axis coordinate is the Greville fraction
    W = prob.decode(X)
    axis = sc.goals - sc.starts
    along = (
        np.einsum("puwk,uk->puw", W[..., :2] - sc.starts[None, :, None, :2], axis[:, :2])
        / (axis[:, :2] ** 2).sum(1)[None, :, None]
    )
    np.testing.assert_allclose(
        along, np.broadcast_to(spline.greville(sc.n_waypoints + 2)[1:-1], along.shape), atol=1e-9
    )
    np.testing.assert_array_equal(prob.objective(X), ue.PathCost(sc)(W).total)
    assert np.all(prob.lower.reshape(3, -1, 2)[..., 1] == sc.z_range[0])
    # the offset bounds are exactly where the lateral line leaves the map: corners of the box
    # decode to waypoints on the map's edge, never outside
    for bound in (prob.lower, prob.upper):
        E = prob.decode(np.where(np.arange(prob.dim) % 2 == 0, bound, 50.0))[0]
        assert np.all(E[..., :2] >= sc.box[:2, 0] - 1e-9) and np.all(E[..., :2] <= sc.box[:2, 1] + 1e-9)
        on_edge = np.isclose(E[..., :2], sc.box[:2, 0], atol=1e-9) | np.isclose(E[..., :2], sc.box[:2, 1], atol=1e-9)
        assert on_edge.any(axis=-1).all()


def test_unknown_encoding_is_one_clear_error():
    with pytest.raises(ValueError, match=r"encoding: got 'polar'; allowed: 'free' \| 'corridor'"):
        ue.PlanningProblem("paper-single", encoding="polar")


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), name=st.sampled_from(["paper-single", "paper-three", "crossing-fleet"]))
def test_corridor_paths_never_loop(seed, name):
    # stations advance along each start-goal axis, so the spline does too (variation
    # diminishing): the horizontal progress along the axis never decreases, for ANY vector in the box
    sc = ue.load_scenario(name)
    prob = ue.PlanningProblem(sc, encoding="corridor")
    X = np.random.default_rng(seed).uniform(prob.lower, prob.upper, (8, prob.dim))
    S = prob.evaluate(X, return_samples=True).samples
    axis = (sc.goals - sc.starts)[:, :2]
    along = np.einsum("pusk,uk->pus", S[..., :2] - sc.starts[None, :, None, :2], axis)
    assert np.all(np.diff(along, axis=-1) >= -1e-9)


@pytest.mark.parametrize("algorithm", ["pso", "sdscho"])
def test_planned_paths_fly_within_the_limits(algorithm):
    # what `uavplan plan` does, at a small budget: the default encoding, seed 0; the best path is
    # feasible, so within the climb and turn limits, and it makes steady progress to the goal
    import optimizers

    sc = ue.load_scenario("paper-single")
    prob = ue.PlanningProblem(sc)
    assert prob.encoding == "corridor"
    best = optimizers.minimize(
        prob.objective, prob.lower, prob.upper, algorithm=algorithm, seed=0, pop_size=30, max_iter=100
    )
    res = prob.evaluate(best.x[None], return_samples=True)
    assert res.feasible[0], res.reason[0]
    assert res.max_climb_deg[0, 0] <= sc.climb_max_deg and res.max_turn_deg[0, 0] <= sc.theta_max_deg
    along = (res.samples[0, 0, :, :2] - sc.starts[0, :2]) @ (sc.goals - sc.starts)[0, :2]
    assert np.all(np.diff(along) >= 0)
    assert res.path_length[0, 0] < 1.5 * np.linalg.norm(sc.goals - sc.starts)
