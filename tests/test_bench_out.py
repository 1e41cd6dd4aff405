"""What a sweep leaves in ``--out``: no lock file (held for the whole run, refused to a second run,
gone afterwards), and a summary whose header states the machine's load the wall times ran at."""

from __future__ import annotations

import pytest

from baselines.bench.store import LOCK, Store
from baselines.errors import BenchError


def test_the_lock_file_exists_only_while_held(tmp_path) -> None:
    out = tmp_path / "o"
    with Store.lock(out):
        assert (out / LOCK).exists()
        with pytest.raises(BenchError, match="in use by another"):
            with Store.lock(out):
                pass
    assert not (out / LOCK).exists()
    with Store.lock(out):  # free again
        pass
    assert sorted(p.name for p in out.iterdir()) == []


def test_a_finished_sweep_leaves_no_lock_and_states_the_machine_load(tmp_path) -> None:
    import json

    import test_bench_engine as toy  # the engine's in-test plug-in

    from baselines.bench.runner import run_benchmark
    from baselines.bench.summaries import header

    out = tmp_path / "o"
    assert run_benchmark(toy.toy_args(out, "--backend", "serial")) == 0
    assert (out / "results.csv").exists() and not (out / LOCK).exists()
    machine = json.loads((out / "bench.json").read_text())["machine"]
    assert machine["cpus"] >= 1 and len(machine["load_average"]) == 3
    line = next(
        ln for ln in header("t", json.loads((out / "bench.json").read_text()), []).splitlines() if "Machine" in ln
    )
    assert "load average" in line and machine["utc"] in line and f"{machine['cpus']} CPUs" in line


def test_the_versus_summary_points_at_a_header_that_holds_the_load() -> None:
    from baselines.bench.summaries import header

    meta = {
        "fingerprint": {},
        "machine": {"cpus": 2, "load_average": [6.5, 5.0, 3.25], "utc": "2026-01-01T00:00:00+00:00"},
    }
    meta["resumes"] = [{"machine": {"cpus": 2, "load_average": [1.0, 1.0, 1.0], "utc": "2026-01-02T00:00:00+00:00"}}]
    text = header("bench versus", meta, [])
    assert "Machine: 2 CPUs; load average 6.50, 5.00, 3.25 (1, 5, 15 min) at the start (2026-01-01" in text
    assert "load average 1.00, 1.00, 1.00 (1, 5, 15 min) at the resume (2026-01-02" in text
