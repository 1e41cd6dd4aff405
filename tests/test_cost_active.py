"""PathCost's per-UAV ``active`` mask: an inactive UAV contributes nothing, and a masked fleet
costs exactly what the sub-scenario of its active UAVs costs (both backends)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env.cost import CostResult

BACKENDS = ["numpy", "numba"]
FLEETS = ["paper-three", "crossing-fleet", "hetero-three"]


def _waypoints(sc: ue.Scenario, pop: int, seed: int) -> np.ndarray:
    """(pop, n_uav, n_waypoints, 3): random fleets over the map and near-straight ones (so that
    feasible fleets and separation conflicts both occur)."""
    rng = np.random.default_rng(seed)
    W = rng.uniform(sc.box[:, 0], sc.box[:, 1], (pop, sc.n_uav, sc.n_waypoints, 3))
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    line = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None]
    W[: pop // 2] = line + rng.normal(0.0, 1.5, (pop // 2, *line.shape))
    return W


def _assert_same(got: CostResult, want: CostResult, rows: Any, cols: Any) -> None:
    """``got`` restricted to fleets ``rows`` and UAVs ``cols`` equals ``want`` (fleet and per UAV)."""
    np.testing.assert_allclose(got.total[rows], want.total, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(got.feasible[rows], want.feasible)
    np.testing.assert_array_equal(got.reason[rows], want.reason)
    np.testing.assert_allclose(got.per_uav_total[rows][:, cols], want.per_uav_total, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(got.per_uav_feasible[rows][:, cols], want.per_uav_feasible)
    np.testing.assert_array_equal(got.per_uav_reason[rows][:, cols], want.per_uav_reason)
    for k, v in want.terms.items():
        np.testing.assert_allclose(got.terms[k][rows], v, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(got.per_uav_terms[k][rows][:, cols], want.per_uav_terms[k], rtol=1e-12, atol=1e-9)
    for k, v in want.depth.items():
        np.testing.assert_allclose(got.depth[k][rows][:, cols], v, rtol=1e-12, atol=1e-12)
    for k in ("path_length", "max_climb_deg"):
        np.testing.assert_allclose(getattr(got, k)[rows][:, cols], getattr(want, k), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got.max_turn_deg[rows][:, cols], want.max_turn_deg, rtol=1e-9, atol=1e-6)


def _assert_inactive_is_nothing(res: CostResult, active: np.ndarray) -> None:
    off = ~active
    assert np.all(res.per_uav_total[off] == 0.0)
    for v in (*res.per_uav_terms.values(), *res.depth.values(), res.path_length, res.max_climb_deg, res.max_turn_deg):
        assert np.all(v[off] == 0.0)
    assert res.per_uav_feasible[off].all() and np.all(res.per_uav_reason[off] == "")


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", FLEETS)
def test_masked_cost_is_the_cost_of_the_active_subfleet(name: str, backend: str) -> None:
    sc = ue.load_scenario(name)
    cost = ue.PathCost(sc, backend=backend)
    W = _waypoints(sc, 40, seed=3)
    rng = np.random.default_rng(4)
    active = rng.random((len(W), sc.n_uav)) < 0.6
    active[np.arange(len(W)), rng.integers(0, sc.n_uav, len(W))] = True  # at least one per fleet
    res = cost(W, active=active)
    _assert_inactive_is_nothing(res, active)
    for pattern in {tuple(a) for a in active}:  # each mask against its sub-scenario, its fleets at once
        rows = np.flatnonzero((active == pattern).all(axis=1))
        cols = np.flatnonzero(pattern)
        sub = ue.PathCost(sc.subfleet(cols), backend=backend)
        _assert_same(res, sub(W[rows][:, cols]), rows, cols)
    # the mask matters: the population has separation conflicts with every UAV flying
    assert any("separation" in r for r in cost(W).reason)
    # all active is the unmasked call, to the bit
    full = cost(W)
    same = cost(W, active=np.ones(sc.n_uav, dtype=bool))
    np.testing.assert_array_equal(same.total, full.total)
    np.testing.assert_array_equal(same.per_uav_total, full.per_uav_total)


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_inactive_uav_is_in_no_separation_pair(backend: str) -> None:
    # crossing-fleet's straight lines conflict; deactivating all but one UAV leaves no pair at all
    sc = ue.load_scenario("crossing-fleet")
    W = ue.PlanningProblem(sc, backend="numpy").straight_line()[None]
    cost = ue.PathCost(sc, backend=backend)
    assert "separation" in cost(W).reason[0]
    for u in range(sc.n_uav):
        active = np.zeros(sc.n_uav, dtype=bool)
        active[u] = True
        res = cost(W, active=active)
        assert res.terms["collision"][0] == 0.0 and "separation" not in res.reason[0]
        assert res.total[0] == pytest.approx(res.per_uav_total[0, u], rel=1e-15)


def test_the_numba_kernel_matches_the_reference_under_a_mask() -> None:
    pytest.importorskip("numba")
    sc = ue.load_scenario("paper-three")
    W = _waypoints(sc, 300, seed=5)  # >= PARALLEL_MIN_PATHS: the threaded kernel too
    active = np.random.default_rng(6).random((len(W), sc.n_uav)) < 0.7
    active[:, 1] |= ~active.any(axis=1)
    a = ue.PathCost(sc, backend="numpy")(W, active=active)
    b = ue.PathCost(sc, backend="numba")(W, active=active)
    np.testing.assert_array_equal(a.per_uav_reason, b.per_uav_reason)
    np.testing.assert_allclose(a.per_uav_total, b.per_uav_total, rtol=1e-9, atol=1e-9)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    mask=st.lists(st.booleans(), min_size=3, max_size=3).filter(any),
    spread=st.floats(0.0, 30.0),
)
def test_property_masked_fleet_equals_its_subscenario(seed: int, mask: list[bool], spread: float) -> None:
    sc = ue.load_scenario("paper-three")
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    W = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None] + rng.normal(0.0, spread + 1e-3, (sc.n_uav, 1, 3))
    W = np.clip(W, sc.box[:, 0], sc.box[:, 1])[None]
    cols = np.flatnonzero(mask)
    res = ue.PathCost(sc, backend="numpy")(W, active=np.array(mask))
    _assert_same(res, ue.PathCost(sc.subfleet(cols), backend="numpy")(W[:, cols]), slice(None), cols)
    _assert_inactive_is_nothing(res, np.array([mask]))


def test_masked_polylines_and_return_samples() -> None:
    sc = ue.load_scenario("paper-three")
    cost = ue.PathCost(sc, backend="numpy")
    poly = [np.stack([sc.starts[u], sc.goals[u]]) for u in range(sc.n_uav)]
    active = np.array([True, False, True])
    got = cost.score_polylines(poly, active=active)
    want = ue.PathCost(sc.subfleet([0, 2]), backend="numpy").score_polylines([poly[0], poly[2]])
    _assert_same(got, want, slice(None), [0, 2])
    res = cost(_waypoints(sc, 4, 0), return_samples=True, active=active)
    assert res.samples is not None and res.samples.shape == (4, 3, sc.n_samples, 3)


@pytest.mark.parametrize(
    "active,pattern",
    [
        (np.ones((2, 3), dtype=np.int64), r"active: expected a bool array, got dtype int64"),
        ([1, 0, 1], r"active: expected a bool array, got dtype int64"),
        (np.ones(2, dtype=bool), r"active: expected shape \(3,\) or \(2, 3\), got \(2,\)"),
        (np.ones((3, 3), dtype=bool), r"active: expected shape \(3,\) or \(2, 3\), got \(3, 3\)"),
        (np.array([[True, False, False], [False, False, False]]), r"active: fleet\(s\) \[1\] have no active UAV"),
        ("yes", r"active: expected a bool array"),
    ],
)
def test_bad_active_is_one_clear_error(active: Any, pattern: str) -> None:
    sc = ue.load_scenario("paper-three")
    W = _waypoints(sc, 2, 0)
    for backend in BACKENDS:
        with pytest.raises(ValueError, match=pattern):
            ue.PathCost(sc, backend=backend)(W, active=active)
