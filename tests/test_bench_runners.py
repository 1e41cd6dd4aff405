"""Smoke tests of the real runners (functions, single, multi, ablation) with tiny budgets on every
installed backend: same numbers everywhere, consistent columns, summaries and figures."""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import optimizers
from baselines.bench.store import load_run, read_results
from baselines.cli import main

TINY = ["--runs", "2", "--iterations", "4", "--pop-size", "6", "--quiet"]
NOFIG = [*TINY, "--no-figures"]


def _importable(name: str) -> bool:
    try:
        optimizers.get(name)
        return True
    except ModuleNotFoundError:
        return False


ALGS = [a for a in optimizers.available() if _importable(a)]
TWO = ",".join([a for a in ("sdscho", "scho", "pso", "woa") if a in ALGS][:2])


def bench(*argv: str) -> int:
    return main(["bench", *argv])


def stable(out: Path) -> list[tuple]:
    rows = sorted(read_results(out), key=lambda r: r["key"])
    return [
        (tuple((k, v) for k, v in r.items() if k != "seconds"), tuple(load_run(out, r["key"])["curve"])) for r in rows
    ]


def test_bench_help_lists_the_runners(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    text = capsys.readouterr().out
    for name in ("functions", "single", "multi", "ablation", "report"):
        assert name in text


@pytest.mark.parametrize(
    "algs",
    [
        TWO.split(","),
        # every installed algorithm (pycma, ngopt, ...; 30-40 s on 2 cores): under -m slow. Each of them
        # runs through the ask/tell core in the default suite (test_optimizer_core, test_budget)
        pytest.param(ALGS, marks=pytest.mark.slow),
    ],
    ids=["two", "every-algorithm"],
)
def test_functions_same_numbers_serial_and_process_and_sane_columns(tmp_path, algs):
    args = ["functions", "--functions", "F1,F5,F9", "--algorithms", ",".join(algs), *TINY]
    assert bench(*args, "--backend", "serial", "--out", str(tmp_path / "s")) == 0
    assert bench(*args, "--workers", "2", "--no-figures", "--out", str(tmp_path / "p")) == 0
    assert stable(tmp_path / "s") == stable(tmp_path / "p")
    assert not list((tmp_path / "p").glob("*.png"))
    rows = read_results(tmp_path / "s")
    assert len(rows) == 3 * len(algs) * 2
    for r in rows:
        assert r["task"] in ("F1", "F5", "F9") and r["algorithm"] in algs
        assert float(r["error"]) == pytest.approx(float(r["best"]) - float(r["f_opt"]))
        if r["task"] != "F5":  # F5 is noisy; the others cannot beat their optimum
            assert float(r["best"]) >= float(r["f_opt"]) - 1e-9
        run = load_run(tmp_path / "s", r["key"])
        assert len(run["curve"]) == int(r["iterations"]) == 4
        assert run["curve"][-1] == float(r["best"])
        assert np.all(np.diff(run["curve"]) <= 0)
        assert int(r["evaluations"]) >= 6 * 4
    assert rows[0]["dim"] == "30" and {r["dim"] for r in rows if r["task"] == "F9"} == {"6"}
    summary = (tmp_path / "s" / "summary.md").read_text()
    assert "variance (ddof=1)" in summary and "std (ddof=1)" in summary and "Friedman" in summary
    for task in ("F1", "F5", "F9"):
        assert (tmp_path / "s" / f"curves_{task}.png").stat().st_size > 1000
        assert (tmp_path / "s" / f"box_{task}.png").stat().st_size > 1000


def test_shifted_functions_move_the_optimum(tmp_path):
    args = ["functions", "--functions", "F1", "--algorithms", TWO, "--backend", "serial", *NOFIG]
    assert bench(*args, "--shifted", "--out", str(tmp_path / "sh")) == 0
    assert bench(*args, "--out", str(tmp_path / "plain")) == 0
    sh, plain = read_results(tmp_path / "sh"), read_results(tmp_path / "plain")
    assert {r["task"] for r in sh} == {"F1-shifted"}
    assert [r["f_opt"] for r in sh] == [r["f_opt"] for r in plain]
    assert [r["best"] for r in sh] != [r["best"] for r in plain]
    from baselines.bench.tasks import function_task

    fn = function_task("F1-shifted", 0)
    assert np.abs(fn.optimum_x()).max() > 1.0 and fn(fn.optimum_x()) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("runner, scenario, n_uav", [("single", "paper-single", 1), ("multi", "paper-three", 3)])
def test_planning_runners_serial_equals_process_and_costs_add_up(tmp_path, runner, scenario, n_uav):
    args = [runner, "--algorithms", TWO, "--runs", "2", "--iterations", "3", "--pop-size", "5", "--quiet"]
    assert bench(*args, "--backend", "serial", "--out", str(tmp_path / "s")) == 0
    assert bench(*args, "--workers", "2", "--no-figures", "--out", str(tmp_path / "p")) == 0
    assert stable(tmp_path / "s") == stable(tmp_path / "p")
    meta = json.loads((tmp_path / "s" / "bench.json").read_text())
    assert meta["scenarios"] == {scenario: {"units": "unit"}}  # the header carries each scenario's units
    for alg in TWO.split(","):
        assert (tmp_path / "s" / f"paths_{scenario}_{alg}.png").stat().st_size > 10_000
    import uavplan_env as ue

    problem = ue.PlanningProblem(scenario)
    for r in read_results(tmp_path / "s"):
        assert r["task"] == scenario and int(r["n_uav"]) == n_uav
        per = np.array([float(v) for v in r["per_uav"].split(";")])
        assert per.size == n_uav and per.sum() == pytest.approx(float(r["best"]), rel=1e-9)
        assert float(r["fleet_average"]) == pytest.approx(float(r["best"]) / n_uav)
        x = load_run(tmp_path / "s", r["key"])["x"]
        res = problem.evaluate(x[None])
        assert res.total[0] == pytest.approx(float(r["best"]), rel=1e-9)
        assert r["feasible"] == str(int(res.feasible[0]))
    summary = (tmp_path / "s" / "summary.md").read_text()
    assert f"## {scenario}" in summary and "feasible" in summary
    if n_uav > 1:
        assert "path 3 (best)" in summary


def test_unknown_scenario_fails_fast(tmp_path, capsys):
    assert bench("single", "--scenarios", "no-such-place", "--algorithms", TWO, "--out", str(tmp_path / "o")) == 2
    assert "no-such-place" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_params_reach_the_optimizer_and_the_fingerprint(tmp_path):
    """--params pso.vmax=0.5 changes PSO's numbers (and only PSO's), equals optimizers.create with it,
    and is recorded, so a --resume without it is refused."""
    import json

    from baselines.bench.tasks import drive, function_task

    args = ["functions", "--functions", "F1", "--algorithms", "pso,woa", *NOFIG, "--backend", "serial"]
    assert bench(*args, "--out", str(tmp_path / "plain")) == 0
    assert bench(*args, "--params", "pso.vmax=0.5", "--out", str(tmp_path / "vmax")) == 0
    plain, vmax = (
        {(r["algorithm"], r["run"]): float(r["best"]) for r in read_results(tmp_path / d)} for d in ("plain", "vmax")
    )
    assert all(plain[k] != vmax[k] for k in plain if k[0] == "pso")
    assert all(plain[k] == vmax[k] for k in plain if k[0] == "woa")
    row = next(r for r in read_results(tmp_path / "vmax") if r["algorithm"] == "pso")
    fn = function_task("F1", None)
    opt = optimizers.create("pso", *fn.bounds(), pop_size=6, max_iter=4, seed=int(row["seed"]), vmax=0.5)
    assert drive(opt, fn).best == float(row["best"])
    meta = json.loads((tmp_path / "vmax" / "bench.json").read_text())
    assert meta["fingerprint"]["params"] == {"pso": {"vmax": 0.5}}
    assert "params" not in json.loads((tmp_path / "plain" / "bench.json").read_text())["fingerprint"]
    assert bench(*args, "--resume", "--out", str(tmp_path / "vmax")) == 2


@pytest.mark.parametrize(
    "item, words",
    [
        ("pso.bogus=1", ["pso", "'bogus'", "allowed:", "vmax"]),
        ("sdscho.vmax=1", ["'sdscho'", "not a selected algorithm"]),
        ("vmax", ["[ALGO.]KEY=VALUE"]),
        ("pso.vmax=[1", ["not YAML"]),
        ("vmax=3", ["woa has no parameter 'vmax'"]),  # unscoped: every selected algorithm must have it
    ],
)
def test_bad_params_fail_fast_with_one_message(tmp_path, capsys, item, words):
    assert (
        bench(
            "functions",
            "--functions",
            "F1",
            "--algorithms",
            "pso,woa",
            *NOFIG,
            "--params",
            item,
            "--out",
            str(tmp_path / "o"),
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "--params" in err
    for w in words:
        assert w in err
    assert not (tmp_path / "o").exists()


def test_bad_param_value_is_refused_before_any_run(tmp_path, capsys):
    assert (
        bench("single", "--algorithms", "cmaes", *NOFIG, "--params", "cmaes.restarts=-1", "--out", str(tmp_path / "o"))
        == 2
    )
    assert "restarts must be an integer >= 0" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.skipif(not _importable("sdscho"), reason="optimizers.sdscho has not landed")
def test_ablation_variants_on_functions_and_single(tmp_path):
    out = tmp_path / "a"
    assert (
        bench(
            "ablation",
            "--functions",
            "F1",
            "--runs",
            "1",
            "--iterations",
            "3",
            "--pop-size",
            "5",
            "--quiet",
            "--no-figures",
            "--out",
            str(out),
        )
        == 0
    )
    rows = read_results(out)
    from baselines.bench.ablation import VARIANTS

    assert {(r["task"], r["algorithm"]) for r in rows} == {(t, v) for t in ("F1", "paper-single") for v in VARIANTS}
    for r in rows:
        assert r["base_algorithm"] == VARIANTS[r["algorithm"]]["algorithm"]
        assert r["kind"] == ("function" if r["task"] == "F1" else "scenario")
    # a variant really changes the run (same seed derivation per label, different switches)
    by = {(r["task"], r["algorithm"]): r for r in rows}
    assert by[("F1", "sdscho-no-chaos_init")]["params"] == "chaos_init=False"
    summary = (out / "summary.md").read_text()
    assert "Ablation on benchmark functions" in summary and "Ablation on planning scenarios" in summary
    assert "mean rank" in summary


def test_report_rerenders_identically_and_from_a_pack(tmp_path):
    out = tmp_path / "o"
    assert (
        bench(
            "functions", "--functions", "F1,F10", "--algorithms", TWO, "--backend", "serial", *TINY, "--out", str(out)
        )
        == 0
    )
    first = (out / "summary.md").read_text()
    (out / "summary.md").unlink()
    assert bench("report", "--out", str(out)) == 0
    assert (out / "summary.md").read_text() == first
    assert bench("report", "--out", str(out), "--pack") == 0
    shutil.rmtree(out / "runs")
    (out / "curves_F1.png").unlink()
    assert bench("report", "--out", str(out)) == 0
    assert (out / "summary.md").read_text() == first and (out / "curves_F1.png").exists()
    assert bench("report", "--out", str(tmp_path / "nothing")) == 2


# ----------------------------------------------------------------------------- Ray
@pytest.mark.slow
@pytest.mark.ray
def test_ray_backend_starts_and_stops_its_own_local_ray(tmp_path):
    """Without a running Ray the runner starts a local one of --workers CPUs and shuts it down."""
    if importlib.util.find_spec("ray") is None:
        pytest.skip("ray is not installed")
    import ray

    if ray.is_initialized():
        pytest.skip("a Ray instance is already running in this process")
    args = ["functions", "--functions", "F9", "--algorithms", TWO, *NOFIG]
    assert bench(*args, "--backend", "serial", "--out", str(tmp_path / "s")) == 0
    assert bench(*args, "--backend", "ray", "--workers", "2", "--out", str(tmp_path / "r")) == 0
    assert stable(tmp_path / "s") == stable(tmp_path / "r")
    assert not ray.is_initialized()


@pytest.fixture(scope="module")
def local_ray():
    if importlib.util.find_spec("ray") is None:
        pytest.skip("ray is not installed")
    import os

    import ray

    # the raylet (and so every worker it starts) inherits the environment: let workers import the toy
    # plug-in of tests/test_bench_engine.py as pool workers do (spawn passes sys.path on)
    here, before = str(Path(__file__).resolve().parent), os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join([here, *([before] if before else [])])
    try:
        ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    finally:
        if before is None:
            os.environ.pop("PYTHONPATH")
        else:
            os.environ["PYTHONPATH"] = before
    yield ray
    ray.shutdown()


@pytest.mark.ray
def test_ray_backend_gives_the_serial_numbers(tmp_path, local_ray):
    args = ["functions", "--functions", "F1,F5", "--algorithms", TWO, *NOFIG]
    assert bench(*args, "--backend", "serial", "--out", str(tmp_path / "s")) == 0
    assert bench(*args, "--backend", "ray", "--workers", "2", "--out", str(tmp_path / "r")) == 0
    assert stable(tmp_path / "s") == stable(tmp_path / "r")
    args = [
        "multi",
        "--algorithms",
        TWO,
        "--runs",
        "1",
        "--iterations",
        "2",
        "--pop-size",
        "4",
        "--quiet",
        "--no-figures",
    ]
    assert bench(*args, "--backend", "serial", "--out", str(tmp_path / "ms")) == 0
    assert bench(*args, "--backend", "ray", "--out", str(tmp_path / "mr")) == 0
    assert stable(tmp_path / "ms") == stable(tmp_path / "mr")
    assert local_ray.is_initialized()  # the runner reused, and did not shut down, our Ray


@pytest.mark.ray
def test_a_dead_ray_worker_is_one_line_and_resume_finishes(tmp_path, local_ray, capfd):
    """A Ray worker SIGKILLed under a run (as the out-of-memory killer would) ends the sweep with the
    process pool's one line and exit 1, keeps the runs finished before it, and --resume completes it
    with the serial numbers."""
    import test_bench_engine as toy

    from baselines.bench.runner import run_benchmark

    out, ref = tmp_path / "o", tmp_path / "ref"
    victim = toy.plan(toy.toy_args(out)).specs[5].key
    capfd.readouterr()
    assert run_benchmark(toy.toy_args(out, "--backend", "ray", "--workers", "2", "--die-on", victim)) == 1
    err = capfd.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err  # was: Ray's WorkerCrashedError traceback
    assert f"a worker process died (Ray WorkerCrashedError in run {victim})" in err and "--resume" in err, err
    assert victim not in {r["key"] for r in read_results(out)} and len(read_results(out)) < 12
    assert local_ray.is_initialized()  # a Ray we did not start stays up for the rerun
    assert run_benchmark(toy.toy_args(out, "--backend", "ray", "--workers", "2", "--resume")) == 0
    assert run_benchmark(toy.toy_args(ref, "--backend", "serial")) == 0
    assert toy.stable_rows(out) == toy.stable_rows(ref)
