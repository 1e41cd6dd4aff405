"""Hybrid agents PLANNER+OPTIMIZER, ``uavplan plan --init-from``, the corner repair and the fit that
keeps the verdict (baselines.planners.hybrid, corners, fit)."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np
import pytest

import uavplan_env as ue
from baselines.planners import corners, fit, hybrid
from uavplan_env.world import World

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))


def pillar_world() -> ue.Scenario:
    """Flat ground, one tall no-fly cylinder on the start-goal line (as tests/test_planners.py)."""
    return ue.Scenario(
        starts=[[10.0, 50.0, 20.0]],
        goals=[[90.0, 50.0, 20.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        nofly=[[50.0, 50.0, 10.0, 100.0]],
        n_waypoints=6,
        n_samples=60,
    )


def _plan_args(tmp_path, *extra):
    from baselines import plan

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    plan.add_parser(sub)
    return parser.parse_args(["plan", "--out", str(tmp_path), "--no-progress", "--quiet", "--no-pictures", *extra])


def test_hybrid_names_are_checked():
    assert hybrid.split_hybrid("RRTstar+CMAES") == ("rrtstar", "cmaes")
    assert hybrid.split_hybrid("cmaes") is None and not hybrid.is_hybrid("pso")
    with pytest.raises(ValueError, match=r"starts with 'dijkstra'; allowed planners: rrtstar"):
        hybrid.check_hybrid("dijkstra+cmaes")
    pytest.importorskip("skimage")
    with pytest.raises(ValueError, match=r"ends with 'gwo'; allowed optimizers: sdscho"):
        hybrid.check_hybrid("astar+gwo")
    assert hybrid.refine_params("cmaes") == {"sigma0": hybrid.DEFAULT_SIGMA0, "restarts": 0}
    assert hybrid.refine_params("cmaes", {"sigma0": 0.2}) == {"sigma0": 0.2, "restarts": 0}
    assert hybrid.refine_params("pso") == {}


@pytest.mark.parametrize("optimizer", ["cmaes", "pso"])
def test_refine_is_never_worse_than_its_start_and_is_reproducible(optimizer):
    pytest.importorskip("skimage")
    sc = pillar_world()
    prob = ue.PlanningProblem(sc)
    runs = [
        hybrid.plan_hybrid(
            f"astar+{optimizer}", prob, resolution=4.0, options=hybrid.RefineOptions(seed=3, max_evals=300, pop_size=10)
        )
        for _ in range(2)
    ]
    r = runs[0]
    assert r.evaluations == 300 and r.planner_seconds > 0
    assert float(r.cost.total[0]) <= r.start_cost
    np.testing.assert_allclose(r.start, hybrid.plan_start(prob, r.planned))  # the race's first start
    np.testing.assert_array_equal(r.x, runs[1].x)  # A* is deterministic, the optimizer seeded
    assert r.feasible


def test_plan_cli_hybrid_charges_both_budgets_and_init_from_refines_it(tmp_path):
    pytest.importorskip("skimage")
    from baselines import plan

    sc = pillar_world()
    toml = tmp_path / "pillar.toml"
    ue.save_scenario(sc, toml)
    first = tmp_path / "hyb"
    args = ("--scenario", str(toml), "--algorithm", "astar+cmaes", "--resolution", "4", "--max-evals", "400")
    assert plan.run(_plan_args(first, *args)) == 0
    r = json.loads((first / "result.json").read_text())
    assert r["evaluations"] == 400 and r["budget"]["evaluations_used"] == 400
    assert r["budget"]["planner_seconds"] > 0 and r["budget"]["optimizer_seconds"] > 0
    assert r["hybrid"]["planner"] == "astar" and r["hybrid"]["optimizer"] == "cmaes"
    race = r["hybrid"]["race"]  # the planner's path raced against the straight segment
    assert race["starts"] == ["planner", "straight"] and sum(run["evaluations"] for run in race["runs"]) == 400
    assert [run["probe"] for run in race["runs"]] == [60, 100]  # hybrid.PROBE_SHARES of the 400
    assert race["runs"][1 - race["winner"]]["evaluations"] <= race["runs"][1 - race["winner"]]["probe"]
    assert r["total_cost"] <= r["hybrid"]["start"]["total_cost"] and "polyline" in r
    again = ue.PathCost(sc)(np.array(r["waypoints"])[None])
    assert np.isclose(r["total_cost"], float(again.total[0]), rtol=1e-12)

    second = tmp_path / "refined"
    assert plan.run(_plan_args(second, "--init-from", str(first), "--algorithm", "cmaes", "--max-evals", "200")) == 0
    r2 = json.loads((second / "result.json").read_text())
    assert r2["scenario"] == sc.name and r2["evaluations"] == 200
    assert r2["total_cost"] <= r["total_cost"] + 1e-9
    assert r2["hybrid"]["init_from"] == str(first)


@pytest.mark.parametrize("encoding", ["corridor", "free"])
def test_fit_encoded_recovers_a_path_of_the_encoding(encoding):
    """A polyline that is the spline of a decision vector (densely sampled) is fitted back to that
    vector; a straight polyline to the straight start."""
    from uavplan_env.world import spline

    sc = pillar_world()
    prob = ue.PlanningProblem(sc, encoding=encoding)
    rng = np.random.default_rng(0)
    # a gentle detour (up to 8 units on a 100-unit map): monotone along the axis, like a planner's path
    x = hybrid.straight_start(prob) + rng.uniform(-8.0, 8.0, prob.dim)
    W = prob.decode(x)[0]
    P = spline.smooth(np.concatenate([sc.starts[:, None], W, sc.goals[:, None]], axis=1), 4000)[0]
    got = fit.fit_encoded(prob, [P])
    if encoding == "corridor":  # the spline's own parameter is the axial fraction: the fit is exact
        np.testing.assert_allclose(got, x, atol=1e-3)
    else:  # the free encoding's parameters are chord lengths (not the spline's own): fit_waypoints' fit
        from baselines.planners.base import fit_waypoints

        np.testing.assert_allclose(got, prob.encode(fit_waypoints(sc, [P]))[0], atol=1e-6)
    straight = fit.fit_encoded(prob, [np.stack([sc.starts[0], sc.goals[0]])])
    np.testing.assert_allclose(straight, hybrid.straight_start(prob), atol=1e-7)


def test_race_continues_the_better_start_and_spends_the_budget_exactly():
    """Two starts of a shifted sphere: the one at the optimum wins, the budget is spent exactly, each
    loser within its share, the result no worse than either start, and the same seed repeats it."""
    lo, hi = np.zeros(6), np.ones(6)
    opt = np.full(6, 0.3)

    def f(X):
        return np.sum((np.atleast_2d(X) - opt) ** 2, axis=1)

    starts = np.stack([np.full(6, 0.95), opt + 0.01])
    opts = hybrid.RefineOptions(seed=4, max_evals=900, pop_size=10, params={"sigma0": 0.05})
    runs = [hybrid.race(f, lo, hi, starts, "cmaes", opts) for _ in range(2)]
    r = runs[0]
    assert r.winner == 1 and r.nfev == 900 and r.fun <= min(f(starts))
    assert r.race[0]["evaluations"] <= 300 and r.race[0]["start_cost"] == pytest.approx(f(starts)[0])
    assert r.race[0]["probe_best"] > r.race[1]["probe_best"]
    np.testing.assert_array_equal(r.x, runs[1].x)
    one = hybrid.race(f, lo, hi, starts[:1], "cmaes", opts)
    assert one.nfev == 900 and one.winner == 0 and one.race[0]["probe_best"] is None
    assert [run["probe"] for run in r.race] == [135, 225]  # PROBE_SHARES of 900
    with pytest.raises(ValueError, match="probe_share"):
        hybrid.race(f, lo, hi, starts, "cmaes", hybrid.RefineOptions(max_evals=900), probe_share=0.5)
    with pytest.raises(ValueError, match="probe_share: 3 shares for 2 starts; allowed: one per start"):
        hybrid.race(f, lo, hi, starts, "cmaes", opts, probe_share=(0.1, 0.1, 0.1))


@pytest.mark.parametrize("optimizer", ["cmaes", "pso"])
def test_refine_starts_spends_the_budget_from_its_starts_and_repeats_by_seed(optimizer):
    """One options object for every refinement: CMA-ES with a budget races the starts (its record says
    who won), PSO takes them as its first rows; both spend the budget exactly, are no worse than any
    start, and the same options give the same run; ``max_iter`` makes CMA-ES a plain run."""
    lo, hi = np.zeros(5), np.ones(5)
    opt = np.full(5, 0.7)

    def f(X):
        return np.sum((np.atleast_2d(X) - opt) ** 2, axis=1)

    starts = np.stack([np.full(5, 0.1), opt + 0.02])
    o = hybrid.RefineOptions(seed=7, max_evals=400, pop_size=8)
    a, b = (hybrid.refine_starts(f, lo, hi, starts, optimizer, o) for _ in range(2))
    assert a.nfev == 400 and a.fun <= f(starts).min()
    np.testing.assert_array_equal(a.x, b.x)
    if optimizer == "cmaes":
        # the first start's probe is int(0.15 * 400) = 60 (PROBE_SHARES): its start and 7 whole generations of
        # 8 (57); the second's is 100, and as the winner it spends the rest
        assert hybrid.PROBE_SHARES == (0.15, 0.25) and a.winner == 1
        assert [r["evaluations"] for r in a.race] == [1 + 7 * 8, 400 - 57]
        equal = hybrid.refine_starts(f, lo, hi, starts, optimizer, replace(o, probe_shares=None))  # 1/3 each: 133
        assert [r["evaluations"] for r in equal.race] == [1 + 16 * 8, 400 - 129]
        plain = hybrid.refine_starts(f, lo, hi, starts, optimizer, hybrid.RefineOptions(seed=7, max_iter=5, pop_size=8))
        assert "race" not in plain and plain.nit == 5
    else:
        assert "race" not in a
    with pytest.raises(ValueError, match="max_evals: a race needs an evaluation budget"):
        hybrid.race(f, lo, hi, starts, "cmaes", hybrid.RefineOptions())


def test_planner_agents_check_their_settings_once():
    pytest.importorskip("skimage")
    from baselines.rl.agents import HybridAgent, PlannerAgent

    a = HybridAgent("astar+cmaes", 50, resolution=4.0)
    assert a.settings == {"time_limit": 1.0, "resolution": 4.0, "objective": "length", "margin": None}
    assert PlannerAgent("astar", 1, resolution=4.0).settings == a.settings
    with pytest.raises(ValueError, match="planner settings: got time; allowed: time_limit, resolution"):
        PlannerAgent("astar", 1, time=2.0)
    with pytest.raises(ValueError, match="objective: got 'fast'; allowed: length"):
        HybridAgent("astar+cmaes", 50, objective="fast")
    with pytest.raises(ValueError, match="budget must be an integer >= 1"):
        HybridAgent("astar+cmaes", 0)


def test_plan_cli_hybrid_and_init_from_mistakes_are_one_line(tmp_path):
    from baselines import plan

    for extra, msg in (
        (("--algorithm", "dijkstra+cmaes"), "--algorithm: 'dijkstra\\+cmaes' starts with 'dijkstra'"),
        (("--init-from", str(tmp_path / "nothing"), "--algorithm", "cmaes"), "--init-from: no result.json"),
    ):
        with pytest.raises(SystemExit, match=msg):
            plan.run(_plan_args(tmp_path / "o", *extra))
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "result.json").write_text(json.dumps({"scenario": "paper-single", "waypoints": [[1, 2, 3]]}))
    with pytest.raises(SystemExit, match=r"--init-from: waypoints of shape \(1, 3\); allowed: finite, shape"):
        plan.run(_plan_args(tmp_path / "o", "--init-from", str(bad), "--algorithm", "cmaes"))
    with pytest.raises(SystemExit, match="--init-from: refines with an optimizer"):
        plan.run(_plan_args(tmp_path / "o", "--init-from", str(bad), "--algorithm", "straight"))


def test_corner_repair_cuts_a_sharp_corner_to_the_turn_limit():
    sc = ue.Scenario(
        starts=[[10.0, 10.0, 30.0]],
        goals=[[90.0, 10.0, 30.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        n_waypoints=6,
        n_samples=60,
        theta_max_deg=30.0,
    )
    world = World(sc)
    V = np.array([[10.0, 10.0, 30.0], [50.0, 60.0, 30.0], [90.0, 10.0, 30.0]])  # a 102-degree corner
    cost = ue.PathCost(sc)
    before = cost.score_polylines([V])
    assert not before.feasible[0] and "turn" in before.reason[0]
    R, info = corners.round_corners(world, V, 1.0)
    after = cost.score_polylines([R])
    assert after.feasible[0], after.reason
    assert info["corner_cuts"] >= 1 and info["sharp_left"] == 0
    assert np.degrees(corners.turn_angles(R)).max() <= 0.9 * 30.0 + 1e-9
    assert world.segments_free(R[:-1], R[1:]).free.all()
    assert float(after.total[0]) < float(before.total[0])
    np.testing.assert_array_equal(R[[0, -1]], V[[0, -1]])


def test_corner_repair_leaves_a_corner_whose_cuts_are_blocked():
    """The corner wraps a no-fly cylinder from both sides: no cut is valid, the corner stays, and the
    report says so (the verdict is left to the cost)."""
    sc = ue.Scenario(
        starts=[[10.0, 10.0, 30.0]],
        goals=[[90.0, 10.0, 30.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        nofly=[[50.0, 40.0, 12.0, 100.0], [50.0, 75.0, 8.0, 100.0]],
        n_waypoints=6,
        n_samples=60,
        theta_max_deg=30.0,
    )
    world = World(sc)
    V = np.array([[10.0, 10.0, 30.0], [50.0, 60.0, 30.0], [90.0, 10.0, 30.0]])
    assert world.segments_free(V[:-1], V[1:]).free.all()
    R, info = corners.round_corners(world, V, 1.0)
    assert world.segments_free(R[:-1], R[1:]).free.all()
    if info["sharp_left"]:
        assert np.degrees(corners.turn_angles(R)).max() > 0.9 * 30.0


def test_climb_headroom_tightens_only_the_climb_check():
    sc = ue.load_scenario("paper-single")
    w = World(sc)
    t = corners.with_climb_headroom(w, 3.0)
    a, b = np.array([10.0, 10.0, 60.0]), np.array([20.0, 10.0, 60.0 + 10.0 * np.tan(np.radians(43.5))])
    assert w.segment_ok(a, b, None) and not t.segment_ok(a, b, None)
    assert t.compiled.radars is w.compiled.radars and w.tan_climb_max > t.tan_climb_max


def test_fit_keeps_the_verdict_or_says_it_could_not():
    sc = pillar_world()
    cost = ue.PathCost(sc)
    # a detour around the pillar whose least-squares fit is infeasible: the spline cuts the corners
    V = np.array([[10, 50, 20], [40, 62, 20], [60, 62, 20], [90, 50, 20]], dtype=float)
    from baselines.planners.base import fit_waypoints

    W = fit_waypoints(sc, [V])
    poly = cost.score_polylines([V])
    lsq = cost(W[None])
    assert poly.feasible[0]
    W2, res, report = fit.keep_verdict(cost, W, lsq, True, seed=0)
    if lsq.feasible[0]:
        assert report == {"method": "least-squares", "repair_evaluations": 0, "kept_verdict": True}
    else:
        assert report["method"] == "least-squares + cmaes repair" and report["kept_verdict"], report
        assert res.feasible[0] and 0 < report["repair_evaluations"] <= fit.REPAIR_EVALS
        np.testing.assert_array_equal(cost(W2[None]).total, res.total)
    # an infeasible polyline: nothing to keep, the fit is returned as it is
    W3, _, report = fit.keep_verdict(cost, W, lsq, False)
    assert W3 is W and report["kept_verdict"] and report["repair_evaluations"] == 0


def test_bench_single_and_versus_run_a_hybrid(tmp_path):
    import csv

    pytest.importorskip("skimage")
    pytest.importorskip("gymnasium")
    from baselines.cli import main

    toml = tmp_path / "pillar.toml"
    ue.save_scenario(pillar_world(), toml)
    common = ["--scenarios", str(toml), "--runs", "1", "--resolution", "4", "--workers", "1", "--quiet", "--no-figures"]
    out = tmp_path / "bench"
    argv = [
        "bench",
        "single",
        "--algorithms",
        "astar+cmaes",
        "--iterations",
        "10",
        "--pop-size",
        "10",
        "--out",
        str(out),
    ]
    assert main(argv + common) == 0
    (row,) = csv.DictReader((out / "results.csv").open())
    assert row["algorithm"] == "astar+cmaes" and row["evaluations"] == "100"
    assert float(row["planner_seconds"]) > 0 and float(row["best"]) <= float(row["fit_total"])
    vs = tmp_path / "vs"
    argv = ["bench", "versus", "--agents", "astar+cmaes", "--budget", "60", "--heldout", "0", "--out", str(vs)]
    assert main(argv + common) == 0
    (row,) = csv.DictReader((vs / "results.csv").open())
    assert row["kind"] == "hybrid" and row["evaluations"] == "60" and float(row["planner_seconds"]) > 0
    assert row["feasible"] in ("True", "1") and abs(float(row["gap"])) < 1e-9  # flown = re-scored
