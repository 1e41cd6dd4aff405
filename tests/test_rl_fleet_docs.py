"""docs/results.md's multi-agent section reports what docs/data/rl-fleet holds (re-rendered here)."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "results.md"
DATA = ROOT / "docs" / "data" / "rl-fleet"

pytestmark = pytest.mark.skipif(not (DATA / "summary.md").exists(), reason="the fleet study is not committed yet")


def test_fleet_table_is_rendered_from_the_committed_runs(tmp_path):
    from fleet_study import main

    shutil.copytree(DATA / "runs", tmp_path / "runs")
    assert main(["report", "--out", str(tmp_path)]) == 0
    table = (tmp_path / "summary.md").read_text()
    assert table == (DATA / "summary.md").read_text()
    assert table.strip() in DOC.read_text(), "docs/results.md does not show the table rendered from docs/data/rl-fleet"
    assert (tmp_path / "learning_curves.png").stat().st_size > 10_000


def test_every_committed_policy_path_was_flown_and_rescored():
    runs = [json.loads(p.read_text()) for p in sorted((DATA / "runs").glob("*/run.json"))]
    assert {r["algo"] for r in runs} >= {"ppo", "mappo", "ippo", "sdscho"}
    for r in runs:  # return == -PathCost(flown path), independently re-scored
        assert abs(r["gap"]) <= 1e-9 * r["policy_cost"], r


def test_search_table_and_tuned_file_agree():
    from fleet_study import TUNED

    from uavplan_env.registration import FLEET

    with open(DATA / "ppo_search.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    best = min(rows, key=lambda r: float(r["tail_median_cost"]))
    entry = yaml.safe_load(TUNED.read_text())[FLEET.sequential]
    for key in ("learning_rate", "n_steps", "batch_size", "n_epochs", "ent_coef", "gae_lambda", "clip_range"):
        assert float(entry[key]) == float(best[key]), key
    assert str(entry["policy_kwargs"]["net_arch"]) == best["net_arch"]
    assert f"trial {best['trial']}" in TUNED.read_text()
