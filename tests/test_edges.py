"""Bad input at the edges: one clear error naming the field or argument, never a traceback.

Library side (scenario files, fleets, procedural parameters) and CLI side (``uavplan plan``,
``bench``, ``train``/``evaluate`` argument validation: exit code 2, one line naming the argument).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import uavplan_env as ue

# ---------------------------------------------------------------------- scenario files


def _toml_text() -> str:
    return "[map]\nx = [0, 100]\ny = [0, 100]\nz = [0, 100]\n[[uav]]\nstart = [0, 0, 10]\ngoal = [100, 100, 70]\n"


@pytest.mark.parametrize(
    "raw, what",
    [
        (b"\xff", "not UTF-8"),
        (b'name = "caf\xe9"\n', "not UTF-8"),  # Latin-1, not UTF-8
        (b"\xff\xfe" + _toml_text().encode("utf-16-le"), "UTF-16"),  # UTF-16 LE with its byte-order mark
        (_toml_text().encode("utf-16"), "UTF-16"),  # the codec's own BOM
    ],
)
def test_non_utf8_scenario_file_names_the_file(tmp_path, raw, what):
    path = tmp_path / "bad.toml"
    path.write_bytes(raw)
    with pytest.raises(ue.ScenarioError, match=what) as info:
        ue.load_scenario(path)
    assert str(path) in str(info.value) and "allowed: a UTF-8 TOML file" in str(info.value)


def test_utf8_scenario_file_still_loads(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text('name = "café"\n' + _toml_text(), encoding="utf-8")
    assert ue.load_scenario(path).name == "café"


def test_goal_equal_to_start_is_rejected():
    with pytest.raises(ue.ScenarioError, match=r"goals\[0\] \(TOML uav\[0\]\.goal\).*from its start"):
        ue.Scenario(starts=[[10, 10, 30]], goals=[[10, 10, 30]])
    # 1 % of the [0, 100]^3 diagonal is 1.73: 1.5 away is still too close, 2 away is a trip
    with pytest.raises(ue.ScenarioError, match=r"uav\[0\]\.goal.*1 % of the map diagonal = 1\.73"):
        ue.Scenario(starts=[[10, 10, 30]], goals=[[11.5, 10, 30]])
    assert ue.Scenario(starts=[[10, 10, 30]], goals=[[12, 10, 30]]).n_uav == 1


def test_goal_equal_to_start_names_the_uav_in_a_fleet():
    sc = ue.load_scenario("paper-three")
    goals = np.array(sc.goals)
    goals[2] = sc.starts[2]
    with pytest.raises(ue.ScenarioError, match=r"goals\[2\] \(TOML uav\[2\]\.goal\)"):
        sc.replace(goals=goals)


def test_start_under_the_terrain_says_below():
    sc = ue.load_scenario("paper-single")
    ground = float(ue.Terrain.from_scenario(sc).height(0.0, 0.0))
    with pytest.raises(ue.ScenarioError) as info:
        sc.replace(starts=[[0.0, 0.0, max(ground - 25.0, 0.0)]])
    msg = str(info.value)
    assert "starts[0]" in msg and "uav[0].start" in msg and "is below the terrain (clearance -" in msg
    assert "< min_clearance 3)" in msg and "above the terrain" not in msg.split(";")[0]
    # 1 unit above the ground is above it, but under the 3-unit clearance
    with pytest.raises(ue.ScenarioError, match=r"too close to the terrain \(clearance 1 < min_clearance 3\)"):
        sc.replace(starts=[[0.0, 0.0, ground + 1.0]])


# ---------------------------------------------------------------------- procedural parameters


@pytest.mark.parametrize(
    "kwargs, name, allowed",
    [
        (dict(safe_separation=float("nan")), "safe_separation", "allowed: [0"),
        (dict(safe_separation=-1.0), "safe_separation", "allowed: [0"),
        (dict(n_waypoints=1), "n_waypoints", "allowed: an integer in [2, 200]"),
        (dict(n_waypoints=2.5), "n_waypoints", "allowed: an integer"),
        (dict(n_samples=3), "n_samples", "allowed: an integer in [4, "),
        (dict(max_tries=0), "max_tries", "allowed: an integer >= 1"),
        (dict(safe_separation=1e6), "safe_separation", "allowed: safe_separation <= 132.2 for n_uav = 2"),
    ],
)
def test_random_scenario_bad_parameters_are_named_up_front(kwargs, name, allowed):
    t0 = time.perf_counter()
    with pytest.raises(ValueError) as info:
        ue.random_scenario(0, "hard", 2, **kwargs)
    assert time.perf_counter() - t0 < 1.0  # refused before any draw (was 17 s for 1e6)
    msg = str(info.value)
    assert msg.startswith("random_scenario: ") and name in msg and allowed in msg
    assert "draws" not in msg


@pytest.mark.parametrize(
    "args, name, allowed",
    [
        ((-1,), "seed_or_generator", "an int seed >= 0"),
        ((0, ["hard"]), "difficulty", "easy | medium | hard"),
        ((0, "hard", 10**400), "n_uav", "an integer in [1, 32]"),
        ((0, "hard", 33), "n_uav", "an integer in [1, 32]"),
    ],
)
def test_random_scenario_bad_seed_difficulty_fleet_are_named(args, name, allowed):
    with pytest.raises(ValueError) as info:
        ue.random_scenario(*args)
    msg = str(info.value)
    assert msg.startswith(f"random_scenario: {name}: ") and allowed in msg and len(msg) < 200, msg


def test_max_separation_is_a_necessary_bound():
    from uavplan_env.world.procedural import max_separation

    assert max_separation(1) == float("inf")
    assert ue.random_scenario(0, "hard", 1, safe_separation=1e6).n_uav == 1  # no pair to separate
    # two points at opposite corners of the 10 x 90 x 99 slab are its diagonal apart
    assert max_separation(2) == pytest.approx(np.sqrt(10**2 + 90**2 + 99**2) - 2.0)
    limits = [max_separation(n) for n in range(2, 9)]
    assert all(a >= b for a, b in zip(limits, limits[1:]))  # more UAVs, less room
    # the limit is necessary, not sufficient: a separation well inside it still draws
    sc = ue.random_scenario(3, "easy", 3, safe_separation=20.0)
    assert sc.safe_separation == 20.0


# ---------------------------------------------------------------------- the CLI: one line, exit code 2


def _cli(capsys, *argv):
    """Run ``uavplan ARGV`` in-process -> (exit code, stdout, stderr)."""
    from baselines.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own exit (its message is already on stderr)
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _assert_usage_error(code, out, err, argument, allowed):
    assert code == 2, (code, err)
    assert "Traceback" not in err + out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err  # one line, no usage block
    assert argument in lines[0] and allowed in lines[0], lines[0]
    assert out == ""  # rejected before any work (no calibration table)


@pytest.mark.parametrize(
    "argv, argument, allowed",
    [
        (["--seed", "-1"], "--seed", "integer >= 0"),
        (["--max-evals", "True"], "--max-evals", "integer >= 1"),
        (["--pop-size", "0"], "--pop-size", "integer >= 1"),
        (["--iterations", "2.5"], "--iterations", "integer >= 1"),
        (["--algorithm", "nope"], "--algorithm", "allowed: sdscho"),
        (["--scenario", "nowhere"], "--scenario", "allowed: one of"),
        (["--encoding", "nope"], "--encoding", "allowed: free | corridor"),
        (["--out", "/dev/null"], "--out", "exists and is not a directory"),
        (["--out", "/proc/forbidden"], "--out", "cannot be created"),
        (["--animate", "--fps", "3"], "--fps", "allowed: one of 1, 2, 4, 5, 10"),
        (["--animate", "--gif-seconds", "nan"], "--gif-seconds", "finite number > 0"),
    ],
)
def test_plan_bad_arguments_one_line_exit_2(capsys, tmp_path, argv, argument, allowed):
    if "--out" not in argv:
        argv = [*argv, "--out", str(tmp_path / "o")]
    _assert_usage_error(*_cli(capsys, "plan", "--no-progress", *argv), argument, allowed)
    assert not (tmp_path / "o").exists()


def test_plan_out_naming_an_existing_file(capsys, tmp_path):
    f = tmp_path / "result.txt"
    f.write_text("keep me")
    _assert_usage_error(*_cli(capsys, "plan", "--out", str(f)), "--out", "exists and is not a directory")
    assert f.read_text() == "keep me"


def test_scenario_file_errors_reach_the_cli_as_one_line(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff")
    _assert_usage_error(
        *_cli(capsys, "plan", "--scenario", str(bad), "--out", str(tmp_path / "o")), "--scenario", "UTF-8"
    )


@pytest.mark.parametrize(
    "argv, argument, allowed",
    [
        (["bench", "functions", "--seed", "-1"], "--seed", "integer >= 0"),
        (["bench", "functions", "--runs", "True"], "--runs", "integer >= 1"),
        (["bench", "functions", "--out", "/proc/forbidden"], "--out", "cannot be created"),
        (["bench", "single", "--out", "/dev/null"], "--out", "exists and is not a directory"),
        (["bench", "functions", "--algorithms", "nope", "--out", "{tmp}"], "algorithm", "valid: sdscho"),
        (["train", "--algo", "ppo", "--seed", "-1", "--out", "{tmp}"], "--seed", "integer >= 0"),
        (["train", "--algo", "ppo", "--out", "/dev/null"], "--out", "exists and is not a directory"),
        (["evaluate", "--model", "{tmp}", "--seed", "-2"], "--seed", "integer >= 0"),
    ],
)
def test_other_commands_bad_arguments_one_line_exit_2(capsys, tmp_path, argv, argument, allowed):
    argv = [a.replace("{tmp}", str(tmp_path / "o")) for a in argv]
    _assert_usage_error(*_cli(capsys, *argv), argument, allowed)


def test_late_user_mistakes_are_one_line_too(capsys, tmp_path):
    # a command's own SystemExit("uavplan ...: ...") becomes one stderr line and exit code 2
    code, out, err = _cli(capsys, "evaluate", "--model", str(tmp_path / "nothing"))
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "run.json" in err


def test_uavplan_executable_prints_no_traceback(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "baselines.cli", "plan", "--seed", "-1", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == (
        "uavplan plan: error: argument --seed: must be an integer >= 0, got -1 (see 'uavplan plan --help')"
    )


def test_closed_pipe_ends_quietly(tmp_path):
    # `uavplan plan ... | head -2`: the reader goes away; no BrokenPipeError traceback
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "baselines.cli", "plan", "--algorithm", "straight", "--out", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.readline()
    proc.stdout.close()  # like head after its lines
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipeError" not in err
    assert proc.returncode in (0, 141)  # 0 when everything fitted in the pipe buffer first


def test_every_long_running_command_can_drop_its_progress_bar():
    from baselines.cli import build_parser

    parser = build_parser()
    for argv in (
        ["plan", "--no-progress"],
        ["plan", "--quiet"],
        ["bench", "functions", "--no-progress"],
        ["bench", "single", "--quiet"],
        ["train", "--algo", "ppo", "--out", "x", "--no-progress"],
    ):
        args = parser.parse_args(argv)
        assert getattr(args, "quiet", False) or getattr(args, "no_progress", False), argv


# ---------------------------------------------------------------------- issue 18: every listed CLI traceback is one line
@pytest.mark.parametrize(
    "argv, argument, allowed",
    [
        (["plan", "--out", "{tmp}/" + "n" * 300], "--out", "at most 255 characters per name"),
        (["plan", "--out", "{tmp}" + "/a" * 2100], "--out", "at most 4096 characters"),
        (["plan", "--out", ""], "--out", "an empty path"),
        (["bench", "single", "--out", ""], "--out", "an empty path"),
        (["plan", "--scenario", "/tmp/" + "s/" * 2100], "--scenario", "at most 4096"),
        (
            ["plan", "--scenario", "/tmp/" + "s" * 300 + ".toml"],
            "--scenario",
            "neither a built-in name nor a TOML file",
        ),
        (["plan", "--animate", "--gif-seconds", "100000"], "--gif-seconds", "at most 2000 frames"),
        (["plan", "--gif-seconds", "100000"], "--gif-seconds", "at most 2000 frames"),  # without --animate too
        (["plan", "--fps", "7"], "--fps", "allowed: one of 1, 2, 4, 5, 10"),
        (["plan", "--pop-size", "1000000000"], "--pop-size", "LIMITS['pop_size']"),
        (["plan", "--iterations", "1000000000"], "--iterations", "LIMITS['iterations']"),
        (["bench", "single", "--runs", "1000000000"], "--runs", "LIMITS['runs']"),
        (["bench", "functions", "--pop-size", "1000000000"], "--pop-size", "LIMITS['pop_size']"),
        (["bench", "versus", "--agents", "math:pi"], "--agents", "is a float, not a class or factory"),
        (["bench", "versus", "--agents", "os.path:join"], "--agents", "os.path:join(budget=...) failed"),
        (["train", "--algo", "ppo", "--device", "bogus"], "--device", "must be a torch device"),
        (["evaluate", "--model", "{tmp}", "--device", "bogus"], "--device", "must be a torch device"),
        (["train", "--algo", "ppo", "--hyperparams-file", "{tmp}"], "hyperparameter file", "not a regular file"),
        (
            ["train", "--algo", "ppo", "--hyperparams-file", "{tmp}/missing.yml"],
            "hyperparameter file",
            "No such file or directory",
        ),
    ],
)
def test_issue18_cli_cases_are_one_line_exit_2(capsys, tmp_path, argv, argument, allowed):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if "--out" not in argv and argv[0] in ("plan", "bench", "train"):
        argv += ["--out", str(tmp_path / "o")]
    _assert_usage_error(*_cli(capsys, *argv), argument, allowed)


@pytest.mark.parametrize(
    "override, allowed",
    [
        ("bogus_key=1", "unexpected keyword argument 'bogus_key'"),
        ("n_steps=-1", "n_steps=-1"),
        ("policy_kwargs={net_arch: [-1]}", "policy_kwargs.net_arch: layer width -1 is not an integer >= 1"),
        ("policy_kwargs={net_arch: [1000000, 1000000]}", "has about 1e+12 weights; allowed: lists of integer"),
        ("policy_kwargs={net_arch: [1.0e+6, 1.0e+6]}", "layer width 1000000.0 is not an integer >= 1"),
    ],
)
def test_bad_train_hyperparameters_are_one_line(capsys, tmp_path, override, allowed):
    code, out, err = _cli(
        capsys,
        "train",
        "--algo",
        "ppo",
        "--env",
        "uavplan/UAVPathOneShot-v0",
        "--timesteps",
        "64",
        "--no-progress",
        "--out",
        str(tmp_path / "t"),
        "--hyperparams",
        "n_envs=1",
        override,
    )
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "bad hyperparameters for ppo" in err and allowed in err


def test_ctrl_c_during_start_up_is_one_line_exit_130(capsys, monkeypatch):
    import baselines.cli as cli

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    assert cli.main(["plan"]) == 130
    assert capsys.readouterr().err.strip() == "uavplan: interrupted"


# ---------------------------------------------------------------------- env configs: bounded, one EnvConfigError each
@pytest.mark.parametrize(
    "kwargs, allowed",
    [
        ({"move_scale": 1e308}, "move_scale must be a number in (0, 1000]"),
        ({"terrain_grid": 1001}, "terrain_grid must be an odd int in [1, 101]"),
        ({"terrain_spacing": 1e300}, "terrain_spacing must be a number in [0.001, 1]"),
        ({"terrain_spacing": 1e-300}, "terrain_spacing must be a number in [0.001, 1]"),
        ({"n_threats": 10**9}, "n_threats must be an int in [0, 1000]"),
    ],
)
def test_env_config_caps(kwargs, allowed):
    from uavplan_env.envs.config import EnvConfig, EnvConfigError

    with pytest.raises(EnvConfigError) as info:
        EnvConfig(**kwargs)
    assert allowed in str(info.value)


def test_the_largest_move_scale_keeps_every_valid_action_finite():
    import gymnasium as gym

    env = gym.make("uavplan/UAVPath-v0", move_scale=1000.0)
    env.reset(seed=0)
    for action in (env.action_space.high, env.action_space.low, np.zeros(env.action_space.shape)):
        obs, reward, *_ = env.step(action.astype(np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    env.close()


def test_a_thin_map_cannot_build_a_huge_terrain_raster():
    from uavplan_env.envs.observation import ObservationBuilder

    sc = ue.Scenario(starts=[[0.5, 1, 50]], goals=[[0.5, 9e5, 50]], x_range=(0, 1), y_range=(0, 1e6))
    with pytest.raises(ValueError, match="MAX_RASTER_NODES"):
        ObservationBuilder(sc, ue.PathCost(sc), terrain_grid=5, terrain_spacing=0.06, n_threats=3)


# ---------------------------------------------------------------------- bench results that cannot be double-counted
def _toy():
    import test_bench_engine as toy  # the engine's in-test plug-in (tests/ is on sys.path under pytest)

    return toy


def test_a_second_bench_run_on_a_locked_out_is_refused_at_once(tmp_path, capsys):
    from baselines.bench.runner import run_benchmark
    from baselines.bench.store import RESULTS, Store

    toy, out = _toy(), tmp_path / "o"
    assert run_benchmark(toy.toy_args(out, "--backend", "serial")) == 0
    before = (out / RESULTS).read_bytes()
    capsys.readouterr()
    with Store.lock(out):  # as a concurrent run holds it
        assert run_benchmark(toy.toy_args(out, "--backend", "serial", "--resume")) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "is in use by another `uavplan bench` run" in err
    assert (out / RESULTS).read_bytes() == before


def _resume_sweep(out, go=None):
    """``--resume`` of the toy sweep (24 runs of 0.1 s, 2 workers) into ``out``, in a Python of its own;
    with ``go`` (a path), the process imports everything first, then waits for that file to exist."""
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).parent
    wait = "" if go is None else f"import time;\nwhile not Path({str(go)!r}).exists(): time.sleep(0.01)\n"
    code = (
        f"import sys; sys.path.insert(0, {str(here)!r}); import test_bench_engine as t; from pathlib import Path;"
        "from baselines.bench.runner import run_benchmark\n"
        f"{wait}"
        f"sys.exit(run_benchmark(t.toy_args(Path({str(out)!r}), '--runs', '6', '--delay', '0.1', '--workers', '2', "
        "'--resume')))"
    )
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def test_two_concurrent_resumes_leave_no_duplicate(tmp_path):
    from baselines.bench.store import read_results

    out, go = tmp_path / "o", tmp_path / "go"
    # the second process imports before the first starts, and waits: on a loaded machine its imports
    # took longer than the whole first sweep, which then had ended (and let it go through) by its start
    second = _resume_sweep(out, go=go)
    first = _resume_sweep(out)
    try:
        deadline = time.time() + 60
        while not (out / "results.csv").exists() and time.time() < deadline:
            time.sleep(0.02)
        go.touch()  # the same --resume again, while the first one runs
        second.wait(timeout=120)
        assert second.returncode == 2 and b"is in use by another" in second.stderr.read()
    finally:
        first.wait(timeout=120)
    assert first.returncode == 0
    rows = read_results(out)  # refuses duplicates
    assert len(rows) == len({r["key"] for r in rows}) == 24


def test_resume_reruns_damaged_rows_and_run_files_and_report_refuses_them(tmp_path, capsys):
    from baselines.bench.runner import run_benchmark
    from baselines.bench.spec import BenchError
    from baselines.bench.store import RESULTS, read_results

    toy, out = _toy(), tmp_path / "o"
    assert run_benchmark(toy.toy_args(out, "--backend", "serial")) == 0
    clean = toy.stable_rows(out)
    lines = (out / RESULTS).read_text().splitlines(keepends=True)
    header = lines[0].rstrip("\n").split(",")
    bad = lines[1].split(",")
    bad[header.index("best")] = "garbage"
    dup = lines[3]
    key_of_4 = lines[4].rstrip("\n").split(",")[header.index("key")]
    (out / RESULTS).write_text("".join([lines[0], ",".join(bad), *lines[2:], dup]))
    (out / "runs" / f"{key_of_4}.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(BenchError, match="line 2: best = 'garbage'"):
        read_results(out)
    assert run_benchmark(toy.toy_args(out, "--backend", "serial", "--resume")) == 0
    err = capsys.readouterr().err
    assert "3 stored row(s) dropped" in err and "a duplicate row" in err and "does not load" in err
    rows = read_results(out)
    assert len(rows) == len({r["key"] for r in rows}) == 12
    assert toy.stable_rows(out) == clean  # the re-runs give the same numbers
    (out / RESULTS).write_text((out / RESULTS).read_text() + (out / RESULTS).read_text().splitlines(True)[1])
    from baselines.cli import main  # report on a duplicated row: one line, exit 2

    assert main(["bench", "report", "--out", str(out), "--no-figures"]) == 2
    assert "is already on line 2" in capsys.readouterr().err


# ---------------------------------------------------------------------- non-finite everywhere is a result, not a crash
_ALL_INF = """name = "all-infeasible"
[map]
x = [0, 100]
y = [0, 100]
z = [0, 100]
[threats]
nofly = [[50, 50, 65, 100]]   # covers every edge midpoint: no path inside the box gets round it
[[uav]]
start = [0, 0, 10]
goal = [100, 100, 70]
[penalty]
mode = "strict"               # a violated constraint costs inf: every evaluation is non-finite
"""


def test_plan_and_bench_report_a_world_where_every_evaluation_is_inf(tmp_path, capsys):
    import json
    import warnings

    from baselines.bench.store import read_results

    toml = tmp_path / "inf.toml"
    toml.write_text(_ALL_INF)
    sc = ue.load_scenario(toml)
    prob = ue.PlanningProblem(sc)
    rng = np.random.default_rng(0)
    assert np.all(np.isinf(prob(rng.uniform(prob.lower, prob.upper, (256, prob.dim)))))
    code, out, err = _cli(
        capsys,
        "plan",
        "--scenario",
        str(toml),
        "--iterations",
        "3",
        "--pop-size",
        "6",
        "--out",
        str(tmp_path / "plan"),
        "--no-progress",
    )
    assert code == 0 and "Traceback" not in err, err
    result = json.loads((tmp_path / "plan" / "result.json").read_text())
    assert result["feasible"] is False and result["total_cost"] is None  # inf is written as null
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        code, out, err = _cli(
            capsys,
            "bench",
            "single",
            "--scenarios",
            str(toml),
            "--algorithms",
            "pso,sdscho",
            "--runs",
            "2",
            "--iterations",
            "3",
            "--pop-size",
            "6",
            "--backend",
            "serial",
            "--out",
            str(tmp_path / "bench"),
            "--quiet",
        )
    assert code == 0, err
    rows = read_results(tmp_path / "bench")
    assert len(rows) == 4 and all(r["best"] == "inf" and r["feasible"] == "0" for r in rows)
    assert "| 0% |" in (tmp_path / "bench" / "summary.md").read_text()


# ---------------------------------------------------------------------- issue 29: the edges found from outside
@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize(
    "a, b, resolution",
    [
        ([0, 0, 10], [1e15, 0, 10], 1.0),  # a segment 1e15 long: minutes (numba), petabytes (numpy)
        ([0, 0, 10], [100, 100, 70], 1e-9),  # a normal segment at 1e-9: 1.4e11 samples
    ],
)
def test_world_segment_work_is_bounded(backend, a, b, resolution):
    from uavplan_env.world.queries import MAX_SEGMENT_SAMPLES

    w = ue.World("paper-single", backend=backend)
    for call in (lambda: w.segments_free([a], [b], resolution), lambda: w.segment_ok(a, b, resolution)):
        t0 = time.perf_counter()
        with pytest.raises(ue.ArgumentError, match=rf"resolution: .*at most {MAX_SEGMENT_SAMPLES} per call"):
            call()
        assert time.perf_counter() - t0 < 1.0
    # at the cap's edge the work is done, and both backends agree
    A = np.array([[0.0, 0.0, 99.0]] * 4)
    B = np.array([[100.0, 100.0, 99.0]] * 4)
    res = float(np.linalg.norm(B - A, axis=1).sum()) / (MAX_SEGMENT_SAMPLES - 8)
    assert (
        w.segments_free(A, B, res).reason.tolist()
        == ue.World("paper-single", backend="numpy").segments_free(A[:1], B[:1], 1.0).reason.tolist() * 4
    )


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize(
    "args, error, match",
    [
        (([np.nan, 0, 0], [1, 1, 1]), ue.ArgumentError, "a: contains NaN or inf"),
        (([0, 0, 10], [1, 1, np.inf]), ue.ArgumentError, "b: contains NaN or inf"),
        (([0, 0, 10], [1, 1, 11], 0.0), ue.ArgumentError, "resolution: got 0.0; allowed: a finite number > 0"),
        (([0, 0, 10], [1, 1, 11], -1.0), ue.ArgumentError, "resolution: got -1.0"),
        (([0, 0, 10], [1, 1, 11], np.nan), ue.ArgumentError, "resolution: got nan"),
        (([0, 0, 10], [1, 1, 11], "1"), ue.ArgumentTypeError, "resolution: got '1'"),
        (([0, 0, 10], [[1, 1, 11], [2, 2, 12]]), ue.ArgumentError, r"a, b: expected one point \(3,\) each"),
        (("abc", [1, 1, 11]), ue.ArgumentTypeError, r"a: got 'abc' \(str\)"),
    ],
)
def test_segment_ok_runs_the_argument_checks(backend, args, error, match):
    w = ue.World("paper-single", backend=backend)
    with pytest.raises(error, match=match):
        w.segment_ok(*args)  # was False (NaN, resolution <= 0) without a word
    assert w.segment_ok([0, 0, 99], [1, 1, 99], 0.5) is True


def test_clearance_far_outside_the_map_is_finite_and_negative():
    w = ue.World("paper-single")
    far = np.array([[1e200, 0, 0], [-1.7e308, 1.7e308, 1e308], [0, 0, 1e160]])
    c = w.clearance(far)  # was NaN: the terrain formula's cos(g * r) of r = inf
    assert np.all(np.isfinite(c)) and np.all(c < 0)
    np.testing.assert_allclose(c, [-1e200, -1.7e308, -1e160], rtol=1e-12)  # the box's distance
    assert not w.points_free(far).free.any()


_SPEEDS = """[map]
x = [0, 100]
y = [0, 100]
z = [0, 100]
[[uav]]
start = [0, 0, 10]
goal = [100, 100, 70]
speed = {fast}
[[uav]]
start = [0, 100, 20]
goal = [100, 0, 40]
speed = {slow}
"""


def test_uav_speeds_are_bounded_so_both_backends_agree(tmp_path):
    from uavplan_env.scenario.fields import MAX_SPEED, MIN_SPEED

    path = tmp_path / "speeds.toml"
    path.write_text(_SPEEDS.format(fast="1e9", slow="5e-324"))
    with pytest.raises(ue.ScenarioError, match=r"uav\[0\]\.speed\): out of range, got 1000000000.0; allowed: \(1e-06"):
        ue.load_scenario(path)  # loaded, then numba divided by zero while numpy said "feasible"
    path.write_text(_SPEEDS.format(fast="1", slow="5e-324"))
    with pytest.raises(ue.ScenarioError, match=r"uav\[1\]\.speed\): out of range, got 5e-324"):
        ue.load_scenario(path)
    path.write_text(_SPEEDS.format(fast=MAX_SPEED, slow=MIN_SPEED * 1.000001))  # the extreme ratio allowed
    sc = ue.load_scenario(path)
    prob = ue.PlanningProblem(sc)
    rng = np.random.default_rng(0)
    X = np.vstack([prob.encode(prob.straight_line()), rng.uniform(prob.lower, prob.upper, (16, prob.dim))])
    W = prob.decode(X)
    ref = ue.PathCost(sc, backend="numpy")(W)
    fast = ue.PathCost(sc, backend="numba")(W)
    assert np.all(np.isfinite(ref.total)) and np.all(np.isfinite(fast.total))
    np.testing.assert_allclose(fast.total, ref.total, rtol=1e-9)
    assert fast.feasible.tolist() == ref.feasible.tolist()


@pytest.mark.parametrize("radius", [1e308, 1e11, float("inf"), 10**400])
def test_teammate_radius_is_bounded(radius):
    from uavplan_env import multi_uav_v0
    from uavplan_env.envs.config import MAX_TEAMMATE_RADIUS

    with pytest.raises(ue.EnvConfigError, match=r"teammate_radius .*\(0, 1e\+10\] .*MAX_TEAMMATE_RADIUS"):
        multi_uav_v0.parallel_env(teammate_radius=radius)  # 1e308 raised OverflowError (radius ** 2)
    env = multi_uav_v0.parallel_env(teammate_radius=MAX_TEAMMATE_RADIUS)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step({a: np.zeros(3, dtype=np.float32) for a in env.agents})
    assert all(np.all(np.isfinite(o)) for o in obs.values())


@pytest.mark.parametrize("n", [10**7, 2**63, 65_537])
def test_fleet_vector_env_copies_are_capped(n):
    from uavplan_env.envs.fleet_vector import MAX_NUM_ENVS, FleetVectorEnv

    with pytest.raises(ue.EnvConfigError, match=rf"num_envs must be an int in \[1, {MAX_NUM_ENVS}\] \(MAX_NUM_ENVS\)"):
        FleetVectorEnv(num_envs=n)  # 10**7: MemoryError; 2**63: numpy's text


@pytest.mark.parametrize(
    "bad, error",
    [
        (lambda a: a.astype(np.complex128) + 1j, ue.ArgumentTypeError),
        (lambda a: a.astype(np.complex128), ue.ArgumentTypeError),  # zero imaginary parts: still complex
        (lambda a: a.astype(bool), ue.ArgumentTypeError),
        (lambda a: a.astype(str), ue.ArgumentTypeError),
        (lambda a: a.tolist()[:-1], ue.ArgumentError),
    ],
)
def test_fleet_vector_env_refuses_complex_and_other_non_real_actions(bad, error):
    from uavplan_env.envs.fleet_vector import FleetVectorEnv

    vec = FleetVectorEnv(2)
    vec.reset(seed=0)
    a = np.zeros((2, vec.n_uav, 3))
    with pytest.raises(error, match="actions"):
        vec.step(bad(a))  # complex was taken (its imaginary part dropped with a ComplexWarning)
    with pytest.raises(error, match="actions"):
        vec.step_arrays(bad(a))
    with pytest.raises(error, match=r"actions\['uav_0'\]"):
        vec.step({agent: bad(a[:, i]) for i, agent in enumerate(vec.possible_agents)})
    vec.step(a)  # the env is untouched by the refused calls


@pytest.mark.parametrize(
    "argv, argument, allowed",
    [
        (["bench", "single", "--algorithms", ""], "--algorithms is empty", "allowed: a comma list"),
        (["bench", "single", "--algorithms", " , "], "--algorithms is empty", "allowed: a comma list"),
        (["train", "--algo", "ppo", "--hyperparams", "n_steps=[1"], "--hyperparams", "n_steps: the value '[1'"),
        (
            ["train", "--algo", "ppo", "--hyperparams", "n_steps=!!python/object/apply:os.system ['true']"],
            "--hyperparams",
            "is not plain YAML",
        ),
        (["train", "--algo", "ppo", "--env-kwargs", "scenario=: :"], "--env-kwargs", "scenario: the value"),
        (
            ["train", "--algo", "ppo", "--env-kwargs", "scenario=!!python/name:os.system"],
            "--env-kwargs",
            "is not plain YAML",
        ),
        (
            ["bench", "versus", "--agents", "ppo", "--hyperparams", "n_steps=!!python/object:os.system"],
            "--hyperparams",
            "is not plain YAML",
        ),
        (
            ["bench", "versus", "--agents", "sdscho,ppo", "--hyperparams", "ppo.bogus=1"],
            "--hyperparams: ppo has no hyperparameter 'bogus'",
            "allowed: batch_size",
        ),
        (
            ["bench", "versus", "--agents", "ppo,sac", "--hyperparams", "n_epochs=2"],  # unscoped: every RL agent
            "--hyperparams: sac has no hyperparameter 'n_epochs'",
            "allowed:",
        ),
        (
            ["plan", "--algorithm", "astar", "--resolution", "0.05"],
            "argument --resolution",
            "into 8.01e+09 nodes; allowed: at most 4000000 nodes (MAX_GRID_NODES), a resolution >= 0.63",
        ),
        (
            ["bench", "single", "--algorithms", "astar", "--resolution", "0.05"],
            "--resolution (paper-single)",
            "(MAX_GRID_NODES)",
        ),
        (["plan", "--algorithm", "astar", "--time-limit", "1000000"], "--time-limit", "LIMITS['time_limit']"),
        (["bench", "single", "--algorithms", "astar", "--time-limit", "1000000"], "--time-limit", "(0, 3600]"),
        (["bench", "bbob", "--budget-multiplier", "1e18"], "--budget-multiplier", "integer >= 1"),
        (
            ["bench", "bbob", "--budget-multiplier", str(10**18)],
            "--budget-multiplier",
            "(the limit LIMITS['budget_multiplier'])",
        ),
        (["bench", "bbob", "--dims", "7"], "--dims: 7 not in the COCO archive's bbob suite", "pass --no-coco"),
        (["bench", "bbob", "--dims", "5,41"], "--dims: 41 not in", "allowed with the archive: 2, 3, 5, 10, 20, 40"),
        (
            ["train", "--algo", "ppo", "--env", "uavplan/MultiUAVPath-v0", "--env-kwargs", "fleet_size=[1, 3]"],
            "fleet_size: got [1, 3]; SB3 trains a fleet through SuperSuit",
            "train a varying fleet with --algo mappo or ippo",
        ),
    ],
)
def test_issue29_cli_cases_are_one_line_exit_2(capsys, tmp_path, monkeypatch, argv, argument, allowed):
    monkeypatch.chdir(tmp_path)  # nothing may be left in the current directory (cocoex wrote ./exdata)
    argv = [*argv, "--out", str(tmp_path / "o")] if argv[0] in ("plan", "bench", "train") else argv
    t0 = time.perf_counter()
    code, out, err = _cli(capsys, *argv)
    assert code == 2 and "Traceback" not in err + out, (code, err[-2000:])
    lines = err.strip().splitlines()
    assert len(lines) == 1 and argument in lines[0] and allowed in lines[0], err
    assert time.perf_counter() - t0 < 30  # refused up front, before any run
    assert not (tmp_path / "o" / "results.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "o") == []  # no ./exdata


@pytest.mark.parametrize("kind", ["invalid-utf8", "directory", "torn", "short-row"])
def test_a_broken_results_csv_is_one_error_for_report_and_repaired_or_refused_by_resume(tmp_path, capsys, kind):
    from baselines.bench.runner import run_benchmark
    from baselines.bench.store import RESULTS, read_results
    from baselines.cli import main

    toy, out = _toy(), tmp_path / "o"
    assert run_benchmark(toy.toy_args(out, "--backend", "serial")) == 0
    clean = toy.stable_rows(out)
    path = out / RESULTS
    lines = path.read_bytes().splitlines(keepends=True)
    if kind == "invalid-utf8":
        path.write_bytes(lines[0] + b"\xff\xfe" + b"".join(lines[1:]))
        expect = "is not UTF-8 text (byte"
    elif kind == "directory":
        path.unlink()
        path.mkdir()
        expect = "is not a regular file"
    elif kind == "torn":  # the last row cut mid-line, as a killed writer leaves it
        path.write_bytes(b"".join(lines[:-1]) + lines[-1][:25])
        expect = f"line {len(lines)}: the last line is cut short (torn: 25 characters without a newline)"
    else:  # a cut row followed by a newline (a later append): fewer fields than the header
        path.write_bytes(b"".join(lines[:-1]) + lines[-1][:25] + b"\n")  # 5 of 11 fields
        expect = f"line {len(lines)}: 5 fields, the header has 11"
    capsys.readouterr()
    assert main(["bench", "report", "--out", str(out), "--no-figures"]) == 2  # was accepted (11 of 12 rows)
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expect in err and "Traceback" not in err, err
    with pytest.raises(ue_bench_error(), match="line|UTF-8|regular file"):
        read_results(out)
    code = run_benchmark(toy.toy_args(out, "--backend", "serial", "--resume"))
    err = capsys.readouterr().err
    if kind in ("invalid-utf8", "directory"):  # not a file this command wrote: refused, left as it is
        assert code == 2 and len(err.strip().splitlines()) == 1 and expect in err
    else:  # dropped with a note, the run done again, the file whole
        assert code == 0 and "1 stored row(s) dropped" in err and expect in err
        assert toy.stable_rows(out) == clean
        assert path.read_bytes().endswith(b"\n") and len(read_results(out)) == 12


def ue_bench_error():
    from baselines.bench.spec import BenchError

    return BenchError


def test_a_killed_pool_worker_is_one_line_and_keeps_the_runs_so_far(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    from baselines.bench.store import read_results

    here, out = Path(__file__).parent, tmp_path / "o"
    code = (
        f"import sys; sys.path.insert(0, {str(here)!r}); import test_bench_engine as t; from pathlib import Path;"
        "from baselines.bench.runner import run_benchmark;"
        f"sys.exit(run_benchmark(t.toy_args(Path({str(out)!r}), '--runs', '6', '--delay', '0.3', '--workers', '2')))"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            if (out / "results.csv").exists() and len((out / "results.csv").read_bytes().splitlines()) >= 3:
                break
            time.sleep(0.05)
        workers = _spawned_children(proc.pid)
        assert workers, "no pool worker found"
        os.kill(workers[0], signal.SIGKILL)  # as the out-of-memory killer would
        err = proc.communicate(timeout=120)[1].decode()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1 and "Traceback" not in err, err[-3000:]
    assert len(err.strip().splitlines()) == 1 and "a worker process died" in err and "--resume" in err, err
    rows = read_results(out)  # the runs finished before the kill are kept, whole
    assert 2 <= len(rows) < 24


def _spawned_children(pid: int) -> list[int]:
    """The multiprocessing ``spawn`` workers among the children of process ``pid`` (from /proc)."""
    from pathlib import Path

    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmd = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and b"spawn_main" in cmd:
            out.append(int(stat.parent.name))
    return out


def test_a_grid_file_that_is_not_npy_is_named_without_echoing_its_bytes(tmp_path):
    secret = b"SECRET-CONTENT-0123456789"
    cases = {
        "text.npy": (secret, "is not a .npy file (no NumPy magic string at its start)"),
        "header.npy": (b"\x93NUMPY\x01\x00\x10\x00{" + secret + b"}", "has a damaged .npy header (format version 1.0)"),
    }
    for name, (data, expect) in cases.items():
        (tmp_path / name).write_bytes(data)
        toml = tmp_path / f"{name}.toml"
        toml.write_text(_toml_text() + f'[terrain]\ngrid = "{tmp_path / name}"\ngrid_extent = [0, 100, 0, 100]\n')
        with pytest.raises(ue.ScenarioError) as info:
            ue.load_scenario(toml)
        msg = str(info.value)
        assert expect in msg and "SECRET" not in msg and "NUMPY" not in msg, msg


def _model_folder(tmp_path, run: dict):
    import json
    import zipfile

    folder = tmp_path / "model"
    folder.mkdir()
    (folder / "run.json").write_text(json.dumps(run))
    with zipfile.ZipFile(folder / "model.zip", "w") as z:
        z.writestr("data", "{}")
    return folder


@pytest.mark.parametrize("env_id", ["mod:uavplan/UAVPath-v0", "this:uavplan/UAVPath-v0", "os:uavplan/UAVPath-v0"])
def test_a_model_folder_cannot_make_evaluate_import_a_module(tmp_path, capsys, monkeypatch, env_id):
    folder = _model_folder(tmp_path, {"algo": "ppo", "env_id": env_id})
    marker = tmp_path / "ran"
    (folder / "mod.py").write_text(f"open({str(marker)!r}, 'w').write('ran')\n")
    monkeypatch.chdir(folder)  # run from inside the folder: its mod.py would be importable
    monkeypatch.syspath_prepend(str(folder))
    code, out, err = _cli(capsys, "evaluate", "--model", str(folder), "--episodes", "1")
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f"env_id {env_id!r} is not a uavplan env id" in err and "--trust-model" in err
    assert not marker.exists()


def test_model_folder_env_ids_of_our_own_are_accepted():
    from baselines.errors import ModelTrustError
    from baselines.rl.safeload import check_env_id

    for env_id in ("uavplan/UAVPath-v0", "uavplan_env:uavplan/UAVPathOneShot-v0", "uavplan/MultiUAVPath-v0"):
        check_env_id(env_id, "run.json", trust=False)
    with pytest.raises(ModelTrustError):
        check_env_id("uavplan_env:mod:x", "run.json", trust=False)
    check_env_id("mod:uavplan/UAVPath-v0", "run.json", trust=True)  # the user trusts the folder


@pytest.mark.parametrize(
    "net_arch, expect", [([1e6, 1e6], "layer width 1000000.0 is not an integer"), ([10**6, 10**6], "1e+12 weights")]
)
def test_a_model_folder_net_arch_is_bounded(tmp_path, capsys, net_arch, expect):
    run = {
        "algo": "ppo",
        "env_id": "uavplan/UAVPathOneShot-v0",
        "hyperparams": {"policy_kwargs": {"net_arch": net_arch}},
    }
    folder = _model_folder(tmp_path, run)
    rss0 = resource_maxrss()
    code, out, err = _cli(capsys, "evaluate", "--model", str(folder), "--episodes", "1")
    assert code == 2 and len(err.strip().splitlines()) == 1 and expect in err and "MAX_POLICY_WEIGHTS" in err, err
    assert resource_maxrss() - rss0 < 1 << 30  # no 4 TB allocation attempted


def resource_maxrss() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
