"""``bench single --fly`` (issue 25): the flown verdict per run in results.csv and the summary; a
sweep without it keeps its columns and fingerprint (so stored sweeps and --resume are unchanged)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import uavplan_env as ue
from baselines.bench.flight import FLY_COLUMNS
from baselines.bench.store import read_results
from baselines.cli import main

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))
TINY = ["--algorithms", "pso", "--runs", "1", "--iterations", "2", "--pop-size", "4", "--quiet", "--no-figures"]


def test_without_fly_the_sweep_is_unchanged(tmp_path) -> None:
    assert main(["bench", "single", *TINY, "--out", str(tmp_path / "o")]) == 0
    meta = json.loads((tmp_path / "o" / "bench.json").read_text())
    assert "fly" not in meta["fingerprint"]
    row = read_results(tmp_path / "o")[0]
    assert not set(FLY_COLUMNS) & set(row)
    assert "Flown by RotorPy" not in (tmp_path / "o" / "summary.md").read_text()


def test_fly_options_are_checked_first(tmp_path, capsys) -> None:
    assert main(["bench", "single", *TINY, "--fly-speed", "3", "--out", str(tmp_path / "a")]) == 2
    assert "add --fly" in capsys.readouterr().err
    assert main(["bench", "single", *TINY, "--fly", "--fly-speed", "nan", "--out", str(tmp_path / "b")]) == 2
    assert "--fly-speed" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.slow
def test_fly_adds_the_flown_verdict(tmp_path) -> None:
    pytest.importorskip("rotorpy")
    sc = ue.Scenario(starts=[[10, 50, 5]], goals=[[25, 50, 5]], height_grid=FLAT, min_clearance=1.0, name="short")
    toml = tmp_path / "short.toml"
    ue.save_scenario(sc, toml)
    out = tmp_path / "f"
    assert main(["bench", "single", *TINY, "--scenarios", str(toml), "--fly", "--out", str(out)]) == 0
    meta = json.loads((out / "bench.json").read_text())
    assert meta["fingerprint"]["fly"]["speed"] is None and meta["fingerprint"]["fly"]["scale"] == 1.0
    (row,) = read_results(out)
    assert row["flight_feasible"] in ("0", "1") and float(row["flight_tracking_max_m"]) > 0
    assert (row["flight_reason"] == "") == (row["flight_feasible"] == "1")
    summary = (out / "summary.md").read_text()
    assert "Flown by RotorPy" in summary and "| pso | 1 |" in summary
