"""No compile inside a clock: the warm-up compiles every kernel signature the cost, the World
queries and the planners call, compiles are announced with their duration, and a planner that
finds nothing says so (stderr, result.json ``found: false``, exit status 3)."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.warmup import compile_notice, warm_up

numba = pytest.importorskip("numba")
pytestmark = pytest.mark.skipif(not ue.cost.numba_available(), reason="numba kernels off (UAVPLAN_NO_NUMBA)")
ROOT = Path(__file__).resolve().parents[1]


def test_compile_notice_reports_a_compile_on_one_line_and_a_cached_call_not_at_all():
    @numba.njit  # no cache: it compiles in this process
    def twice(x):
        return 2.0 * x

    out = io.StringIO()
    with compile_notice(out) as log:
        assert twice(1.5) == 3.0
    text = out.getvalue()
    assert text.count("\n") == 1 and text.startswith("compiling numba kernels") and "done, 1 kernel in" in text
    assert log.kernels == ["twice"] and log.seconds > 0
    out = io.StringIO()
    with compile_notice(out) as log:
        twice(2.5)  # compiled already: no event, no line
    assert out.getvalue() == "" and log.kernels == []


def test_nested_notices_report_once_and_a_silent_block_leaves_it_to_the_outer_one():
    @numba.njit
    def thrice(x):
        return 3.0 * x

    out = io.StringIO()
    with compile_notice(out) as outer:
        with compile_notice(None) as inner:
            thrice(1.0)
    assert out.getvalue().count("compiling numba kernels") == 1
    assert outer.kernels == inner.kernels == ["thrice"]


def test_after_warm_up_cost_world_and_planner_calls_compile_nothing():
    from uavplan_env import _assembly, _kernels

    sc = ue.load_scenario("paper-single")
    warm_up(sc)
    world = ue.World(sc, margin=0.5)
    start, goal = sc.starts[0], sc.goals[0]  # read-only arrays of the Scenario
    assert not start.flags.writeable
    cost = ue.PathCost(sc)
    W = np.linspace(start, goal, sc.n_waypoints + 2)[1:-1][None, None]
    with compile_notice(None) as log:
        world.segment_ok(start, goal, 1.0)  # what the OMPL planners call, before and inside the clock
        world.segment_ok(np.array(start), np.array(start), None)
        world.segments_free(np.stack([start, start]), np.stack([goal, goal]), 2.0)
        ue.World(sc).points_free(np.array([start, goal]))
        cost(W)
        cost(np.repeat(W, _kernels.PARALLEL_MIN_PATHS, axis=0))
        cost(W, active=np.ones((1, sc.n_uav), dtype=bool))  # a full mask (the fleet envs' fleet_size)
        cost(W, active=np.ones(sc.n_uav, dtype=bool))
    assert log.kernels == []
    assert len(_kernels.fleet_serial.signatures) == 1  # a mask is the warmed type (was a read-only view)
    assert len(_kernels.world_segments.signatures) == 1  # one signature whatever the inputs' flags
    assert len(_assembly.assemble_numba.signatures) == 1  # the compiled assembly of every call above


def test_plan_cli_says_when_a_planner_finds_nothing(tmp_path, monkeypatch, capsys):
    pytest.importorskip("skimage")
    from test_planners import _plan_args, pillar_world

    from baselines import plan
    from baselines.planners import grid

    monkeypatch.setattr(grid, "plan_one", lambda *a, **k: (None, {"status": "none"}))
    toml = tmp_path / "pillar.toml"
    ue.save_scenario(pillar_world(), toml)
    out = tmp_path / "out"
    args = _plan_args(out, "--scenario", str(toml), "--algorithm", "astar", "--no-pictures")  # default resolution
    assert plan.run(args) == plan.NOT_FOUND == 3
    err = capsys.readouterr().err
    assert "astar found no path for UAV 1" in err and "exit status 3" in err
    r = json.loads((out / "result.json").read_text())
    assert r["found"] is False and r["planner"]["found"] == [False] and not r["feasible"]


@pytest.mark.slow
def test_first_plan_from_an_empty_numba_cache_finds_a_path_like_a_warm_one(tmp_path):
    pytest.importorskip("ompl")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache"), "PYTHONPATH": str(ROOT)}
    env.pop("UAVPLAN_NO_NUMBA", None)
    cmd = [sys.executable, "-m", "baselines.cli", "plan", "--algorithm", "rrtstar", "--time-limit", "2"]
    for run, fresh in (("cold", True), ("warm", False)):
        out = tmp_path / run
        proc = subprocess.run(
            [*cmd, "--no-pictures", "--no-progress", "--out", str(out)], env=env, capture_output=True, text=True
        )
        assert proc.returncode == 0, proc.stderr
        assert ("compiling numba kernels" in proc.stderr) == fresh, proc.stderr
        r = json.loads((out / "result.json").read_text())
        assert r["found"] and r["feasible"], (run, r["reason"])


def test_fill_cache_loads_what_this_session_compiled_and_checks_its_argument():
    """fill_cache's subprocesses compile the kernels warm_up does, with the same signatures: after
    this process's warm_up (the session's cache warm) they only load, so they report no kernel."""
    from uavplan_env.errors import ArgumentError
    from uavplan_env.warmup import fill_cache

    warm_up()
    out = io.StringIO()
    log = fill_cache(processes=2, file=out)
    assert log.kernels == [] and out.getvalue() == ""  # nothing compiled: no line
    with pytest.raises(ArgumentError, match="processes must be 1 or 2, got 3"):
        fill_cache(processes=3)


@pytest.mark.slow
def test_fill_cache_from_an_empty_cache_leaves_warm_up_nothing_to_compile(tmp_path):
    """From an empty NUMBA_CACHE_DIR, fill_cache's two processes compile every kernel warm_up needs
    (one line says so): a fresh process's warm_up then loads them all and compiles none."""
    from uavplan_env.warmup import fill_cache

    cache = tmp_path / "numba-cache"
    before = os.environ.get("NUMBA_CACHE_DIR")
    os.environ["NUMBA_CACHE_DIR"] = str(cache)  # inherited by fill_cache's subprocesses
    try:
        out = io.StringIO()
        log = fill_cache(processes=2, file=out)
    finally:
        if before is None:
            os.environ.pop("NUMBA_CACHE_DIR")
        else:
            os.environ["NUMBA_CACHE_DIR"] = before
    threaded = {"fleet_parallel"} if numba.get_num_threads() > 1 else set()  # compiled when numba has 2+ threads
    assert {"fleet_serial", "assemble_numba", "world_segments", *threaded} <= set(log.kernels)
    assert out.getvalue().startswith("compiling numba kernels") and "(2 processes)" in out.getvalue()
    code = (
        "from uavplan_env.warmup import compile_notice, warm_up\n"
        "with compile_notice(None) as log:\n    warm_up()\nprint(log.kernels)"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"
