"""Every ``uavplan ... --help`` reads as plain text: no reST markup from docstrings, no
"(default: None)" after a described default, and a description for every command."""

from __future__ import annotations

import pytest

from baselines.cli import main

COMMANDS = [
    [],
    ["plan"],
    ["train"],
    ["evaluate"],
    ["bench"],
    ["bench", "functions"],
    ["bench", "single"],
    ["bench", "multi"],
    ["bench", "ablation"],
    ["bench", "versus"],
    ["bench", "bbob"],
    ["bench", "report"],
    ["export"],
    ["fly"],
]


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: " ".join(c) or "uavplan")
def test_help_is_plain_text(cmd: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main([*cmd, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "``" not in text and ":class:" not in text and ":func:" not in text
    assert "(default: None)" not in text and "(default: False)" not in text
    description = text.split("\n\n")[1]  # usage block, then the description
    assert description.strip() and not description.lstrip().startswith(("options:", "positional"))


def test_versus_help_states_its_own_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["bench", "versus", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default 3)" in text and "matched to --budget" in text and "(default 500)" not in text


def _help(cmd: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit):
        main([*cmd, "--help"])
    return " ".join(capsys.readouterr().out.split())  # argparse's line wrapping undone


def test_plan_help_lists_the_planners_beside_the_optimizers(capsys: pytest.CaptureFixture[str]) -> None:
    import optimizers
    from baselines.planners import PLANNERS

    assert "one optimizer or classical planner" in _help([], capsys)
    text = _help(["plan"], capsys)
    algorithm = text.split("--algorithm ALGORITHM ", 2)[-1].split(" --seed")[0]
    for name in [*optimizers.available(), *PLANNERS, "pycma", "ngopt", "straight"]:
        assert name in algorithm, name


def test_plan_help_says_how_astar_is_budgeted(capsys: pytest.CaptureFixture[str]) -> None:
    text = _help(["plan"], capsys)
    assert "astar has no time limit" in text.split("--time-limit TIME_LIMIT ", 2)[-1]


def test_astar_reports_its_grid_budget_not_a_time_limit() -> None:
    from argparse import Namespace

    from baselines.plan import planner_budget

    line = planner_budget(Namespace(algorithm="astar", resolution=5.0, time_limit=3.0))
    assert "s each" not in line and "no time limit" in line and "resolution 5" in line
    assert planner_budget(Namespace(algorithm="rrtstar", resolution=5.0, time_limit=3.0)) == "3 s each"


def test_compile_notices_go_to_the_stderr_of_the_call(capsys: pytest.CaptureFixture[str]) -> None:
    """The default stream of ``compile_notice`` is the stderr current at the call, not the one at
    import (pytest's capture of an earlier test, closed by now)."""
    import io
    import sys

    from uavplan_env import warmup

    if not warmup.numba_available():
        pytest.skip("numba disabled")
    import numba

    @numba.njit
    def fresh(x):
        return x + 1

    swapped = io.StringIO()
    old, sys.stderr = sys.stderr, swapped
    try:
        with warmup.compile_notice():
            fresh(1)
    finally:
        sys.stderr = old
    assert "compiling numba kernels" in swapped.getvalue()
