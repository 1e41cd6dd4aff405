"""The bench engine (seeds, store, resume, backends, refusals, stats) on a tiny in-test benchmark.

The in-test plug-in below (``toy``) runs a small random search of its own on a sphere, so these
tests depend on nothing but the engine and ``optimizers.base``. It is importable by spawned
workers because pytest puts this directory on ``sys.path`` and spawn passes ``sys.path`` on.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from baselines.bench import stats
from baselines.bench.backends import open_backend
from baselines.bench.cli import add_common_arguments
from baselines.bench.runner import Plan, common_fingerprint, make_specs, parse_names, run_benchmark
from baselines.bench.spec import BenchError, RunOutcome, RunSpec, derive_seed, stable_hash
from baselines.bench.store import RESULTS, Store, read_results
from optimizers.base import Optimizer

HERE = Path(__file__).resolve().parent


# ----------------------------------------------------------------------------- the toy plug-in
class ToySearch(Optimizer):
    """Gaussian steps around the best point (a tiny but real optimizer)."""

    name = "toy"
    default_params = {"step": 0.2}

    def _search(self):
        X = self._uniform(self.pop_size)
        f = yield X
        k = int(np.argmin(f))
        best, fbest = X[k], f[k]
        for _ in range(self.max_iter):
            X = self._clip(best + self.params["step"] * (self.upper - self.lower) * self.rng.standard_normal(X.shape))
            f = yield X
            k = int(np.argmin(f))
            if f[k] < fbest:
                best, fbest = X[k], f[k]
            self._end_iteration()


TOY_ALGS = {"toy-a": 0.2, "toy-b": 0.05}
HELP = "toy"


def add_arguments(p):
    p.add_argument("--delay", type=float, default=0.0)
    p.add_argument("--fail-on", default="")
    p.add_argument("--die-on", default="", help="the key of a run whose worker SIGKILLs itself (as the OOM killer)")


def plan(args):
    algs = parse_names(args.algorithms, list(TOY_ALGS), "algorithm", list(TOY_ALGS))
    opts = {
        "pop_size": args.pop_size,
        "iterations": args.iterations,
        "delay": args.delay,
        "fail_on": args.fail_on,
        "die_on": args.die_on,
    }
    specs = make_specs(__name__, "toy", args.seed, ["sphere3", "sphere5"], algs, args.runs, opts)
    return Plan(specs, {**common_fingerprint(args), "algorithms": algs}, ["dim"])


def execute(spec: RunSpec) -> RunOutcome:
    if spec.options["fail_on"] == spec.key:
        raise RuntimeError("planned failure")
    if spec.options.get("die_on") == spec.key:
        os.kill(os.getpid(), signal.SIGKILL)  # only ever in a pool or Ray worker
    dim = int(spec.task.removeprefix("sphere"))
    opt = ToySearch(
        -5.0,
        5.0,
        dim=dim,
        pop_size=spec.options["pop_size"],
        max_iter=spec.options["iterations"],
        seed=spec.seed,
        step=TOY_ALGS[spec.algorithm],
    )
    t0 = time.perf_counter()
    while not opt.done:
        X = opt.ask()
        opt.tell((X * X).sum(axis=1))
    time.sleep(spec.options["delay"])
    return RunOutcome(
        best=opt.best_f,
        evaluations=opt.nfev,
        iterations=opt.nit,
        seconds=time.perf_counter() - t0,
        curve=np.asarray(opt.history),
        x=opt.best_x,
        extra={"dim": dim},
    )


def report(out, rows, meta):
    return f"# toy\n\n{len(rows)} runs\n"


def toy_args(out: Path, *extra: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_common_arguments(p, "toy")
    add_arguments(p)
    p.set_defaults(bench_name="toy", bench_module=__name__)
    return p.parse_args(["--out", str(out), "--runs", "3", "--iterations", "20", "--pop-size", "8", "--quiet", *extra])


def stable_rows(out: Path) -> list[tuple]:
    """Rows without the wall-clock column, sorted by key, plus each run's curve."""
    from baselines.bench.store import load_run

    rows = sorted(read_results(out), key=lambda r: r["key"])
    return [
        (tuple((k, v) for k, v in r.items() if k != "seconds"), tuple(load_run(out, r["key"])["curve"])) for r in rows
    ]


# ----------------------------------------------------------------------------- seeds
def test_seed_depends_on_identity_only_and_is_not_pythons_hash():
    s = derive_seed(7, "functions", "F1", "sdscho", 3)
    assert s == derive_seed(7, "functions", "F1", "sdscho", 3)
    others = {
        derive_seed(8, "functions", "F1", "sdscho", 3),
        derive_seed(7, "functions", "F2", "sdscho", 3),
        derive_seed(7, "functions", "F1", "scho", 3),
        derive_seed(7, "functions", "F1", "sdscho", 4),
        derive_seed(7, "single", "F1", "sdscho", 3),
    }
    assert s not in others and len(others) == 5
    # the same in a fresh interpreter with another string-hash salt
    code = (
        "from baselines.bench.spec import derive_seed, stable_hash;"
        "print(derive_seed(7, 'functions', 'F1', 'sdscho', 3), stable_hash('a', 1))"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    got = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    ).stdout.split()
    assert got == [str(s), str(stable_hash("a", 1))]
    with pytest.raises(BenchError, match="--seed"):
        derive_seed(-1, "b", "t", "a", 0)


# ----------------------------------------------------------------------------- backends
def test_same_numbers_serial_process_and_any_worker_count(tmp_path):
    outs = {}
    for label, extra in {"serial": ["--backend", "serial"], "p1": ["--workers", "1"], "p2": ["--workers", "2"]}.items():
        out = tmp_path / label
        assert run_benchmark(toy_args(out, *extra)) == 0
        outs[label] = stable_rows(out)
    assert len(outs["serial"]) == 2 * 2 * 3
    assert outs["serial"] == outs["p1"] == outs["p2"]
    # and the runs really differ from each other (seeds are not all equal)
    assert len({r[0][5] for r in outs["serial"]}) == 12
    assert (tmp_path / "serial" / "summary.md").read_text().startswith("# toy")


def test_failed_run_keeps_finished_rows_and_resume_finishes(tmp_path):
    out = tmp_path / "o"
    specs = plan(toy_args(out)).specs
    bad = specs[5].key
    with pytest.raises(RuntimeError, match="planned failure"):
        run_benchmark(toy_args(out, "--backend", "serial", "--fail-on", bad))
    assert len(read_results(out)) == 5
    # --fail-on is part of the options but not the fingerprint; resuming without it completes the sweep
    assert run_benchmark(toy_args(out, "--backend", "serial", "--resume")) == 0
    ref = tmp_path / "ref"
    assert run_benchmark(toy_args(ref, "--backend", "serial")) == 0
    assert stable_rows(out) == stable_rows(ref)


# ----------------------------------------------------------------------------- store
def test_torn_last_line_and_orphan_rows_are_dropped_on_resume(tmp_path):
    out = tmp_path / "o"
    assert run_benchmark(toy_args(out, "--backend", "serial")) == 0
    full = stable_rows(out)
    rows = read_results(out)
    # simulate a kill mid-write: a torn line, and a row whose run file is gone
    with open(out / RESULTS, "ab") as fh:
        fh.write(b"toy,sphere3,toy-a,1,123,0.5")
    os.remove(out / "runs" / f"{rows[2]['key']}.npz")
    with pytest.raises(BenchError, match="the last line is cut short"):  # report refuses it (issue 29)
        read_results(out)
    args = toy_args(out, "--backend", "serial", "--resume")
    meta = {"fingerprint": {"benchmark": "toy", **plan(args).fingerprint}}
    with Store.open(out, meta, list(rows[0]), resume=True) as store:
        assert len(store.finished) == len(rows) - 1 and rows[2]["key"] not in store.finished
    assert (out / RESULTS).read_bytes().endswith(b"\n")
    assert run_benchmark(args) == 0
    assert stable_rows(out) == full


def _start_toy_sweep(out: Path, delay: str) -> subprocess.Popen:
    """The toy sweep (6 runs, 2 workers, ``--delay`` seconds a run) into ``out``, in a Python of its own session."""
    code = (
        "import sys; sys.path.insert(0, %r); import test_bench_engine as t; from pathlib import Path;"
        "from baselines.bench.runner import run_benchmark;"
        "sys.exit(run_benchmark(t.toy_args(Path(%r), '--runs', '6', '--delay', %r, '--workers', '2')))"
        % (str(HERE), str(out), delay)
    )
    return subprocess.Popen(
        [sys.executable, "-c", code], start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )


def test_resume_after_sigkill_gives_the_uninterrupted_results(tmp_path):
    out = tmp_path / "killed"
    proc = _start_toy_sweep(out, "0.15")
    try:
        deadline = time.time() + 60
        while time.time() < deadline:
            if (out / RESULTS).exists() and len(read_results(out)) >= 6:
                break
            if proc.poll() is not None:
                pytest.fail(f"sweep ended before the kill: {proc.stderr.read().decode()}")
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers: a session we started
    finally:
        proc.wait(timeout=30)
    done = len(read_results(out))
    assert 6 <= done < 24, done
    assert run_benchmark(toy_args(out, "--runs", "6", "--resume")) == 0
    ref = tmp_path / "ref"
    assert run_benchmark(toy_args(ref, "--runs", "6", "--backend", "serial")) == 0
    assert stable_rows(out) == stable_rows(ref)
    assert len(stable_rows(out)) == 24


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_stops_the_sweep_and_its_workers_cleanly(tmp_path):
    out = tmp_path / "termed"
    proc = _start_toy_sweep(out, "0.3")
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not ((out / RESULTS).exists() and len(read_results(out)) >= 2):
            time.sleep(0.05)
        workers = [c for c in _children(proc.pid)]
        proc.send_signal(signal.SIGTERM)  # the parent only
        assert proc.wait(timeout=30) == 130
        assert "rerun the same command with --resume" in proc.stderr.read().decode()
        time.sleep(0.5)
        assert all(
            not Path(f"/proc/{w}").exists() or "zombie" in Path(f"/proc/{w}/status").read_text() for w in workers
        ), "workers outlived the sweep"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert run_benchmark(toy_args(out, "--runs", "6", "--resume", "--backend", "serial")) == 0
    assert len(read_results(out)) == 24


# ----------------------------------------------------------------------------- refusals
def _snapshot(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def test_out_with_results_is_refused_without_resume_and_for_another_command(tmp_path, capsys):
    out = tmp_path / "o"
    assert run_benchmark(toy_args(out, "--backend", "serial")) == 0
    before = _snapshot(out)
    assert run_benchmark(toy_args(out, "--backend", "serial")) == 2
    assert "same command" in capsys.readouterr().err
    assert run_benchmark(toy_args(out, "--backend", "serial", "--iterations", "21")) == 2
    assert "a different command" in capsys.readouterr().err
    assert run_benchmark(toy_args(out, "--backend", "serial", "--iterations", "21", "--resume")) == 2
    err = capsys.readouterr().err
    assert "iterations: 20 on disk vs 21 now" in err
    assert _snapshot(out) == before
    # resuming a finished sweep runs nothing and changes no result
    assert run_benchmark(toy_args(out, "--backend", "serial", "--resume")) == 0
    after = _snapshot(out)
    unchanged = {k for k in before if k != "bench.json"}
    assert {k: after[k] for k in unchanged} == {k: before[k] for k in unchanged} and set(after) == set(before)
    meta = json.loads(after["bench.json"])
    assert meta["resumes"][-1]["finished_before"] == 12 and meta["code"]["source_hash"]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--algorithms", "toy-a,nope"], "unknown algorithm 'nope'"),
        (["--algorithms", ","], "--algorithms is empty"),
        (["--backend", "ray", "--address", "127.0.0.1:9"], "no Ray cluster reachable"),
        (["--backend", "ray", "--address", "nonsense"], "--address must be host:port"),
        (["--address", "127.0.0.1:9"], "only meaningful with --backend ray"),
    ],
)
def test_bad_arguments_fail_fast_and_write_nothing(tmp_path, capsys, extra, message):
    out = tmp_path / "o"
    t0 = time.perf_counter()
    assert run_benchmark(toy_args(out, *extra)) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
    assert time.perf_counter() - t0 < 10


@pytest.mark.parametrize("flag", ["--runs", "--iterations", "--pop-size", "--workers"])
def test_budgets_below_one_are_rejected_by_the_parser(tmp_path, capsys, flag):
    with pytest.raises(SystemExit) as exc:
        toy_args(tmp_path / "o", flag, "0")
    assert exc.value.code == 2
    assert f"argument {flag}: must be an integer >= 1, got 0" in capsys.readouterr().err


def test_open_backend_validates():
    with pytest.raises(BenchError, match="--backend must be one of"):
        open_backend("threads", 2)
    with pytest.raises(BenchError, match="--workers"):
        open_backend("process", 0)


# ----------------------------------------------------------------------------- stats
def test_describe_by_hand():
    d = stats.describe(np.array([1.0, 2.0, 4.0]))
    assert d["best"] == 1 and d["worst"] == 4 and d["median"] == 2
    assert d["mean"] == pytest.approx(7 / 3)
    var = ((1 - 7 / 3) ** 2 + (2 - 7 / 3) ** 2 + (4 - 7 / 3) ** 2) / 2  # ddof = 1
    assert d["var"] == pytest.approx(var) and d["std"] == pytest.approx(np.sqrt(var))
    assert np.isnan(stats.describe(np.array([3.0]))["std"])


def test_ranksum_matches_scipy_without_ties_and_handles_ties():
    from scipy.stats import ranksums

    rng = np.random.default_rng(0)
    a, b = rng.normal(0, 1, 20), rng.normal(0.8, 1, 25)
    assert stats.ranksum(a, b) == pytest.approx(ranksums(a, b).pvalue, rel=1e-9)
    assert stats.ranksum(np.zeros(30), np.zeros(30)) == 1.0
    assert stats.verdict(np.zeros(30), np.ones(30)) == "+"
    assert stats.verdict(np.ones(30), np.zeros(30)) == "-"
    assert stats.verdict(a, a + 1e-12) == "="


def test_friedman_ranks_by_hand():
    means = np.array([[1.0, 2.0, 3.0], [3.0, 1.0, 2.0], [1.0, 1.0, 5.0]])
    ranks, chi2, p = stats.friedman(means)
    np.testing.assert_allclose(ranks, [(1 + 3 + 1.5) / 3, (2 + 1 + 1.5) / 3, (3 + 2 + 3) / 3])
    from scipy.stats import friedmanchisquare

    assert chi2 == pytest.approx(friedmanchisquare(*means.T).statistic)
    assert 0 <= p <= 1


def test_resume_under_changed_code_warns_and_is_recorded(tmp_path, capsys):
    out = tmp_path / "o"
    assert run_benchmark(toy_args(out, "--backend", "serial", "--runs", "1")) == 0
    meta = json.loads((out / "bench.json").read_text())
    meta["code"]["source_hash"] = "0000000000000000"  # as if the sweep had started under other code
    (out / "bench.json").write_text(json.dumps(meta))
    capsys.readouterr()
    assert run_benchmark(toy_args(out, "--backend", "serial", "--runs", "1", "--resume")) == 0
    assert "changed since this sweep started" in capsys.readouterr().err
    from baselines.bench.summaries import _code_line

    line = _code_line(json.loads((out / "bench.json").read_text()))
    assert "resumed with other source versions" in line
