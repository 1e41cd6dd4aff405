"""A MORL-Baselines algorithm (CAPQL) trains briefly on the vector-reward env and its front is
scored like the MOEAs' (scripts/morl_front.py; wandb disabled, no network)."""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_capql_trains_on_the_mo_env_and_reports_a_front(tmp_path, monkeypatch):
    if importlib.util.find_spec("morl_baselines") is None:
        pytest.skip("morl-baselines is not installed (extra morl)")
    monkeypatch.setenv("WANDB_MODE", "disabled")
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import morl_front
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    out = tmp_path / "capql"
    res = morl_front.main(["--steps", "260", "--learning-starts", "200", "--eval-weights", "6", "--out", str(out)])
    saved = json.loads((out / "front.json").read_text())
    assert saved["steps"] == 260 and saved["objectives"] == ["length", "height", "turning", "threat"]
    F = np.array(saved["front"]).reshape(-1, 4)
    assert len(F) <= saved["feasible_paths"] <= 6 and np.all(np.isfinite(F))
    assert 0.0 <= res["hv"] <= 1.0
    assert os.environ["WANDB_MODE"] == "disabled"
