"""One ``uavplan plan`` command as its own process, exactly as a user types it (so a planner's OMPL seed
is honoured as in the CLI): the helper of ``scripts/plan_seeds.py`` and ``scripts/best_known.py``."""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_plan(
    scenario: str, algorithm: str, seed: int, extra: list[str], out: Path
) -> tuple[str, subprocess.CompletedProcess, dict | None]:
    """Run ``uavplan plan --scenario SCENARIO --algorithm ALGORITHM --seed SEED EXTRA...`` (no pictures,
    quiet, writing to ``out``) with this tree's packages -> (the command as a user types it, without
    ``--out`` and the quiet flags; the finished process; its result.json, or None when it wrote none)."""
    argv = ["plan", "--scenario", scenario, "--algorithm", algorithm, "--seed", str(seed), *extra]
    command = "uavplan " + " ".join(shlex.quote(a) for a in argv)
    proc = subprocess.run(
        [sys.executable, "-m", "baselines.cli", *argv, "--no-pictures", "--quiet", "--out", str(out)],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
    )
    path = out / "result.json"
    return command, proc, json.loads(path.read_text()) if path.exists() else None
