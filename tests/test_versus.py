"""``uavplan bench versus`` end to end with tiny budgets: parity, -cost identity, backends, resume, errors."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import uavplan_env as ue
from baselines.bench.store import load_run
from baselines.cli import main

TINY_HP = [
    "policy_kwargs={net_arch: [8]}",
    "n_steps=16",
    "batch_size=16",
    "n_epochs=1",
    "sac.learning_starts=10",
    "td3.learning_starts=10",
]


def run_versus(out, *extra, agents="pso,woa,ppo,ppo-seq", budget=48, backend="serial"):
    argv = [
        "bench",
        "versus",
        "--runs",
        "2",
        "--budget",
        str(budget),
        "--agents",
        agents,
        "--heldout",
        "0",
        "--out",
        str(out),
        "--backend",
        backend,
        "--workers",
        "2",
        "--quiet",
        "--hyperparams",
        *TINY_HP,
        *extra,
    ]
    return main(argv)


def rows_of(out):
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("versus") / "serial"
    assert run_versus(out) == 0
    return out


def test_every_agent_gets_the_same_budget_and_flies_minus_cost(serial_run):
    rows = rows_of(serial_run)
    assert len(rows) == 4 * 2
    sc = ue.load_scenario("paper-single")
    cost = ue.PathCost(sc)
    for r in rows:
        assert int(r["budget"]) == 48
        ev = int(r["evaluations"])
        assert ev <= 48
        if r["kind"] == "metaheuristic":
            assert ev == 48
        else:  # PPO with 4 copies stops before a vector step could overrun: 48 = 12 steps x 4
            assert 48 - 4 < ev <= 48
        run = load_run(serial_run, r["key"])
        curve = run["curve"]
        assert curve.shape == (48,)
        assert float(r["best"]) == pytest.approx(curve[ev - 1], rel=1e-15)
        wp = run["x"].reshape(1, 1, sc.n_waypoints, 3)  # the flown path, PlanningProblem layout
        rescored = float(cost(wp).total[0])
        assert float(r["flown_cost"]) == pytest.approx(rescored, rel=1e-12)
        assert float(r["flown_return"]) == pytest.approx(-rescored, rel=1e-9)
        assert abs(float(r["gap"])) <= 1e-9 * rescored
    summary = (serial_run / "summary.md").read_text()
    assert "48 cost evaluations per agent and run" in summary and "| ppo-seq | rl | sequential | 2 |" in summary
    assert (serial_run / "versus_paper-single_cost_vs_evals.png").stat().st_size > 5000
    assert (serial_run / "versus_paper-single_learning.png").stat().st_size > 5000


def test_process_backend_gives_identical_numbers(serial_run, tmp_path):
    out = tmp_path / "proc"
    assert run_versus(out, backend="process") == 0
    a = {(r["algorithm"], r["run"]): r for r in rows_of(serial_run)}
    b = {(r["algorithm"], r["run"]): r for r in rows_of(out)}
    assert a.keys() == b.keys()
    for k in a:
        for col in ("seed", "best", "evaluations", "flown_cost", "policy_cost", "learning_curve"):
            assert a[k][col] == b[k][col], (k, col, a[k][col], b[k][col])


def test_resume_keeps_finished_runs_and_refuses_a_different_command(serial_run, tmp_path):
    assert run_versus(serial_run, "--resume") == 0  # nothing left to do
    assert len(rows_of(serial_run)) == 8
    assert run_versus(serial_run, "--resume", budget=50) == 2  # a different budget is a different command


def test_custom_agent_plugs_in_by_module_path(tmp_path):
    out = tmp_path / "custom"
    assert run_versus(out, agents="pso,tests.test_rl_agents:RandomSearch", budget=33) == 0
    rows = rows_of(out)
    assert {r["algorithm"] for r in rows} == {"pso", "tests.test_rl_agents:RandomSearch"}
    assert all(int(r["evaluations"]) == 33 for r in rows)
    assert {r["kind"] for r in rows} == {"metaheuristic", "custom"}


def test_fleet_scenario_plans_jointly(tmp_path):
    out = tmp_path / "fleet"
    assert run_versus(out, "--scenarios", "paper-three", agents="woa,ppo-seq", budget=40) == 0
    rows = rows_of(out)
    cost = ue.PathCost(ue.load_scenario("paper-three"))
    for r in rows:
        assert r["n_uav"] == "3" and int(r["evaluations"]) == 40
        x = load_run(out, r["key"])["x"].reshape(1, 3, -1, 3)
        assert float(r["flown_return"]) == pytest.approx(-float(cost(x).total[0]), rel=1e-9)


@pytest.mark.skipif(not hasattr(ue, "random_scenario"), reason="procedural scenarios not available")
def test_heldout_generalisation_columns(tmp_path):
    out = tmp_path / "held"
    argv = [
        "bench",
        "versus",
        "--runs",
        "1",
        "--budget",
        "32",
        "--agents",
        "pso,ppo",
        "--heldout",
        "2",
        "--out",
        str(out),
        "--backend",
        "serial",
        "--quiet",
        "--hyperparams",
        *TINY_HP,
    ]
    assert main(argv) == 0
    rows = {r["algorithm"]: r for r in rows_of(out)}
    assert rows["ppo"]["heldout_mode"] == "zero-shot policy"
    assert rows["pso"]["heldout_mode"].startswith("per-instance search")
    for r in rows.values():
        assert np.isfinite(float(r["heldout_cost"])) and 0.0 <= float(r["heldout_feasible"]) <= 1.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--agents", "pso,dqn"], "unknown agent 'dqn'"),
        (["--agents", "nosuchmodule:Agent"], "cannot import 'nosuchmodule:Agent'"),
        (["--budget", "0"], "must be an integer >= 1"),
        (["--scenarios", "no-such-scenario"], "--scenarios"),
    ],
)
def test_bad_arguments_fail_fast(tmp_path, capsys, args, message):
    out = tmp_path / "bad"
    try:
        code = main(["bench", "versus", "--out", str(out), "--backend", "serial", *args])
    except SystemExit as exc:  # argparse errors
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()  # nothing written


def test_the_readme_agent_example_runs():
    import re
    from pathlib import Path

    readme = Path(__file__).resolve().parents[1] / "README.md"
    section = readme.read_text().split("<!-- section:rl -->")[1].split("<!-- /section:rl -->")[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.DOTALL)
    assert blocks, "no python example in the README's rl section"
    namespace: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # its own asserts check the result
    assert namespace["res"].name == "random"


REAL_WORLDS = ("jacksboro-single", "jacksboro-fleet", "city-single", "city-fleet")


def _check_real_rows(out, scenarios, agents, budget):
    """Every (scenario, agent) has one row whose flown path re-scores to its cost, return and verdict,
    within the budget; bench.json carries each scenario's units and georeference."""
    import json

    from uavplan_env.scenario.geo import scenario_frame

    rows = rows_of(out)
    assert sorted((r["task"], r["algorithm"]) for r in rows) == sorted((s, a) for s in scenarios for a in agents)
    assert all(r["run"] == "0" for r in rows)
    for r in rows:
        sc = ue.load_scenario(r["task"])
        assert int(r["n_uav"]) == sc.n_uav and int(r["budget"]) == budget
        assert 0 < int(r["evaluations"]) <= budget
        x = load_run(out, r["key"])["x"].reshape(1, sc.n_uav, sc.n_waypoints, 3)
        res = ue.PathCost(sc)(x)
        rescored = float(res.total[0])
        assert np.isfinite(rescored)
        assert float(r["flown_cost"]) == pytest.approx(rescored, rel=1e-9)
        assert float(r["flown_return"]) == pytest.approx(-rescored, rel=1e-9)
        assert r["feasible"] == str(int(bool(res.feasible[0])))
    frames = json.loads((out / "bench.json").read_text())["scenarios"]
    for s in scenarios:
        assert frames[s] == scenario_frame(ue.load_scenario(s))


def _versus_once(out, scenarios, agents, budget, *extra):
    argv = ["bench", "versus", "--runs", "1", "--budget", str(budget), "--agents", ",".join(agents)]
    argv += ["--scenarios", ",".join(scenarios), "--heldout", "0", "--out", str(out), "--backend", "serial"]
    return main([*argv, "--quiet", "--hyperparams", *TINY_HP, *extra])


def test_versus_runs_on_the_real_worlds(tmp_path):
    """The metric georeferenced single UAV and the city fleet (buildings): a metaheuristic and a
    sampling planner (its resolution at the scenario's scale) each write a valid row at a tiny budget."""
    out = tmp_path / "real"
    scenarios, agents = ("jacksboro-single", "city-fleet"), ("pso", "rrtstar")
    assert _versus_once(out, scenarios, agents, 16, "--time-limit", "0.05", "--no-figures") == 0
    _check_real_rows(out, scenarios, agents, 16)


@pytest.mark.slow
def test_versus_runs_on_every_real_builtin(tmp_path):
    """Every real built-in with every kind of agent (RL on both interfaces), figures included."""
    out = tmp_path / "real-all"
    agents = ("cmaes", "ppo", "ppo-seq", "bitstar")
    assert _versus_once(out, REAL_WORLDS, agents, 24, "--time-limit", "0.1") == 0
    _check_real_rows(out, REAL_WORLDS, agents, 24)
    for s in REAL_WORLDS:
        assert (out / f"versus_{s}_cost_vs_evals.png").stat().st_size > 5000
