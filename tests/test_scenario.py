"""Scenario: built-ins, TOML round trip, replace, validation errors naming field and range."""

from __future__ import annotations

import copy
import tomllib
from importlib import resources

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.scenario.spec import scenario_from_dict
from uavplan_env.world.procedural import DIFFICULTIES

BUILTINS = ["crossing-fleet", "dense-threats", "hetero-three", "paper-single", "paper-three"]


def _doc(name: str = "paper-single") -> dict:
    with (resources.files("uavplan_env.scenario") / "builtin" / f"{name}.toml").open("rb") as fh:
        return tomllib.load(fh)


def test_builtins_listed_and_loadable():
    assert set(BUILTINS) <= set(ue.list_scenarios())
    for name in BUILTINS:
        sc = ue.load_scenario(name)
        assert sc.name == name
        assert sc.starts.shape == sc.goals.shape == (sc.n_uav, 3)


def test_paper_single_is_the_paper_setting():
    sc = ue.load_scenario("paper-single")
    np.testing.assert_array_equal(sc.starts, [[0, 0, 10]])
    np.testing.assert_array_equal(sc.goals, [[100, 100, 70]])
    assert sc.n_uav == 1 and sc.n_waypoints == 10 and sc.n_samples == 100
    assert sc.weights == (0.4, 0.4, 0.2)
    assert sc.radars.shape == (3, 3) and sc.nofly.shape == (3, 4) and sc.peaks.shape == (10, 5)
    assert ue.load_scenario("paper-three").n_uav == 3


def test_load_accepts_scenario_and_path(tmp_path):
    sc = ue.load_scenario("paper-three")
    assert ue.load_scenario(sc) is sc
    p = ue.save_scenario(sc, tmp_path / "x.toml")
    assert ue.load_scenario(p) == sc
    assert ue.load_scenario(str(p)) == sc


@pytest.mark.parametrize("name", BUILTINS)
def test_save_load_round_trip(tmp_path, name):
    sc = ue.load_scenario(name)
    back = ue.load_scenario(ue.save_scenario(sc, tmp_path / f"{name}.toml"))
    assert back == sc and hash(back) == hash(sc)


def test_round_trip_with_height_grid(tmp_path):
    z = np.random.default_rng(0).uniform(0, 5, (7, 9))
    sc = ue.load_scenario("paper-single").replace(height_grid=ue.HeightGrid(z, (0, 100, 0, 100)), peaks=[])
    back = ue.load_scenario(ue.save_scenario(sc, tmp_path / "g.toml"))
    assert back == sc
    np.testing.assert_array_equal(back.height_grid.z, z)


def test_arrays_are_read_only_and_frozen():
    sc = ue.load_scenario("paper-single")
    with pytest.raises(ValueError):
        sc.starts[0, 0] = 5.0
    with pytest.raises(AttributeError):
        sc.n_waypoints = 3  # type: ignore[misc]


def test_replace_validates():
    sc = ue.load_scenario("paper-single")
    sc8 = sc.replace(n_waypoints=8)
    assert sc8.n_waypoints == 8 and sc.n_waypoints == 10
    with pytest.raises(ue.ScenarioError, match=r"n_waypoints.*allowed: an integer in \[2, 200\]"):
        sc.replace(n_waypoints=1)
    with pytest.raises(ue.ScenarioError, match="unknown Scenario field"):
        sc.replace(n_wp=3)


def test_scenario_error_is_value_error():
    assert issubclass(ue.ScenarioError, ValueError)


def _mutate(path, value):
    def f(doc):
        node = doc
        for k in path[:-1]:
            node = node[k]
        if value is _DELETE:
            del node[path[-1]]
        else:
            node[path[-1]] = value
        return doc

    return f


_DELETE = object()

BAD = [
    # (mutation, regex the one message must match: the field and the allowed range)
    (_mutate(["map"], _DELETE), r"missing required key 'map'"),
    (_mutate(["uav"], _DELETE), r"missing required key 'uav'"),
    (_mutate(["uav", 0, "goal"], _DELETE), r"uav\[0\]\.goal: missing"),
    (_mutate(["map", "z"], _DELETE), r"map: missing key\(s\) \['z'\]"),
    (_mutate(["bogus"], 1), r"unknown top-level key\(s\) \['bogus'\]; allowed"),
    (_mutate(["path", "n_wp"], 3), r"path: unknown key\(s\) \['n_wp'\]; allowed"),
    (_mutate(["path", "n_waypoints"], "ten"), r"n_waypoints .*TOML path\.n_waypoints.*expected an integer.*allowed"),
    (_mutate(["path", "n_samples"], 2.5), r"n_samples.*expected an integer"),
    (_mutate(["path", "theta_max_deg"], True), r"theta_max_deg.*expected a number"),
    (_mutate(["threats", "radars", 1, 2], -3.0), r"radars\[1\].*radius R must be > 0.*allowed: R > 0"),
    (_mutate(["threats", "nofly", 0, 2], 0.0), r"nofly\[0\].*radius R must be > 0"),
    (_mutate(["threats", "nofly", 0], [1.0, 2.0]), r"nofly\[0\].*expected 4 numbers"),
    (_mutate(["terrain", "peaks", 0, 3], 0.0), r"peaks\[0\].*xs, ys must be > 0"),
    (_mutate(["uav", 0, "start"], [-1.0, 0.0, 10.0]), r"starts\[0\].*outside the map; allowed: inside the map box"),
    (_mutate(["uav", 0, "goal"], [100.0, 100.0, 170.0]), r"goals\[0\].*outside the map"),
    (
        _mutate(["cost", "weights"], [0.5, 0.4, 0.2]),
        r"weights.*must sum to 1.*allowed: three numbers in \[0, 1\] summing to 1",
    ),
    (_mutate(["cost", "weights"], [0.5, 0.5, 0.0]), r"weights\[2\].*w3 must be > 0"),
    (_mutate(["cost", "weights"], [0.5, 0.5]), r"weights.*expected \[w1, w2, w3\]"),
    (_mutate(["uav", 0, "start"], [30.0, 60.0, 10.0]), r"starts\[0\].*inside radar 0.*allowed: outside every radar"),
    (_mutate(["uav", 0, "start"], [50.0, 15.0, 50.0]), r"starts\[0\].*inside no-fly zone 0"),
    (_mutate(["uav", 0, "start"], [50.0, 50.0, 30.0]), r"starts\[0\].*above the terrain.*min_clearance"),
    (_mutate(["map", "x"], [100.0, 0.0]), r"x_range.*min must be < max"),
    (_mutate(["fleet", "timing"], "async"), r"timing.*allowed: 'constant-speed' \| 'synchronous'"),
    (_mutate(["penalty", "mode"], "soft"), r"penalty_mode.*allowed: 'finite' \| 'strict'"),
    (_mutate(["penalty", "constant"], -1.0), r"penalty .*TOML penalty\.constant.*out of range"),
    (_mutate(["terrain", "combine"], "min"), r"terrain_combine.*allowed: 'max' \| 'sum'"),
    (_mutate(["terrain", "a"], "one"), r"terrain_constants\[a\].*expected a number"),
    (_mutate(["fleet", "speed"], 0.0), r"speed.*out of range"),
]


@pytest.mark.parametrize("mutate,pattern", BAD)
def test_bad_input_raises_one_clear_error(mutate, pattern):
    doc = mutate(copy.deepcopy(_doc()))
    with pytest.raises(ue.ScenarioError, match=pattern):
        scenario_from_dict(doc)


def test_fleet_goals_must_be_separated():
    doc = _doc("paper-three")
    doc["uav"][1]["goal"] = [98.0, 99.0, 69.0]
    with pytest.raises(ue.ScenarioError, match=r"goals.*UAVs 0 and 1 are .* apart.*safe_separation"):
        scenario_from_dict(doc)


def test_unknown_name_or_missing_file():
    with pytest.raises(ue.ScenarioError, match="neither a built-in name nor a TOML file"):
        ue.load_scenario("no-such-scenario")


def test_invalid_toml(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("name = [unclosed")
    with pytest.raises(ue.ScenarioError, match="not valid TOML"):
        ue.load_scenario(p)


def test_direct_construction_defaults():
    sc = ue.Scenario(starts=[[0, 0, 10]], goals=[[90, 90, 50]])
    assert sc.weights == ue.DEFAULTS["weights"] and sc.theta_max_deg == 60.0
    assert sc.peaks.shape == (0, 5) and sc.radars.shape == (0, 3) and sc.nofly.shape == (0, 4)


# ---------------------------------------------------------------------- procedural generator
@pytest.mark.parametrize("difficulty", ["easy", "medium", "hard"])
@pytest.mark.parametrize("n_uav", [1, 3])
def test_random_scenario_valid_and_seeded(difficulty, n_uav):
    a = ue.random_scenario(7, difficulty, n_uav=n_uav)
    b = ue.random_scenario(7, difficulty, n_uav=n_uav)
    c = ue.random_scenario(8, difficulty, n_uav=n_uav)
    assert a == b and a != c
    assert a.n_uav == n_uav
    cfg = DIFFICULTIES[difficulty]
    assert a.peaks.shape[0] == cfg["peaks"] and a.radars.shape[0] == cfg["radars"]
    assert a.theta_max_deg == cfg["theta"]
    # a valid Scenario (re-validated through replace) whose cost model works
    assert a.replace() == a
    res = ue.PathCost(a)(ue.PlanningProblem(a).straight_line())
    assert np.isfinite(res.total).all()


def test_random_scenario_generator_and_bad_args():
    g1, g2 = np.random.default_rng(3), np.random.default_rng(3)
    s1 = [ue.random_scenario(g1, "medium") for _ in range(3)]
    s2 = [ue.random_scenario(g2, "medium") for _ in range(3)]
    assert s1 == s2 and s1[0] != s1[1]
    with pytest.raises(ValueError, match="difficulty"):
        ue.random_scenario(0, "insane")
    with pytest.raises(ValueError, match="seed_or_generator"):
        ue.random_scenario(None)
    with pytest.raises(ValueError, match="n_uav"):
        ue.random_scenario(0, n_uav=0)


def test_new_cost_model_is_cheap():
    # the RL env builds one PathCost per procedural scenario: the dense spline basis is cached
    a = ue.PathCost(ue.random_scenario(1, "easy"))
    b = ue.PathCost(ue.random_scenario(2, "hard"))
    assert a.compiled.dense_weights is b.compiled.dense_weights


# ------------------------------------------------------------------- the issue-18 cases: one ScenarioError each
_BASE = "[map]\nx = [0, 100]\ny = [0, 100]\nz = [0, 100]\n[[uav]]\nstart = [0, 0, 10]\ngoal = [100, 100, 70]\n"
_GRID = '[terrain]\ngrid = "{g}"\ngrid_extent = [0, 100, 0, 100]\n'


@pytest.mark.parametrize(
    ("text", "field", "allowed"),
    [
        (_BASE + "[threats]\nradars = 5\n", "threats.radars", "a list of rows of 3 numbers"),
        (_BASE.replace("x = [0, 100]", "x = {a = 0, b = 100}"), "map.x", "two numbers min < max"),
        (_BASE.replace("x = [0, 100]", "x = [0, " + "9" * 310 + "]"), "map.x", "magnitude <= 1e+09"),
        (_BASE.replace("x = [0, 100]", "x = [0, " + "9" * 4301 + "]"), "not readable TOML", "at most 4300 digits"),
        (_BASE + "[threats]\nradars = " + "[" * 500 + "]" * 500 + "\n", "nested too deeply", "nested at most 8 deep"),
        (_BASE + "[threats]\nradars = " + "[" * 12 + "]" * 12 + "\n", "nested more than 8 deep", "at most 8"),
        (_BASE + "[threats]\nradars = [[1, 2, " + "9" * 310 + "]]\n", "threats.radars[0]", "magnitude <= 1e+09"),
        (_BASE + "[terrain]\na = " + "9" * 310 + "\n", "terrain.a..g[a]", "1000000000.0"),
        (_BASE + "[path]\nn_waypoints = " + "9" * 310 + "\n", "path.n_waypoints", "an integer in [2, 200]"),
        (_BASE + "[penalty]\nconstant = inf\n", "penalty.constant", "(0.0, 1000000000000000.0]"),
        (_BASE + "[cost]\nweights = {a = 1, b = 2, c = 3}\n", "cost.weights", "three numbers"),
        (_BASE + "[terrain]\npeaks = [{a = 1, b = 2, c = 3, d = 4, e = 5}]\n", "terrain.peaks[0]", "5 numbers"),
        (
            _BASE + '[terrain]\ngrid = "g.npy"\ngrid_extent = {a = 1, b = 2, c = 3, d = 4}\n',
            "terrain.grid_extent",
            "four numbers",
        ),
        (f'name = "{"n" * 300}"\n' + _BASE, "name", "at most 256 characters"),
        (
            "[map]\nx = [0, 100]\ny = [0, 100]\nz = [0, 100]\n"
            + "[[uav]]\nstart = [1, 1, 50]\ngoal = [90, 90, 50]\n" * 1025,
            "uav: 1025",
            "at most 1024 UAVs",
        ),
        (
            _BASE + "[threats]\nradars = [" + ",".join(["[-500, 0, 1]"] * 10_001) + "]\n",
            "threats.radars",
            "at most 10000 rows",
        ),
    ],
)
def test_every_bad_toml_is_one_scenario_error(tmp_path, text, field, allowed):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ue.ScenarioError) as info:
        ue.load_scenario(path)
    msg = str(info.value)
    assert field in msg and allowed in msg and "\n" not in msg, msg


@pytest.mark.parametrize(
    ("heights", "what"), [(1e308, "too large (1e+308)"), (1e12, "too large (1e+12)"), (np.inf, "non-finite")]
)
def test_grid_heights_beyond_the_world_bound_are_refused(tmp_path, heights, what):
    np.save(tmp_path / "g.npy", np.full((4, 4), heights))
    (tmp_path / "s.toml").write_text(_BASE + _GRID.format(g="g.npy"))
    import re

    with pytest.raises(ue.ScenarioError, match=r"terrain.grid.*" + re.escape(what)):
        ue.load_scenario(tmp_path / "s.toml")
    np.save(tmp_path / "g.npy", np.full((4, 4), 1e9 - 1))  # at the bound: it loads (starts are then underground)
    with pytest.raises(ue.ScenarioError, match="below the terrain"):
        ue.load_scenario(tmp_path / "s.toml")


def test_a_fifo_grid_is_refused_without_opening_it(tmp_path):
    import os

    os.mkfifo(tmp_path / "g.npy")  # opening it for reading would block forever
    (tmp_path / "s.toml").write_text(_BASE + _GRID.format(g="g.npy"))
    with pytest.raises(ue.ScenarioError, match="is not a regular file"):
        ue.load_scenario(tmp_path / "s.toml")
    (tmp_path / "s.toml").write_text(_BASE + _GRID.format(g=str(tmp_path)))  # a directory
    with pytest.raises(ue.ScenarioError, match="is not a regular file"):
        ue.load_scenario(tmp_path / "s.toml")


def test_a_huge_grid_is_refused_from_its_header(tmp_path):
    with open(tmp_path / "g.npy", "wb") as fh:  # a header promising 25 M nodes, no data: never read
        np.lib.format.write_array_header_1_0(fh, {"descr": "<f8", "fortran_order": False, "shape": (5000, 5000)})
    (tmp_path / "s.toml").write_text(_BASE + _GRID.format(g="g.npy"))
    with pytest.raises(ue.ScenarioError, match=r"shape \(5000, 5000\).*at most 16777216 nodes"):
        ue.load_scenario(tmp_path / "s.toml")


def test_limits_are_checked_before_the_pairwise_work():
    import time

    from uavplan_env.scenario.fields import LIMITS

    n = LIMITS["starts"] + 1
    t0 = time.perf_counter()
    with pytest.raises(ue.ScenarioError, match=f"{n} rows; allowed: at most {n - 1} rows"):
        ue.Scenario(starts=np.zeros((n, 3)), goals=np.ones((n, 3)))
    assert time.perf_counter() - t0 < 1.0
    # the largest fleet against the most radars: validated in O(n_uav * n_radar) time, O(n) memory
    k = LIMITS["starts"]
    xy = np.c_[np.arange(k) % 32 * 3.0 + 1, np.arange(k) // 32 * 3.0 + 1]
    sc = ue.Scenario(
        starts=np.c_[xy, np.full(k, 50.0)],
        goals=np.c_[xy, np.full(k, 90.0)],
        safe_separation=1.0,
        radars=np.c_[
            np.full((LIMITS["radars"], 1), -500.0), np.zeros((LIMITS["radars"], 1)), np.ones((LIMITS["radars"], 1))
        ],
        z_range=(0.0, 100.0),
    )
    assert sc.n_uav == k


def test_closest_pair_is_named_for_equal_points():
    with pytest.raises(ue.ScenarioError, match="UAVs 0 and 2 are 0 apart"):
        ue.Scenario(starts=[[1, 1, 50], [50, 50, 50], [1, 1, 50]], goals=[[90, 90, 50], [60, 90, 50], [90, 10, 50]])
