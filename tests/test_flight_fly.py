"""Flying missions with RotorPy (issue 25): a clean flight tracks its reference, a flight into a
radar or into a teammate is caught with its time and reason, and without the extra one clear error."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import uavplan_env as ue
from baselines.cli import main
from uavplan_env.errors import ArgumentError, MissingExtraError
from uavplan_env.flight import FlightSettings, fly, missions, require_rotorpy

pytest.importorskip("rotorpy")

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))
FAST = FlightSettings(scale=1.0, speed=5.0, sim_rate=100.0, max_seconds=60.0)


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
    assert f.time[0] == 0.0 and np.allclose(np.diff(f.time), 0.01)
    np.testing.assert_allclose(f.flown[0], [10, 50, 5])
    assert np.linalg.norm(f.flown[-1] - [40, 50, 5]) < 0.05  # RotorPy's hover-at-goal exit: within 2 cm
    # the SE(3) controller lags along the track (about 1.2 m at 5 m/s), hardly off it
    assert r.tracking_error_max < 2.0 and f.deviation.max() < 0.3
    # a straight 30 m flight at 5 m/s from rest to rest: faster than 5 m/s in the middle, never wild
    assert 5.0 < f.speed.max() < 15.0 and f.duration == pytest.approx(6.0)  # MinSnap: 30 m / 5 m/s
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
    # head-on along one line, symmetric: closer than 5 m just before they meet at t = 3 s
    assert 2.0 < v["time"] < 3.0 and v["distance"] < 5.0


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
