"""The fleet study's command line: a report over an RL run that never flew a feasible episode, and
one clear argparse line for a --steps below one training batch (both were tracebacks)."""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

import pytest
from fleet_study import MIN_STEPS, main

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "rl-fleet-batched"


def test_report_draws_an_rl_run_that_never_flew_a_feasible_episode(tmp_path: Path) -> None:
    out = tmp_path / "study"
    shutil.copytree(DATA / "runs" / "ippo-s0", out / "runs" / "ippo-s0")
    with gzip.open(out / "runs" / "ippo-s0" / "episodes.csv.gz", "wt", encoding="utf-8") as fh:
        fh.write("env_steps,fleet_cost\n100,30000.5\n200,25000.0\n300,20001.0\n")  # every episode infeasible
    assert main(["report", "--out", str(out)]) == 0
    summary = (out / "summary.md").read_text()
    assert "| ippo | 1 |" in summary and (out / "learning_curves.png").is_file()


@pytest.mark.parametrize("steps", ["300", str(MIN_STEPS - 1), "ten"])
def test_too_few_steps_is_one_line(steps: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["train", "--steps", steps, "--out", "unused"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--steps" in err and "Traceback" not in err
