"""Classical planners: settings checks, registry, grid search and OMPL planners on small worlds,
prioritised fleets, shortcutting and the waypoint fit (scored, never assumed)."""

from __future__ import annotations

import numpy as np
import pytest

import uavplan_env as ue
from baselines import planners
from baselines.planners.base import PlannerSettings, shortcut, spheres_clear
from uavplan_env.world import World

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))


def pillar_world(**kw) -> ue.Scenario:
    """Flat ground, one tall no-fly cylinder on the start-goal line."""
    base = dict(
        starts=[[10.0, 50.0, 20.0]],
        goals=[[90.0, 50.0, 20.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        nofly=[[50.0, 50.0, 10.0, 100.0]],
        n_waypoints=6,
        n_samples=60,
    )
    base.update(kw)
    return ue.Scenario(**base)


def test_settings_are_checked():
    for kw, field in (
        (dict(time_limit=0), "time_limit"),
        (dict(resolution=-1), "resolution"),
        (dict(objective="fast"), "objective"),
        (dict(margin=float("nan")), "margin"),
        (dict(seed=-1), "seed"),
    ):
        with pytest.raises(ValueError, match=field):
            PlannerSettings(**kw)
    with pytest.raises(ValueError, match="planner: got 'dijkstra'"):
        planners.plan("dijkstra", "paper-single")
    assert planners.is_planner("rrtstar") and not planners.is_planner("pso")
    assert set(planners.available()) <= set(planners.PLANNERS)


def test_spheres_and_shortcut():
    A, B = np.array([[0.0, 0, 0], [0, 0, 0]]), np.array([[10.0, 0, 0], [0, 10, 0]])
    np.testing.assert_array_equal(spheres_clear(A, B, np.array([[5.0, 1.0, 0.0, 1.5]])), [False, True])
    w = World(pillar_world())
    V = np.array([[10, 50, 20], [20, 70, 20], [30, 70, 20], [70, 70, 20], [80, 60, 20], [90, 50, 20]], dtype=float)
    S = shortcut(w, V, 1.0)
    assert S.shape[0] < V.shape[0] and (S[0] == V[0]).all() and (S[-1] == V[-1]).all()
    assert w.segments_free(S[:-1], S[1:]).free.all()
    assert np.linalg.norm(np.diff(S, axis=0), axis=1).sum() <= np.linalg.norm(np.diff(V, axis=0), axis=1).sum()


def test_astar_goes_around_the_pillar_deterministically():
    pytest.importorskip("skimage")
    sc = pillar_world()
    a = planners.plan("astar", sc, resolution=2.0)
    b = planners.plan("astar", sc, resolution=2.0, seed=5)
    assert a.found == [True] and a.feasible, a.cost.reason
    np.testing.assert_array_equal(a.polylines[0], b.polylines[0])
    straight = 80.0
    assert straight < a.cost.path_length[0, 0] < 1.2 * straight
    # the fit to the waypoints is scored, not assumed
    fit = ue.PathCost(sc)(a.waypoints[None])
    np.testing.assert_array_equal(fit.total, a.fit_cost.total)
    assert a.waypoints.shape == (1, sc.n_waypoints, 3)


def test_rrtstar_near_the_shortest_path():
    pytest.importorskip("ompl")
    sc = pillar_world()
    res = planners.plan("rrtstar", sc, time_limit=0.5, seed=1)
    assert res.found == [True] and res.feasible, res.cost.reason
    # around a radius-10.5 (inflated) pillar: the shortest path is about 85 units
    assert 80.0 < res.cost.path_length[0, 0] < 90.0
    assert World(sc).segments_free(res.polylines[0][:-1], res.polylines[0][1:]).free.all()


def test_prmstar_refuses_the_cost_objective():
    pytest.importorskip("ompl")
    with pytest.raises(ValueError, match="prmstar supports 'length' only"):
        planners.plan("prmstar", pillar_world(), objective="cost")


def test_prioritised_fleet_is_separated():
    pytest.importorskip("skimage")
    # two UAVs crossing head-on at the same altitude: the second must give way
    sc = ue.Scenario(
        starts=[[10.0, 50.0, 20.0], [90.0, 52.0, 20.0]],
        goals=[[90.0, 48.0, 20.0], [10.0, 50.0, 20.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        n_waypoints=6,
        n_samples=60,
        safe_separation=5.0,
    )
    res = planners.plan("astar", sc, resolution=2.0)
    assert res.found == [True, True]
    assert res.feasible, res.cost.reason
    assert res.info[1]["replans"] >= 1
    alone = ue.PathCost(sc).score_polylines([np.stack([s, g]) for s, g in zip(sc.starts, sc.goals, strict=True)])
    assert "separation" in alone.reason[0]


def test_prioritised_planning_flies_each_uav_at_its_own_speed():
    pytest.importorskip("skimage")
    # level routes crossing at (20, 0): 7.07 apart at one speed, a meeting when UAV 1 flies 1.5x
    # (tests/test_uav_settings.py); UAV 1 replans only then
    sc = ue.Scenario(
        starts=[[0.0, 0.0, 10.0], [20.0, -30.0, 10.0]],
        goals=[[40.0, 0.0, 10.0], [20.0, 10.0, 10.0]],
        height_grid=ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, -50.0, 50.0)),
        y_range=(-50.0, 50.0),
        min_clearance=1.0,
        n_waypoints=6,
        n_samples=60,
    )
    same = planners.plan("astar", sc, resolution=2.0)
    assert same.feasible and same.info[1]["replans"] == 0
    fast = planners.plan("astar", sc.replace(uav_speed=(None, 1.5)), resolution=2.0)
    assert fast.feasible, fast.cost.reason
    assert fast.info[1]["replans"] >= 1


def test_each_uav_is_planned_under_its_own_climb_limit():
    pytest.importorskip("ompl")
    # both climb 50 over 80 (32 degrees): UAV 0 may (45), UAV 1 (30) must lengthen its route
    sc = ue.Scenario(
        starts=[[10.0, 25.0, 5.0], [10.0, 75.0, 5.0]],
        goals=[[90.0, 25.0, 55.0], [90.0, 75.0, 55.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        n_waypoints=6,
        n_samples=60,
        uav_climb_max_deg=(None, 30.0),
    )
    # BIT*: RRT* misses UAV 1's climbing detour within 4 s for some of OMPL's random streams (which
    # depend on the tests run before, OMPL takes one seed per process), BIT* found it in 1 s for
    # every seed tried; the grid search cannot climb at 30 degrees (its moves climb 35 or 45)
    res = planners.plan("bitstar", sc, time_limit=2.0, seed=1)
    assert res.found == [True, True]
    w = World(sc)
    V = res.polylines[1]
    assert w.for_uav(1).segments_free(V[:-1], V[1:]).free.all()  # within UAV 1's own 30 degrees
    assert np.linalg.norm(np.diff(V[:, :2], axis=0), axis=1).sum() >= 50.0 / np.tan(np.radians(30.0)) - 1e-6
    straight = np.stack([sc.starts[1], sc.goals[1]])
    assert w.segments_free(straight[:-1], straight[1:]).free.all()  # UAV 0's limit would pass it
    assert not w.for_uav(1).segments_free(straight[:-1], straight[1:]).free.any()


# ---------------------------------------------------------------------- uavplan plan --algorithm PLANNER
def _plan_args(tmp_path, *extra):
    import argparse

    from baselines import plan

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    plan.add_parser(sub)
    return parser.parse_args(["plan", "--out", str(tmp_path), "--no-progress", "--quiet", *extra])


def test_plan_cli_planner_writes_polyline_and_fit(tmp_path):
    import json

    pytest.importorskip("skimage")
    from baselines import plan

    sc = pillar_world()
    toml = tmp_path / "pillar.toml"
    ue.save_scenario(sc, toml)
    out = tmp_path / "out"
    assert (
        plan.run(_plan_args(out, "--scenario", str(toml), "--algorithm", "astar", "--resolution", "2", "--no-pictures"))
        == 0
    )
    r = json.loads((out / "result.json").read_text())
    assert not (out / "path.png").exists()
    for key in ("total_cost", "feasible", "reason", "per_uav", "waypoints", "path", "curve", "polyline", "fit"):
        assert key in r
    V = np.array(r["polyline"][0])
    again = ue.PathCost(sc).score_polylines([V])
    assert r["feasible"] and np.isclose(r["total_cost"], float(again.total[0]), rtol=1e-12)
    fit = ue.PathCost(sc)(np.array(r["waypoints"])[None])
    assert r["fit"]["feasible"] == bool(fit.feasible[0]) and np.isclose(r["fit"]["total_cost"], float(fit.total[0]))


def test_plan_cli_planner_bad_arguments(tmp_path):
    from baselines import plan

    for extra, msg in (
        (("--algorithm", "astar", "--time-limit", "0"), "--time-limit"),
        (("--algorithm", "astar", "--objective", "smooth"), "--objective"),
        (("--algorithm", "prmstar", "--objective", "cost"), "prmstar supports 'length' only"),
    ):
        if extra[1] == "prmstar":
            pytest.importorskip("ompl")
        with pytest.raises(SystemExit, match=msg):
            plan.run(_plan_args(tmp_path, *extra))


def test_bench_single_runs_a_planner_beside_an_optimizer(tmp_path):
    import csv

    pytest.importorskip("skimage")
    from baselines.cli import main

    sc = pillar_world()
    toml = tmp_path / "pillar.toml"
    ue.save_scenario(sc, toml)
    out = tmp_path / "bench"
    assert (
        main(
            [
                "bench",
                "single",
                "--scenarios",
                str(toml),
                "--algorithms",
                "astar,pso",
                "--runs",
                "1",
                "--iterations",
                "5",
                "--resolution",
                "4",
                "--workers",
                "1",
                "--quiet",
                "--no-figures",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = {r["algorithm"]: r for r in csv.DictReader((out / "results.csv").open())}
    assert set(rows) == {"astar", "pso"}
    a = rows["astar"]
    assert a["feasible"] in ("True", "1") and a["evaluations"] == "0" and a["fit_total"] != ""
    assert rows["pso"]["fit_total"] == ""


def test_versus_runs_a_planner_as_an_agent(tmp_path):
    import csv

    pytest.importorskip("skimage")
    pytest.importorskip("gymnasium")
    from baselines.cli import main

    toml = tmp_path / "pillar.toml"
    ue.save_scenario(pillar_world(), toml)
    out = tmp_path / "vs"
    assert (
        main(
            [
                "bench",
                "versus",
                "--agents",
                "astar,pso",
                "--budget",
                "60",
                "--runs",
                "1",
                "--heldout",
                "0",
                "--scenarios",
                str(toml),
                "--resolution",
                "4",
                "--workers",
                "1",
                "--quiet",
                "--no-figures",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = {r["algorithm"]: r for r in csv.DictReader((out / "results.csv").open())}
    a = rows["astar"]
    assert a["kind"] == "planner" and a["evaluations"] == "1" and a["polyline_cost"] != ""
    assert abs(float(a["gap"])) < 1e-9
    assert "Cost against wall time" in (out / "summary.md").read_text()


def test_gap_to_best_known(tmp_path, monkeypatch):
    import json

    from baselines.bench import summaries
    from baselines.planners import best_known

    monkeypatch.setattr(best_known, "BEST_KNOWN_DIR", tmp_path)
    assert best_known.best_known("paper-single") is None
    assert summaries._gap_block("paper-single", ["pso"], {("paper-single", "pso"): [{"best": "150"}]}) == ""
    (tmp_path / "paper-single.json").write_text(json.dumps({"total_cost": 100.0}))
    by = {("paper-single", "pso"): [{"best": "150"}, {"best": "110"}, {"best": "130"}]}
    block = summaries._gap_block("paper-single", ["pso"], by)
    assert "| pso | 10 | 30 | 30.0% |" in block


def test_stored_best_known_paths_rescore_to_their_cost():
    import json

    from baselines.planners.best_known import BEST_KNOWN_DIR, rescore

    files = sorted(BEST_KNOWN_DIR.glob("*.json"))
    for f in files:
        e = json.loads(f.read_text())
        res = rescore(e)  # a polyline (planner records) or waypoints (optimizer and hybrid records)
        assert res.feasible[0], f.name
        np.testing.assert_allclose(res.total[0], e["total_cost"], rtol=1e-9, err_msg=f.name)
        # the command that finds it: a uavplan plan line (records), or the script's line (older planner entries)
        assert e["command"].startswith(("uavplan plan ", ".venv/bin/python scripts/best_known.py")), f.name


def test_best_known_loader_without_a_record(tmp_path, monkeypatch):
    from baselines.planners import best_known

    monkeypatch.setattr(best_known, "BEST_KNOWN_DIR", tmp_path)
    assert best_known.load_entry("no-such-scenario") is None and best_known.records() == []
    assert "| scenario | cost |" in best_known.write_table().read_text()
