"""Flying missions with RotorPy (issue 25): a clean flight tracks its reference, a flight into a
radar or into a teammate is caught with its time and reason, and without the extra one clear error."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

import uavplan_env as ue
from baselines.cli import main
from uavplan_env.errors import ArgumentError, MissingExtraError
from uavplan_env.flight import MAX_SPEED, FlightSettings, fly, missions, ramp_length, require_rotorpy, trajectory
from uavplan_env.flight.quadrotor import RAMP_ACCEL, _split_long

pytest.importorskip("rotorpy")

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))
FAST = FlightSettings(scale=1.0, speed=5.0, sim_rate=50.0, max_seconds=60.0)


def flat(**kw) -> ue.Scenario:
    base = dict(starts=[[10, 50, 5]], goals=[[40, 50, 5]], height_grid=FLAT, min_clearance=1.0, name="flat")
    base.update(kw)
    return ue.Scenario(**base)


def line(a, b, n=31) -> np.ndarray:
    return np.linspace(a, b, n)


def test_a_clean_flight_tracks_and_stays_feasible() -> None:
    sc = flat()
    S = line([10, 50, 5], [40, 50, 5])[None]
    ms = missions(sc, S, spacing=10.0)
    r = fly(sc, ms, S, FAST)
    f = r.uavs[0]
    assert r.feasible and r.violation is None and f.exit.startswith("Success")
    assert f.time[0] == 0.0 and np.allclose(np.diff(f.time), 0.02)
    np.testing.assert_allclose(f.flown[0], [10, 50, 5])
    assert np.linalg.norm(f.flown[-1] - [40, 50, 5]) < 0.05  # RotorPy's hover-at-goal exit: within 2 cm
    # the SE(3) controller lags along the track (about 1.2 m at 5 m/s), hardly off it
    assert r.tracking_error_max < 2.0 and f.deviation.max() < 0.3
    # a straight 30 m flight at 5 m/s from rest to rest: a start over ramp_length(5) = 15/16 * 25 / (18/7)
    # m (the smootherstep, twice as long as at the cruise speed), the cruise, the same stop: 30 m + 2 ramps
    assert ramp_length(5.0) == pytest.approx(15 / 16 * 25 / RAMP_ACCEL) == pytest.approx(35 / 96 * 25)
    assert f.duration == pytest.approx((30.0 + 2 * ramp_length(5.0)) / 5.0)
    assert 4.9 < f.speed.max() < 5.3  # it flies the cruise speed; one MinSnap from rest peaked at 10.9 m/s
    doc = r.as_dict()
    for key in (
        "feasible",
        "first_violation",
        "tracking_error_max_m",
        "tracking_error_mean_m",
        "max_speed_m_s",
        "max_accel_m_s2",
        "per_uav",
        "missions",
    ):
        assert key in doc
    json.dumps(doc, allow_nan=False)


def test_a_flight_through_a_radar_reports_when_and_why() -> None:
    sc = flat(radars=[[25, 50, 8]])  # the sphere reaches z = 5 within 6.2 of its centre
    S = line([10, 50, 5], [40, 50, 5])[None]
    ms = missions(sc, S, spacing=10.0)
    assert not ms[0].free and ms[0].reason == "radar"
    r = fly(sc, ms, S, FAST)
    v = r.violation
    assert not r.feasible and v["uav"] == 0 and v["reason"] == "radar"
    # it enters the sphere's 6.2-wide disc at x ~ 18.8: after the start, well before the goal
    assert 18.0 < v["position"][0] < 19.5 and 0.5 < v["time"] < 5.0


@pytest.mark.slow
def test_a_fleet_is_checked_on_the_shared_clock() -> None:
    sc = flat(starts=[[10, 50, 5], [40, 50, 5]], goals=[[40, 50, 5], [10, 50, 5]], safe_separation=5.0)
    S = np.stack([line([10, 50, 5], [40, 50, 5]), line([40, 50, 5], [10, 50, 5])])
    r = fly(sc, missions(sc, S, spacing=10.0), S, FAST)
    v = r.violation
    assert not r.feasible and v["reason"] == "separation" and v["uav"] == [0, 1]
    # head-on along one line, symmetric: each is 2.5 m from the middle (5 m apart) after 12.5 m, the
    # 9.1 m start (3.65 s) and 3.4 m of cruise at 5 m/s: at 4.32 s on the reference, the flight a
    # little later (it lags); they meet at 4.82 s, half the trajectory
    assert 4.3 < v["time"] < 4.8 and v["distance"] < 5.0


def test_settings_refuse_bad_values() -> None:
    for kw, needle in [
        ({"speed": float("nan")}, "speed"),
        ({"scale": 0.0}, "scale"),
        ({"sim_rate": 5.0}, "sim_rate"),
        ({"wind": "gale"}, "wind"),
        ({"wind": "constant:1,2"}, "wind"),
        ({"vehicle": "cessna"}, "vehicle"),
    ]:
        with pytest.raises(ArgumentError, match=needle):
            FlightSettings(**kw)


def test_without_rotorpy_one_error_names_the_extra(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "rotorpy", None)
    with pytest.raises(MissingExtraError, match=r"uavplan\[fly\]"):
        require_rotorpy()


@pytest.mark.slow
def test_fly_cli_writes_flight_json_and_refuses_to_overwrite(tmp_path, capsys) -> None:
    sc = flat(starts=[[10, 50, 5]], goals=[[30, 50, 5]])
    toml = tmp_path / "flat.toml"
    ue.save_scenario(sc, toml)
    run = tmp_path / "run"
    assert (
        main(
            ["plan", "--scenario", str(toml), "--algorithm", "straight", "--quiet", "--no-pictures", "--out", str(run)]
        )
        == 0
    )
    argv = ["fly", str(run), "--dynamics", "rotorpy", "--scenario", str(toml), "--speed", "5", "--no-pictures"]
    assert main(argv) == 0
    doc = json.loads((run / "flight.json").read_text())
    assert doc["feasible"] is True and doc["first_violation"] is None and doc["tracking_error_max_m"] < 2.0
    assert doc["scenario"] == "flat" and doc["algorithm"] == "straight"
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and "--force" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--force", "--wind", "constant:1"])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and "argument --wind" in err and "\n" not in err


def zigzag(length_m: float, leg_m: float = 1500.0) -> np.ndarray:
    """A mission in metres: legs of ``leg_m`` turning 60 degrees left and right, ``length_m`` long."""
    n = int(length_m // leg_m)
    heading = np.where(np.arange(n) % 2 == 0, np.pi / 6, -np.pi / 6)
    steps = leg_m * np.stack([np.cos(heading), np.sin(heading), np.zeros(n)], axis=1)
    return np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])


def test_a_km_mission_flies_its_cruise_speed_within_rotorpys_envelope() -> None:
    """The cause of the jacksboro-single over-speed: MinSnap times every segment at the mean speed, so
    from rest the first segment overshoots it; the start-cruise-stop trajectory does not."""
    P = zigzag(6_000.0)
    length = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
    traj, v = trajectory(P, MAX_SPEED)
    assert v == MAX_SPEED and traj.duration == pytest.approx((length + 2 * ramp_length(v)) / v)
    # its reference on an axis: the cruise along the legs at 30 degrees to x, far from RotorPy's 20 m/s
    assert v * np.cos(np.pi / 6) <= traj.max_axis_speed() < 1.06 * v
    ts = np.linspace(0.0, traj.duration, 401)
    speed = np.array([np.linalg.norm(traj.update(t)["x_dot"]) for t in ts])
    accel = np.array([np.linalg.norm(traj.update(t)["x_ddot"]) for t in ts])
    cruise = (ts > 2 * ramp_length(v) / v) & (ts < traj.duration - 2 * ramp_length(v) / v)
    # the cruise: the speed within 15 % of it through the 60-degree corners; the start's acceleration
    # peaks at RAMP_ACCEL, the corners' below it
    assert np.all(np.abs(speed[cruise] - v) < 0.15 * v) and np.median(np.abs(speed[cruise] - v)) < 0.01 * v
    assert accel.max() == pytest.approx(RAMP_ACCEL, rel=0.01) and accel[cruise].max() < RAMP_ACCEL
    assert speed[0] == pytest.approx(0.0, abs=1e-9) and speed[-1] == pytest.approx(0.0, abs=1e-6)
    # one MinSnap through the same points from rest, as before: over RotorPy's 20 m/s at 12 m/s
    from rotorpy.trajectories.minsnap import MinSnap

    old = MinSnap(_split_long(P[:2], 120.0), v_avg=12.0, v_max=48.0, verbose=False)
    old_speed = [np.linalg.norm(old.update(t)["x_dot"]) for t in np.linspace(0.0, 30.0, 301)]
    assert max(old_speed) > 20.0


def test_a_short_mission_is_flown_slower_so_that_start_cruise_and_stop_fit() -> None:
    traj, v = trajectory(np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0]]), 5.0)
    # 20 m is under three starts of 9.1 m at 5 m/s: v such that start, cruise and stop are 20/3 m each
    assert v == pytest.approx(math.sqrt(20.0 / 3.0 / ramp_length(1.0))) and 4.0 < v < 5.0
    assert ramp_length(v) == pytest.approx(20.0 / 3.0) and traj.duration == pytest.approx((20.0 + 40.0 / 3.0) / v)
    top = max(np.linalg.norm(traj.update(t)["x_dot"]) for t in np.linspace(0.0, traj.duration, 201))
    assert top == pytest.approx(v, rel=1e-3)


def metric(**kw) -> ue.Scenario:
    grid = ue.HeightGrid(np.zeros((2, 2)), (0.0, 5000.0, 0.0, 5000.0))
    base = dict(
        starts=[[100, 2500, 50]],
        goals=[[4900, 2500, 50]],
        height_grid=grid,
        x_range=(0.0, 5000.0),
        y_range=(0.0, 5000.0),
        z_range=(0.0, 500.0),
        units="m",
        speed=20.0,
        min_clearance=10.0,
        penalty=2.5e7,
        penalty_slope=5e4,
        name="metric",
    )
    base.update(kw)
    return ue.Scenario(**base)


def test_a_fast_or_long_flight_is_one_error_before_it_is_flown() -> None:
    sc = metric()
    S = line([100, 2500, 50], [4900, 2500, 50])[None]
    ms = missions(sc, S, spacing=500.0)
    # the scenario's 20 m/s is slowed to 15; the 4.8 km trajectory (~340 s) is over a 60 s budget
    with pytest.raises(ArgumentError, match=r"max_seconds: UAV 0's trajectory takes 3\d\d simulated s at 15 m/s"):
        fly(sc, ms, S, FlightSettings(max_seconds=60.0))
    with pytest.raises(ArgumentError, match=r"speed: got 20.0; allowed: a finite number in \(0, 15\]"):
        FlightSettings(speed=20.0)


# ------------------------------------------------------------------ the CLI's bad input, before any flight
@pytest.fixture(scope="module")
def flat_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("fly")
    toml = root / "flat.toml"
    ue.save_scenario(flat(starts=[[10, 50, 5]], goals=[[30, 50, 5]]), toml)
    run = root / "run"
    plan = ["plan", "--scenario", str(toml), "--algorithm", "straight", "--quiet", "--no-pictures", "--out", str(run)]
    assert main(plan) == 0
    return toml, run


def fly_error(argv: list[str], capsys) -> str:
    """The one stderr line of ``uavplan fly ARGV`` that must fail with exit status 2."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["fly", *argv])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and "\n" not in err and "Traceback" not in err, err
    return err


def test_fly_bad_input_is_one_line_and_overwrites_nothing(flat_run, tmp_path, capsys) -> None:
    toml, run = flat_run
    nopath = tmp_path / "nopath"
    nopath.mkdir()
    (nopath / "result.json").write_text(json.dumps({"scenario": str(toml)}))
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "result.json").write_text('{"scenario": "flat", "waypoints": [[1, 2')
    kept = tmp_path / "kept"
    kept.mkdir()
    (kept / "flight.json").write_text("keep me")
    base = ["--scenario", str(toml), "--no-pictures"]
    cases = [
        ([str(nopath), *base, "--out", str(tmp_path / "a")], "no path"),
        ([str(corrupt), *base, "--out", str(tmp_path / "a")], "not valid JSON"),
        ([str(tmp_path / "missing"), *base], "RESULT_DIR"),
        ([str(run), *base, "--out", "/proc/flight"], "argument --out"),
        ([str(run), *base, "--out", str(tmp_path / "a"), "--speed", "nan"], "argument --speed"),
        ([str(run), *base, "--out", str(tmp_path / "a"), "--speed", "20"], "argument --speed"),
        ([str(run), *base, "--out", str(tmp_path / "a"), "--sim-rate", "inf"], "argument --sim-rate"),
        ([str(run), *base, "--out", str(tmp_path / "a"), "--dynamics", "pybullet"], "argument --dynamics"),
        # 20 m at 5 m/s with a start and a stop: 7.6 simulated seconds, over a budget of 1
        ([str(run), *base, "--out", str(tmp_path / "a"), "--max-seconds", "1"], "argument --max-seconds"),
        ([str(run), *base, "--out", str(kept)], "--force"),
    ]
    for argv, needle in cases:
        err = fly_error(argv, capsys)
        assert needle in err, err
    assert (kept / "flight.json").read_text() == "keep me"
    assert not (tmp_path / "a").exists()


def test_a_mission_minsnap_cannot_solve_is_one_line(flat_run, tmp_path, capsys, monkeypatch) -> None:
    import rotorpy.trajectories.minsnap as minsnap

    toml, run = flat_run
    monkeypatch.setattr(minsnap, "cvxopt_solve_qp", lambda *a, **k: None)  # as cvxopt's solver failing
    with pytest.raises(ArgumentError, match="MinSnap found no trajectory"):
        trajectory(np.array([[0.0, 0.0, 0.0], [30.0, 0.0, 0.0]]), 5.0)
    err = fly_error([str(run), "--scenario", str(toml), "--no-pictures", "--out", str(tmp_path / "a")], capsys)
    assert "UAV 0: RotorPy's MinSnap found no trajectory through the mission's" in err
    assert "try other --spacing" in err and not (tmp_path / "a").exists()
