"""`uavplan plan`: argument parsing, the straight path, and a tiny SDSCHO run when available."""

from __future__ import annotations

import argparse
import json
import re

import numpy as np
import pytest

import uavplan_env as ue
from baselines import plan


def _args(tmp_path, *extra):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    plan.add_parser(sub)
    return parser.parse_args(["plan", "--out", str(tmp_path), "--no-progress", *extra])


def test_parser_defaults(tmp_path):
    args = _args(tmp_path)
    assert args.func is plan.run
    # --scenario None: paper-single, or with --init-from the earlier result's scenario (resolved in run)
    assert (args.scenario, args.algorithm, args.seed, args.pop_size, args.iterations, args.init_from) == (
        None,
        "sdscho",
        0,
        30,
        300,
        None,
    )


def test_straight_writes_result_and_pictures(tmp_path, capsys):
    assert plan.run(_args(tmp_path, "--algorithm", "straight")) == 0
    out = capsys.readouterr().out
    assert "calibration" in out and "detour" in out and "infeasible: terrain+no-fly" in out
    res = json.loads((tmp_path / "result.json").read_text())
    for key in (
        "total_cost",
        "path",
        "height",
        "curve",
        "threat",
        "collision",
        "feasible",
        "reason",
        "waypoints",
        "algorithm",
        "seed",
        "pop_size",
        "iterations",
        "evaluations",
        "seconds",
        "scenario",
        "history",
    ):
        assert key in res, key
    sc = ue.load_scenario("paper-single")
    W = np.array(res["waypoints"])
    assert W.shape == (1, 10, 3)
    # the JSON reports exactly what the cost model says about those waypoints
    again = ue.PathCost(sc)(W)
    assert res["total_cost"] == pytest.approx(float(again.total[0]))
    assert res["path"] == pytest.approx(153.62, abs=0.01)
    assert res["feasible"] is False and res["reason"] == "terrain+no-fly"
    for png in ("path.png", "top.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"
    # calibration rows: the hand-made detours are feasible and in the paper's range
    detours = [r for r in res["calibration"] if r["name"] != "straight"]
    assert detours and all(r["feasible"] and 150 <= r["total"] <= 250 for r in detours)


def test_three_uav_scenario_from_toml(tmp_path, capsys):
    toml = ue.save_scenario(ue.load_scenario("paper-three"), tmp_path / "three.toml")
    assert plan.run(_args(tmp_path / "o", "--algorithm", "straight", "--scenario", str(toml), "--no-pictures")) == 0
    res = json.loads((tmp_path / "o" / "result.json").read_text())
    assert len(res["per_uav"]) == 3
    assert sum(u["total"] for u in res["per_uav"]) == pytest.approx(res["total_cost"])
    assert "per UAV" in capsys.readouterr().out


def test_bad_arguments(tmp_path):
    # plan.run checks before any work; each mistake is one SystemExit line naming the argument
    with pytest.raises(SystemExit, match="argument --algorithm: 'nope' is unknown"):
        plan.run(_args(tmp_path / "a", "--algorithm", "nope"))
    with pytest.raises(SystemExit, match="argument --scenario: .*neither a built-in name"):
        plan.run(_args(tmp_path / "s", "--scenario", "nowhere"))
    assert not (tmp_path / "a").exists() and not (tmp_path / "s").exists()  # nothing was written
    # argparse types refuse bad integers while parsing (exit status 2)
    for flag in ("--pop-size", "--iterations", "--max-evals"):
        with pytest.raises(SystemExit) as info:
            _args(tmp_path, flag, "0")
        assert info.value.code == 2


def test_max_evals_budget_is_exact_and_recorded(tmp_path):
    pytest.importorskip("optimizers.pso")
    args = _args(
        tmp_path, "--algorithm", "pso", "--pop-size", "10", "--iterations", "50", "--max-evals", "73", "--no-pictures"
    )
    assert plan.run(args) == 0
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["evaluations"] == 73
    assert res["budget"] == {"pop_size": 10, "iterations": 50, "max_evals": 73, "evaluations_used": 73}


def test_sdscho_tiny_budget(tmp_path):
    pytest.importorskip("optimizers.sdscho")
    args = _args(
        tmp_path, "--algorithm", "sdscho", "--pop-size", "8", "--iterations", "5", "--seed", "1", "--no-pictures"
    )
    assert plan.run(args) == 0
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["algorithm"] == "sdscho" and res["iterations"] == 5
    assert res["evaluations"] >= 8 * 5
    assert len(res["history"]) == 5 and all(np.diff(res["history"]) <= 0)
    W = np.array(res["waypoints"])
    assert res["total_cost"] == pytest.approx(float(ue.PathCost("paper-single")(W).total[0]))
    assert res["total_cost"] == pytest.approx(res["history"][-1])


def test_strict_mode_writes_valid_json(tmp_path):
    sc = ue.load_scenario("paper-single").replace(penalty_mode="strict")
    toml = ue.save_scenario(sc, tmp_path / "strict.toml")
    assert plan.run(_args(tmp_path / "o", "--algorithm", "straight", "--scenario", str(toml), "--no-pictures")) == 0
    text = (tmp_path / "o" / "result.json").read_text()
    assert "Infinity" not in text
    res = json.loads(text)
    assert res["total_cost"] is None and res["feasible"] is False


def test_piped_output_is_short_for_a_300_iteration_run(tmp_path):
    # `uavplan plan ... | cat`: stdout and stderr are pipes, so the bar prints a few plain lines
    import subprocess
    import sys

    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "baselines.cli",
            "plan",
            "--algorithm",
            "pso",
            "--pop-size",
            "10",
            "--iterations",
            "300",
            "--seed",
            "0",
            "--out",
            str(tmp_path),
            "--no-pictures",  # the lines are what is tested; the pictures are other tests'
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout
    lines = proc.stdout.splitlines()  # splits on "\r" too: a redrawn bar would count per redraw
    assert len(lines) < 30, proc.stdout
    assert "\r" not in proc.stdout
    progress = [ln for ln in lines if ln.startswith("pso on paper-single:")]
    # the bar counts evaluations (10 per iteration): 3,000 in all, a line at each quarter
    assert [ln.split(":")[1].split()[0] for ln in progress] == ["750/3000", "1500/3000", "2250/3000", "3000/3000"]
    assert json.loads((tmp_path / "result.json").read_text())["iterations"] == 300


def test_quiet_prints_nothing(tmp_path, capsys):
    assert plan.run(_args(tmp_path, "--algorithm", "straight", "--quiet")) == 0
    out, err = capsys.readouterr()
    assert out == "" and err == ""
    assert (tmp_path / "result.json").exists()


def test_progress_bar_follows_the_terminal(monkeypatch):
    import io

    from tqdm import tqdm

    from baselines.progress import LineProgress, progress_bar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    live = progress_bar(10, "x", file=Terminal())
    assert isinstance(live, tqdm) and not live.disable
    live.close()
    off = progress_bar(10, "x", enabled=False, file=Terminal())
    assert isinstance(off, tqdm) and off.disable
    off.close()
    log = io.StringIO()
    lines = progress_bar(10, "run", unit="step", file=log)
    assert isinstance(lines, LineProgress)
    for _ in range(7):
        lines.update(1)
    lines.set_postfix(best=1.5)
    lines.close()  # stopped at 7 of 10: the last state once more
    text = log.getvalue().splitlines()
    assert [t.split(",")[0] for t in text] == ["run: 3/10 step (30%)", "run: 5/10 step (50%)", "run: 7/10 step (70%)"]
    assert text[-1].endswith("best 1.5")


def test_animate_and_html_outputs(tmp_path, capsys):
    pytest.importorskip("plotly")
    from PIL import Image

    assert (
        plan.run(
            _args(
                tmp_path,
                "--algorithm",
                "straight",
                "--scenario",
                "paper-three",
                "--animate",
                "--fps",
                "5",
                "--gif-seconds",
                "1",
                "--html",
            )
        )
        == 0
    )
    out = capsys.readouterr().out
    with Image.open(tmp_path / "fleet.gif") as gif:
        assert gif.n_frames == 5 * 1 + 1  # ceil(T * fps / (T / 1 s)) + 1
    assert "fleet.gif: 6 frames at 5 fps" in out
    html = (tmp_path / "plan.html").read_text()
    assert 'class="plotly-graph-div"' in html and re.search(r"straight: [0-9.]+ \([^)]*\): UAV 3", html)


def test_make_figures_writes_every_picture_with_make_demo_settings(tmp_path):
    import importlib.util
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    spec = importlib.util.spec_from_file_location("make_figures", root / "scripts" / "make_figures.py")
    mf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mf)
    demo = re.search(r"^demo:.*\n\t(.*)$", (root / "Makefile").read_text(), re.M).group(1)
    assert "uavplan plan " + " ".join(mf.DEMO) + " " in demo  # the README's pictures are make demo's
    assert demo.rstrip().endswith("--animate")  # make demo writes fleet.gif too
    assert mf.main(["--out", str(tmp_path), "--iterations", "2"]) == 0
    for name in (
        "demo-3d.png",
        "demo-top.png",
        "fleet-3d.png",
        "fleet-top.png",
        "convergence-paper-single.png",
        "box-paper-single.png",
    ):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert (tmp_path / "fleet.gif").read_bytes()[:6] == b"GIF89a"


def test_line_progress_resumed_prints_only_the_quarters_left():
    import io

    from baselines.progress import progress_bar

    log = io.StringIO()
    bar = progress_bar(8, "bench x", unit="run", file=log, initial=5)  # 5 of 8 runs already on disk
    assert bar.n == 5
    for _ in range(3):
        bar.update(1)
    bar.close()
    assert [t.split(",")[0] for t in log.getvalue().splitlines()] == [
        "bench x: 6/8 run (75%)",
        "bench x: 8/8 run (100%)",
    ]


def test_the_progress_lines_count_evaluations_and_end_at_the_spent_budget(tmp_path, capsys):
    """Off a terminal the bar prints a line at each quarter; it counts cost evaluations (SDSCHO
    spends 3 N per iteration after the first) and its last line is the run's own count, the one
    result.json reports (the postfix used to lag one iteration behind: "nfev 8970" of 9,000)."""
    import json
    import re

    args = _args(tmp_path, "--algorithm", "sdscho", "--pop-size", "4", "--iterations", "5", "--no-pictures")
    args.no_progress = False
    assert plan.planned_evaluations(args) == 4 + 4 * 3 * 4
    assert plan.run(args) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("sdscho on paper-single:")]
    spent = json.loads((tmp_path / "result.json").read_text())["evaluations"]
    assert spent == 52 and lines and re.match(r"sdscho on paper-single: 52/52 evals \(100%\), .* it 5$", lines[-1])
    args.max_evals, args.algorithm = 30, "pso"
    assert plan.planned_evaluations(args) == 20  # 5 iterations of 4 end it before --max-evals
    args.algorithm = "cmaes"
    assert plan.planned_evaluations(args) == 30  # no fixed schedule: the budget
    args.max_evals = None
    assert plan.planned_evaluations(args) is None  # counts iterations


def test_the_progress_bar_opens_after_every_kernel_is_compiled(tmp_path, monkeypatch):
    """The bar's clock starts after the warm-up (the cost kernels and a few iterations of the
    optimizer's own code): a first run's compile inside it read "25 % at 5.6 s, 100 % at 6.0 s" for PSO."""
    from baselines import progress

    events: list[str] = []
    warm, bar = plan._warm_up, progress.progress_bar
    monkeypatch.setattr(plan, "_warm_up", lambda *a, **k: (events.append("warm-up"), warm(*a, **k))[1])
    monkeypatch.setattr(progress, "progress_bar", lambda *a, **k: (events.append("bar"), bar(*a, **k))[1])
    assert plan.run(_args(tmp_path, "--algorithm", "pso", "--pop-size", "4", "--iterations", "3", "--no-pictures")) == 0
    assert events[:2] == ["warm-up", "bar"]
