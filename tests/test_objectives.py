"""PlanningProblem's multi-objective view: objective vectors, constraint depths G <= 0, the
weighted sum == the scalar cost on feasible paths, threat exposure by an independent check, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env.errors import ArgumentError
from uavplan_env.terms import CATEGORIES

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))


def flat(**kw) -> ue.Scenario:
    """Flat ground at z = 0, one UAV at z = 20 flying along y = 50, a radar and a no-fly zone beside it."""
    base = dict(
        starts=[[0.0, 50.0, 20.0]],
        goals=[[100.0, 50.0, 20.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        n_waypoints=4,
        n_samples=40,
        radars=[[50.0, 35.0, 15.0]],
        nofly=[[30.0, 75.0, 5.0, 100.0]],
    )
    base.update(kw)
    return ue.Scenario(**base)


def test_names_constraints_and_reference_point():
    p = ue.PlanningProblem("paper-single")
    assert p.objective_names == ("length", "height", "turning", "threat")
    assert p.constraint_names == tuple(c for c in CATEGORIES if c != "separation")
    f = ue.PlanningProblem("paper-three")
    assert f.objective_names[-1] == "separation" and f.constraint_names == CATEGORIES
    # reference point by its documented rule: 1.5 x L0, 1.5 x 100^2/12, 98 (1 - cos 60), 10 per zone
    L0 = np.linalg.norm(np.array([100.0, 100.0, 60.0]))
    np.testing.assert_allclose(p.reference_point, [1.5 * L0, 1250.0, 98 * 0.5, 60.0])
    assert ue.PlanningProblem("paper-single", objectives="length,threat").objective_names == ("length", "threat")
    np.testing.assert_array_equal(p.objective_weights, [0.4, 0.4, 0.2, 0.0])


@pytest.mark.parametrize(
    "objectives, match",
    [
        ("length,speed", "unknown objective 'speed'"),
        ("", "the set is empty"),
        ([], "the set is empty"),
        ("length,length", "twice"),
        ("length,separation", "needs a fleet"),
    ],
)
def test_bad_objective_sets_are_one_clear_error(objectives, match):
    with pytest.raises(ArgumentError, match=match):
        ue.PlanningProblem("paper-single", objectives=objectives)


def test_non_finite_band_is_refused():
    with pytest.raises(ArgumentError, match="band"):
        ue.PlanningProblem("paper-single", band=float("nan"))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.floats(-6.0, 6.0), min_size=8, max_size=8), st.sampled_from(["numpy", "numba"]))
def test_weighted_sum_equals_the_scalar_cost_on_feasible_paths(offsets, backend):
    sc = flat()
    p = ue.PlanningProblem(sc, backend=backend, objectives="all")
    x = p.encode(p.straight_line())[0] + np.array(offsets)
    X = np.stack([x, p.encode(p.straight_line())[0]])
    r = p.evaluate_objectives(X)
    res = r.cost
    # the verdict is G <= 0, category by category
    np.testing.assert_array_equal(r.feasible, res.feasible)
    for j, c in enumerate(r.constraints):
        np.testing.assert_array_equal(r.G[:, j] > 0, res.violated[c].any(axis=1))
    assert res.feasible[1]  # the straight line is clear here
    ws = p.weighted_sum(r.F)
    np.testing.assert_array_equal(ws[res.feasible], res.total[res.feasible])  # bit for bit
    np.testing.assert_array_equal(r.penalty[res.feasible], 0.0)
    # infeasible: total = weighted sum + the penalty part (>= the penalty constant per category)
    np.testing.assert_allclose(ws + r.penalty, res.total, rtol=1e-12)
    assert np.all(r.penalty[~res.feasible] >= sc.penalty)
    # the objectives are the cost's own plain terms
    np.testing.assert_array_equal(r.F[:, 0], res.terms["path"])
    np.testing.assert_array_equal(r.F[:, 1], res.terms["height"])


def _exposure_by_dense_sampling(S, centres, radius, band, cylinder_h=None):
    """Independent reference: per sample interval, the closest approach from 200 points along it."""
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    total = 0.0
    for c, R in zip(centres, radius, strict=True):
        per = []
        for a, b in zip(S[:-1], S[1:], strict=True):
            pts = a + t * (b - a)
            if cylinder_h is None:
                d = np.linalg.norm(pts - np.array([c[0], c[1], 0.0]), axis=1).min()
            else:
                d = np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]).min()
            per.append(max(R + band - d, 0.0))
        total += np.mean(per)
    return total


def test_threat_exposure_against_a_dense_reference():
    sc = flat()
    p = ue.PlanningProblem(sc, backend="numpy", objectives="threat", band=10.0)
    W = p.straight_line()[None]
    W[0, 0, 1:3, 1] -= 8.0  # bend towards the radar
    r = p.evaluate_objectives(p.encode(W))
    S = p.cost(W, return_samples=True).samples[0, 0]
    want = _exposure_by_dense_sampling(S, [(50.0, 35.0)], [15.0], 10.0) + _exposure_by_dense_sampling(
        S, [(30.0, 75.0)], [5.0], 10.0, cylinder_h=100.0
    )
    assert want > 0.5  # the band is reached
    np.testing.assert_allclose(r.F[0, 0], want, rtol=1e-4)
    # a wider band sees more; the straight line far from both zones with a narrow band sees nothing
    wide = ue.PlanningProblem(sc, backend="numpy", objectives="threat", band=20.0).objectives(p.encode(W))
    assert wide[0, 0] > r.F[0, 0]
    narrow = ue.PlanningProblem(sc, backend="numpy", objectives="threat", band=1.0)
    assert narrow.objectives(narrow.encode(narrow.straight_line()))[0, 0] == 0.0


def test_separation_exposure_is_zero_far_apart_and_grows_closer():
    two = flat(
        starts=[[0.0, 40.0, 20.0], [0.0, 60.0, 20.0]], goals=[[100.0, 40.0, 20.0], [100.0, 60.0, 20.0]], radars=[]
    )
    p = ue.PlanningProblem(two, backend="numpy", objectives="separation", band=10.0, encoding="free")
    W = p.straight_line()[None]
    assert p.objectives(p.encode(W))[0, 0] == 0.0  # 20 apart: beyond 5 + 10
    W2 = W.copy()
    W2[0, 0, :, 1] += 6.0  # 14 apart in the middle
    near = p.evaluate_objectives(p.encode(W2))
    assert near.F[0, 0] > 0.0 and near.feasible[0]


def test_a_non_finite_objective_is_one_clear_error(monkeypatch):
    p = ue.PlanningProblem("paper-single")
    real = p.cost.__call__

    def broken(*a, **kw):
        res = real(*a, **kw)
        res.plain_terms["height"] = np.full_like(res.plain_terms["height"], np.nan)
        return res

    monkeypatch.setattr(
        p,
        "cost",
        type(
            "Broken",
            (),
            {"__call__": staticmethod(broken), "n_uav": 1, "weights": p.cost.weights, "compiled": p.cost.compiled},
        )(),
    )
    with pytest.raises(ArgumentError, match="objectives: height of fleet 0 is nan"):
        p.objectives(p.encode(p.straight_line()))
