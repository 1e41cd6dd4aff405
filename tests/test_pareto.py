"""Multi-objective agents and ``uavplan bench pareto``: indicators against hand-checked and
independent values (pymoo's HV), budgets, seeds, backends, the stored fronts, bad input."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import uavplan_env as ue
from baselines.bench.store import load_run, read_results
from baselines.cli import main
from baselines.errors import IndicatorError
from baselines.moo import indicators as ind
from baselines.moo import solve

TINY = ["--runs", "2", "--budget", "240", "--pop-size", "12", "--quiet"]


def bench(*argv: str) -> int:
    return main(["bench", *argv])


# ----------------------------------------------------------------------------- indicators
def test_hypervolume_of_a_hand_checked_2d_front():
    # points (1, 3), (2, 2), (3, 1) against (4, 4): staircase area 3 + 2 + 1 = 6 of 16
    F = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [3.5, 3.5]])
    assert ind.hypervolume(F, [4.0, 4.0]) == pytest.approx(6.0 / 16.0)
    assert ind.hypervolume(F[:0], [4.0, 4.0]) == 0.0
    np.testing.assert_array_equal(ind.nondominated(F), [True, True, True, False])
    # IGD+ of the dominated point a = (3.5, 3.5) against the three z: mean of |max(a - z, 0)|, in
    # units of the reference 4: (|(2.5, 0.5)| + |(1.5, 1.5)| + |(0.5, 2.5)|) / 3 / 4
    want = (2 * np.sqrt(6.5) + np.sqrt(4.5)) / 3 / 4
    assert ind.igd_plus(F[3:], F[:3], [4.0, 4.0]) == pytest.approx(want)
    assert ind.igd_plus(F[:3], F[:3], [4.0, 4.0]) == 0.0


def test_hypervolume_agrees_with_pymoo_in_four_dimensions():
    from pymoo.indicators.hv import HV

    rng = np.random.default_rng(3)
    F = rng.random((40, 4)) * 0.9
    F = F[ind.nondominated(F)]
    assert ind.hypervolume(F, np.ones(4)) == pytest.approx(HV(ref_point=np.ones(4))(F), rel=1e-12)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: ind.hypervolume([[1.0, 5.0]], [4.0, 4.0]), "does not bound the front"),
        (lambda: ind.hypervolume([[1.0, np.inf]], [4.0, 4.0]), "finite objective values"),
        (lambda: ind.hypervolume([[1.0, 1.0]], [4.0, -1.0]), "reference point"),
        (lambda: ind.igd_plus([[1.0, 1.0]], np.zeros((0, 2)), [4.0, 4.0]), "reference front: empty"),
        (lambda: ind.hypervolume(np.ones(3), [4.0, 4.0]), "expected shape"),
    ],
)
def test_bad_indicator_input_is_one_clear_error(call, match):
    with pytest.raises(IndicatorError, match=match):
        call()


# ----------------------------------------------------------------------------- agents
@pytest.mark.parametrize("name", ["nsga2", "nsga3", "moead", "smsemoa", "agemoea", "pso-ws"])
def test_agents_keep_the_budget_and_the_seed_and_return_feasible_nondominated_sets(name):
    p = ue.PlanningProblem("paper-single", objectives="length-threat")
    a = solve(name, p, 200, 10, 7)
    b = solve(name, p, 200, 10, 7)
    assert a.nfev <= 200 and a.nfev > 100
    np.testing.assert_array_equal(a.F, b.F)
    if len(a.F):
        assert np.all(a.G <= 0) and ind.nondominated(a.F).all()
        np.testing.assert_array_equal(p.objectives(a.X), a.F)  # the front re-scores to itself


def test_one_objective_call_per_generation():
    from baselines.moo import pymoo_agents

    calls = []
    p = ue.PlanningProblem("paper-single", objectives="length-threat")
    real = p.evaluate_objectives
    p.evaluate_objectives = lambda X: (calls.append(len(X)), real(X))[1]  # type: ignore[method-assign]
    res = pymoo_agents.run_moea("nsga2", p, 100, 10, 0)
    # generation batches of 10 (+ one re-scoring of the final population): never one row at a time
    assert res.nfev == 100 and calls[:10] == [10] * 10 and min(calls) == 10


def test_weighted_sum_sweep_splits_the_budget_over_the_grid():
    from baselines.moo.weighted import run_weighted_sum, weight_grid

    W = weight_grid(3, 2)
    assert W.shape == (6, 3) and np.allclose(W.sum(axis=1), 1.0)
    p = ue.PlanningProblem("paper-single", objectives="paper")
    r = run_weighted_sum("pso", p, 125, 5, 1, partitions=2)
    assert r.nfev == 125 and r.arrays["ws_best"].shape == (6,) and r.curve.shape == (6,)


# ----------------------------------------------------------------------------- bench pareto
def _rows(out):
    return sorted(({k: v for k, v in r.items() if k != "seconds"} for r in read_results(out)), key=lambda r: r["key"])


def test_bench_pareto_writes_fronts_hypervolumes_and_pictures(tmp_path):
    from pymoo.indicators.hv import HV

    # the command at a small budget (sdscho-ws: 24 evaluations per weight), and a second sweep
    args = ["pareto", "--scenarios", "paper-single", "--algorithms", "nsga2,moead,sdscho-ws,pso-ws", *TINY]
    s = tmp_path / "s"
    assert bench(*args, "--backend", "serial", "--out", str(s)) == 0
    rows = read_results(s)
    assert len(rows) == 8
    for r in rows:
        run = load_run(s, r["key"])
        ref = np.array([float(v) for v in r["reference"].split(";")])
        F = run["F"][np.all(run["F"] < ref, axis=1)]
        hv = HV(ref_point=np.ones(F.shape[1]))(F / ref) if len(F) else 0.0  # pymoo, not moocore
        assert float(r["hv"]) == pytest.approx(hv, rel=1e-9, abs=1e-15)
        assert int(r["evaluations"]) <= 240
        assert np.all(run["G"] <= 0)
    assert (s / "attainment-paper-single.png").exists() and (s / "union-paper-single.npz").exists()
    text = (s / "summary.md").read_text()
    assert "| nsga2 | 2 | " in text and "IGD+ mean" in text and "across the weight grid" in text
    # resumable: the same command with --resume runs nothing again
    assert bench(*args, "--backend", "serial", "--resume", "--out", str(s)) == 0
    assert len(read_results(s)) == 8


@pytest.mark.slow
def test_bench_pareto_process_backend_gives_the_serial_rows_and_fronts(tmp_path):
    args = ["pareto", "--algorithms", "nsga2,moead,pso-ws", *TINY, "--no-figures"]
    assert bench(*args, "--backend", "serial", "--out", str(tmp_path / "s")) == 0
    assert bench(*args, "--workers", "2", "--out", str(tmp_path / "p")) == 0
    assert _rows(tmp_path / "s") == _rows(tmp_path / "p")
    for r in read_results(tmp_path / "s"):
        np.testing.assert_array_equal(load_run(tmp_path / "s", r["key"])["F"], load_run(tmp_path / "p", r["key"])["F"])


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--objectives", "length,speed"], "unknown objective 'speed'"),
        (["--objectives", ","], "the set is empty"),
        (["--algorithms", "nsga9"], "unknown multi-objective algorithm 'nsga9'"),
        (["--budget", "0"], "--budget"),
        (["--band", "-1"], "--band must be a finite number > 0"),
    ],
)
def test_bench_pareto_bad_input_is_one_line_exit_2(tmp_path, capsys, extra, match):
    try:
        status = bench("pareto", *TINY, *extra, "--out", str(tmp_path / "o"))
    except SystemExit as exc:  # argparse's own check (--budget's type)
        status = exc.code
    assert status == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines() if not line.startswith("usage:")]
    assert len(err) == 1 and match in err[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.ray
def test_bench_pareto_ray_gives_the_serial_rows(tmp_path):
    if importlib.util.find_spec("ray") is None:
        pytest.skip("ray is not installed")
    import ray

    args = ["pareto", "--algorithms", "nsga2", "--runs", "1", "--budget", "60", "--pop-size", "6", "--quiet"]
    assert bench(*args, "--no-figures", "--backend", "serial", "--out", str(tmp_path / "s")) == 0
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert bench(*args, "--no-figures", "--backend", "ray", "--out", str(tmp_path / "r")) == 0
    finally:
        ray.shutdown()
    assert _rows(tmp_path / "s") == _rows(tmp_path / "r")
