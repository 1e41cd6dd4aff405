"""Heterogeneous fleets: each UAV's own speed, turn and climb limit ([[uav]] speed / theta_max_deg /
climb_max_deg), in the scenario (TOML, validation), the cost (J_m clock, flight limits, both
backends) and the World queries."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.cost import clock_positions
from uavplan_env.scenario.spec import scenario_from_dict
from uavplan_env.world import seg_point_d2

BACKENDS = ["numpy", "numba"]
FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, -50.0, 50.0))


def flat(starts: list[list[float]], goals: list[list[float]], **kw: Any) -> ue.Scenario:
    """A threat-free world on flat ground at z = 0, y in [-50, 50]."""
    base: dict[str, Any] = dict(
        starts=starts,
        goals=goals,
        height_grid=FLAT,
        y_range=(-50.0, 50.0),
        min_clearance=1.0,
        n_waypoints=4,
        n_samples=50,
    )
    base.update(kw)
    return ue.Scenario(**base)


def straight(sc: ue.Scenario) -> np.ndarray:
    return ue.PlanningProblem(sc, backend="numpy").straight_line()[None]


# ---------------------------------------------------------------------- scenario and TOML
def test_absent_settings_fall_back_to_the_fleet_values() -> None:
    sc = ue.load_scenario("paper-three").replace(uav_speed=(None, 2.0, None), uav_climb_max_deg=[30, None, 20.5])
    assert sc.uav_setting("speed").tolist() == [1.0, 2.0, 1.0]
    assert sc.uav_setting("climb_max_deg").tolist() == [30.0, 45.0, 20.5]
    assert sc.uav_setting("theta_max_deg").tolist() == [60.0, 60.0, 60.0]
    assert sc.uav_theta_max_deg is None and sc.uav_climb_max_deg == (30.0, None, 20.5)
    three = ue.load_scenario("paper-three")
    assert three.replace(uav_speed=(None, None, None)) == three  # all None is no setting
    sub = sc.subfleet([2, 1])
    assert sub.n_uav == 2 and sub.uav_setting("speed").tolist() == [1.0, 2.0]
    assert np.array_equal(sub.starts, sc.starts[[2, 1]])
    with pytest.raises(ue.ScenarioError, match=r"uav_setting: got 'safe_separation'"):
        sc.uav_setting("safe_separation")


def test_toml_round_trip_keeps_which_uav_gives_what(tmp_path: Path) -> None:
    text = """
name = "mixed"
[map]
x = [0, 100]
y = [0, 100]
z = [0, 100]
[[uav]]
start = [0, 10, 20]
goal = [100, 10, 20]
speed = 2.5
[[uav]]
start = [0, 50, 20]
goal = [100, 50, 20]
[[uav]]
start = [0, 90, 20]
goal = [100, 90, 20]
theta_max_deg = 30
climb_max_deg = 10.5
[path]
climb_max_deg = 40
[fleet]
speed = 1.5
"""
    p = tmp_path / "mixed.toml"
    p.write_text(text)
    sc = ue.load_scenario(p)
    assert sc.uav_setting("speed").tolist() == [2.5, 1.5, 1.5]
    assert sc.uav_setting("theta_max_deg").tolist() == [60.0, 60.0, 30.0]
    assert sc.uav_setting("climb_max_deg").tolist() == [40.0, 40.0, 10.5]
    back = ue.load_scenario(ue.save_scenario(sc, tmp_path / "back.toml"))
    assert back == sc and back.uav_speed == (2.5, None, None)
    doc = sc.to_dict()["uav"]
    assert [sorted(t) for t in doc] == [
        ["goal", "speed", "start"],
        ["goal", "start"],
        ["climb_max_deg", "goal", "start", "theta_max_deg"],
    ]
    # one inline table per UAV is the same scenario
    inline = 'name = "mixed"\n' + (
        "uav = [{start = [0, 10, 20], goal = [100, 10, 20], speed = 2.5}, {start = [0, 50, 20], goal = [100, 50, 20]},"
        " {start = [0, 90, 20], goal = [100, 90, 20], theta_max_deg = 30, climb_max_deg = 10.5}]\n"
        "[map]\nx = [0, 100]\ny = [0, 100]\nz = [0, 100]\n[path]\nclimb_max_deg = 40\n[fleet]\nspeed = 1.5\n"
    )
    p.write_text(inline)
    assert ue.load_scenario(p) == sc


@pytest.mark.parametrize(
    "key,value,pattern",
    [
        (
            "speed",
            0.0,
            r"uav_speed\[1\] \(TOML uav\[1\]\.speed\): out of range, got 0\.0; allowed: \(1e-06, 1000000\.0\]",
        ),
        ("speed", "fast", r"uav_speed\[1\] \(TOML uav\[1\]\.speed\): expected a number, got 'fast'"),
        (
            "theta_max_deg",
            181,
            r"uav_theta_max_deg\[1\] \(TOML uav\[1\]\.theta_max_deg\): out of range.*\(0\.0, 180\.0\]",
        ),
        (
            "climb_max_deg",
            90.5,
            r"uav_climb_max_deg\[1\] \(TOML uav\[1\]\.climb_max_deg\): out of range.*\(0\.0, 90\.0\]",
        ),
        ("climb_max_deg", math.nan, r"uav_climb_max_deg\[1\] \(TOML uav\[1\]\.climb_max_deg\): must be finite"),
        (
            "turn",
            3.0,
            r"uav\[1\]: unknown key\(s\) \['turn'\]; allowed: start, goal, speed, theta_max_deg, climb_max_deg",
        ),
    ],
)
def test_a_bad_uav_setting_is_one_error_naming_its_key(key: str, value: Any, pattern: str) -> None:
    doc = ue.load_scenario("paper-three").to_dict()
    doc["uav"][1][key] = value
    with pytest.raises(ue.ScenarioError, match=pattern):
        scenario_from_dict(doc)


def test_per_uav_settings_of_the_wrong_length_are_refused() -> None:
    sc = ue.load_scenario("paper-three")
    with pytest.raises(ue.ScenarioError, match=r"uav_speed \(TOML uav\.speed\): expected 3 entries, got 2"):
        sc.replace(uav_speed=(1.0, 2.0))
    with pytest.raises(ue.ScenarioError, match=r"uav_theta_max_deg \(TOML uav\.theta_max_deg\): expected 3 entries"):
        sc.replace(uav_theta_max_deg=45.0)


# ---------------------------------------------------------------------- the cost
@pytest.mark.parametrize("backend", BACKENDS)
def test_a_meeting_that_happens_only_because_one_uav_is_faster(backend: str) -> None:
    # A flies (0, 0) -> (40, 0), B (20, -30) -> (20, 10), both level at z = 10, 40 units each.
    # Equal speeds: A = (t, 0), B = (20, t - 30): distance^2 = (t-20)^2 + (t-30)^2, at least 50
    # (7.07 > 5 apart at t = 25). B at 1.5: B = (20, 1.5 t - 30) reaches (20, 0) at t = 20, when A
    # is there too: distance^2 = 3.25 (t - 20)^2, a meeting.
    sc = flat([[0, 0, 10], [20, -30, 10]], [[40, 0, 10], [20, 10, 10]])
    W = straight(sc)
    same = ue.PathCost(sc, backend=backend)(W)
    assert same.feasible[0] and same.terms["collision"][0] == 0.0
    fast = sc.replace(uav_speed=(None, 1.5))
    res = ue.PathCost(fast, backend=backend)(W)
    assert res.reason[0] == "separation" and list(res.per_uav_reason[0]) == ["separation", "separation"]
    # the clock positions, by hand: the clock runs to the last arrival, T = max(40/1, 40/1.5) = 40;
    # at tick t_j = 40 j/(n-1), A is at arc length t_j and B at min(1.5 t_j, 40)
    S = ue.PathCost(fast, backend="numpy")(W, return_samples=True).samples
    assert S is not None
    pos = clock_positions(ue.PathCost(fast).compiled, S)[0]
    t = 40.0 * np.linspace(0.0, 1.0, sc.n_samples)
    np.testing.assert_allclose(pos[0, :, 0], t, atol=1e-9)
    np.testing.assert_allclose(pos[1, :, 1], np.minimum(1.5 * t, 40.0) - 30.0, atol=1e-9)
    # and the closest approach of the linear relative motion between ticks is the hand value 0
    rel = pos[0] - pos[1]
    assert seg_point_d2(rel[:-1], np.diff(rel, axis=0), np.zeros(3)).min() == pytest.approx(0.0, abs=1e-12)
    # only the ratio of the speeds matters: scaling all of them changes nothing, to the bit
    for scaled in (sc.replace(speed=2.5), sc.replace(uav_speed=(3.0, 3.0))):
        np.testing.assert_array_equal(ue.PathCost(scaled, backend=backend)(W).per_uav_total, same.per_uav_total)
    np.testing.assert_array_equal(
        ue.PathCost(fast.replace(speed=4.0, uav_speed=(None, 6.0)), backend=backend)(W).reason, res.reason
    )
    # synchronous timing: every UAV arrives at once, whatever its speed
    sync = ue.PathCost(fast.replace(timing="synchronous"), backend=backend)(W)
    want = ue.PathCost(sc.replace(timing="synchronous"), backend=backend)(W)
    np.testing.assert_array_equal(sync.per_uav_total, want.per_uav_total)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_uav_climb_limit_makes_exactly_that_uav_infeasible(backend: str) -> None:
    # both climb 60 over a horizontal 100: atan(0.6) = 30.96 degrees, within the fleet's 45
    sc = flat([[0, -40, 10], [0, -10, 10]], [[80, 20, 70], [80, 50, 70]])  # parallel, 24 apart
    W = straight(sc)
    assert ue.PathCost(sc, backend=backend)(W).feasible[0]
    res = ue.PathCost(sc.replace(uav_climb_max_deg=(None, 30.0)), backend=backend)(W)
    assert list(res.per_uav_reason[0]) == ["", "climb"] and res.reason[0] == "climb"
    depth = math.atan2(60.0, 100.0) - math.radians(30.0)  # per interval, summed over the 49 intervals
    assert res.depth["climb"][0, 1] == pytest.approx(49 * depth, rel=1e-9)
    assert res.depth["climb"][0, 0] == 0.0
    # at exactly its limit (30.96 degrees, to LIMIT_TOL) the UAV passes
    ok = ue.PathCost(sc.replace(uav_climb_max_deg=(None, math.degrees(math.atan2(60, 100)))), backend=backend)(W)
    assert ok.feasible[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_uav_turn_limit_makes_exactly_that_uav_infeasible(backend: str) -> None:
    # two level polylines with one 90-degree corner each: sampled, the corner's heading change of
    # 90 degrees is split over at most two sample turns, so the largest is in [45, 90] degrees
    sc = flat([[0, -30, 10], [0, 30, 10]], [[40, 10, 10], [40, 50, 10]])
    poly = [
        np.array([[0, -30, 10], [40, -30, 10], [40, 10, 10.0]]),
        np.array([[0, 30, 10], [40, 30, 10], [40, 50, 10.0]]),
    ]
    cost = ue.PathCost(sc.replace(theta_max_deg=120.0, uav_theta_max_deg=(None, 30.0)), backend=backend)
    res = cost.score_polylines(poly)
    assert list(res.per_uav_reason[0]) == ["", "turn"]
    assert 45.0 - 1e-6 <= res.max_turn_deg[0, 1] <= 90.0 + 1e-6


def _hetero() -> ue.Scenario:
    return ue.load_scenario("paper-three").replace(
        uav_speed=(1.0, 2.0, 0.5), uav_theta_max_deg=(20.0, None, 90.0), uav_climb_max_deg=(None, 10.0, 60.0)
    )


def test_numba_matches_numpy_on_a_heterogeneous_fleet() -> None:
    pytest.importorskip("numba")
    sc = _hetero()
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    line = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None]
    W = np.concatenate(
        [
            rng.uniform(sc.box[:, 0], sc.box[:, 1], (150, 3, sc.n_waypoints, 3)),
            line + rng.normal(0, 3, (150, *line.shape)),
        ]
    )
    a = ue.PathCost(sc, backend="numpy")(W)
    b = ue.PathCost(sc, backend="numba")(W)
    np.testing.assert_array_equal(a.per_uav_reason, b.per_uav_reason)
    np.testing.assert_allclose(a.per_uav_total, b.per_uav_total, rtol=1e-9, atol=1e-9)
    for c in ("turn", "climb", "separation"):  # the per-UAV checks are exercised both ways
        hit = np.char.find(a.per_uav_reason.astype(str), c) >= 0
        assert hit.any() and not hit.all(), c
    # each UAV is held to its own limits: the same paths under the fleet-wide limits differ
    homo = ue.PathCost(ue.load_scenario("paper-three"), backend="numpy")(W)
    assert not np.array_equal(homo.per_uav_reason, a.per_uav_reason)


def test_default_scenarios_have_one_limit_and_speed_ratio_one() -> None:
    for name in ue.list_scenarios():
        sc = ue.load_scenario(name)
        cs = ue.PathCost(sc).compiled
        if sc.uav_speed is None:
            assert np.all(cs.speed_ratio == 1.0)
        if sc.uav_climb_max_deg is None and sc.uav_theta_max_deg is None:
            assert np.all(cs.climb_max == sc.climb_max) and np.all(cs.theta_max == sc.theta_max)


# ---------------------------------------------------------------------- World queries
@pytest.mark.parametrize("backend", BACKENDS)
def test_world_checks_the_climb_limit_of_its_uav(backend: str) -> None:
    sc = flat([[0, -40, 10], [0, -10, 10]], [[80, 20, 70], [80, 50, 70]], uav_climb_max_deg=(None, 20.0))
    A, B = [[10, 0, 10]], [[20, 0, 15]]  # 26.6 degrees
    w = ue.World(sc, backend=backend)
    assert w.uav == 0 and w.segments_free(A, B).free[0] and w.segment_ok(A[0], B[0])
    w1 = w.for_uav(1)
    assert w1.uav == 1 and w1.compiled is w.compiled
    assert w1.segments_free(A, B).reason[0] == "climb" and not w1.segment_ok(A[0], B[0])
    assert ue.World(sc, backend=backend, uav=1).segments_free(A, B).reason[0] == "climb"
    assert w1.tan_climb_max == pytest.approx(math.tan(math.radians(20.0)), rel=1e-8)
    for bad in (2, -1, 1.0, True):
        with pytest.raises(ValueError, match=r"uav: got .*; allowed: a UAV index, an integer in \[0, 2\)"):
            ue.World(sc, uav=bad)  # type: ignore[arg-type]


def test_the_fleet_animation_flies_each_uav_at_its_own_speed() -> None:
    from uavplan_env import render

    sc = flat([[0, 0, 10], [20, -30, 10]], [[40, 0, 10], [20, 10, 10]], uav_speed=(None, 1.5))
    S = ue.PathCost(sc, backend="numpy")(straight(sc), return_samples=True).samples
    assert S is not None
    P = render.fleet_positions(sc, S[0], [10.0, 20.0, 30.0])  # (times, uav, 3)
    np.testing.assert_allclose(P[:, 0, 0], [10.0, 20.0, 30.0], atol=1e-9)  # A at speed 1
    np.testing.assert_allclose(P[:, 1, 1], [-15.0, 0.0, 10.0], atol=1e-9)  # B at 1.5, arrived by t = 26.7
