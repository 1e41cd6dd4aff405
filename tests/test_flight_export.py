"""Missions and mission files (issue 25): the feasibility-keeping simplification, spacing, and the
files read back by real clients (pymavlink's waypoint loader, shapely, pyproj's geodesic)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import uavplan_env as ue
from baselines import missionfiles as mf
from baselines.cli import main
from uavplan_env.cost.calibration import reference_paths
from uavplan_env.flight import flown_samples, leg_speeds, missions

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))


def radar_world(**kw) -> ue.Scenario:
    base = dict(starts=[[10, 50, 5]], goals=[[90, 50, 5]], height_grid=FLAT, min_clearance=1.0, radars=[[50, 50, 15]])
    base.update(kw)
    return ue.Scenario(**base)


def arc_around_radar(n: int = 60) -> np.ndarray:
    """(1, n, 3): a half circle of radius 25 around the radar at (50, 50), from (25, 50) to (75, 50),
    with straight ends from start and to goal, at z = 5 (free: the radar sphere is 14.1 wide there)."""
    a = np.linspace(np.pi, 0.0, n)
    arc = np.stack([50 + 25 * np.cos(a), 50 + 25 * np.sin(a), np.full(n, 5.0)], axis=1)
    return np.concatenate([[[10, 50, 5]], arc, [[90, 50, 5]]])[None]


def test_simplification_keeps_the_flown_path_free_and_close() -> None:
    sc = radar_world()
    S = arc_around_radar()
    assert ue.World(sc).segments_free(S[0, :-1], S[0, 1:]).free.all()
    (m,) = missions(sc, S, tolerance=1.0)
    assert m.free and m.reason == "" and m.first_bad_leg == -1
    assert 3 <= m.points.shape[0] < S.shape[1]  # fewer points than the samples, more than a straight line
    np.testing.assert_array_equal(m.points[0], S[0, 0])
    np.testing.assert_array_equal(m.points[-1], S[0, -1])
    # every mission point is a sample of the flown path; no sample is farther than the tolerance
    assert all(np.min(np.linalg.norm(S[0] - p, axis=1)) == 0.0 for p in m.points)
    assert m.max_deviation <= 1.0 + 1e-12
    # a larger tolerance never needs more points
    (m5,) = missions(sc, S, tolerance=5.0)
    assert m5.points.shape[0] <= m.points.shape[0] and m5.free


def test_spacing_that_cuts_through_the_radar_is_reported() -> None:
    sc = radar_world()
    S = arc_around_radar()
    (m,) = missions(sc, S, spacing=200.0)  # one leg: start -> goal, straight through the radar
    assert m.points.shape == (2, 3)
    assert not m.free and m.reason == "radar" and m.first_bad_leg == 0
    (m2,) = missions(sc, S, spacing=5.0)
    legs = np.linalg.norm(np.diff(m2.points, axis=0), axis=1)
    L = np.linalg.norm(np.diff(S[0], axis=0), axis=1).sum()
    # equal arc-length steps of at most the spacing: ceil(L / 5) legs, each chord no longer than 5
    assert m2.points.shape[0] == int(np.ceil(L / 5.0)) + 1 and legs.max() <= 5.0 + 1e-9
    assert m2.free


def test_leg_speeds_follow_the_uav_and_the_timing() -> None:
    sc = ue.load_scenario("paper-three").replace(uav_speed=(2.0, None, 0.5))
    L = np.array([100.0, 150.0, 120.0])
    np.testing.assert_allclose(leg_speeds(sc, L), [2.0, 1.0, 0.5])
    sync = sc.replace(timing="synchronous")
    T = max(100 / 2.0, 150 / 1.0, 120 / 0.5)  # 240: the slowest arrival
    np.testing.assert_allclose(leg_speeds(sync, L), L / T)


@pytest.fixture(scope="module")
def detour():
    sc = ue.load_scenario("paper-single")
    W = reference_paths(sc)["detour west (30, 50, 50)"]
    assert ue.PathCost(sc)(W[None]).feasible[0]
    S = flown_samples(sc, waypoints=W)
    return sc, S, missions(sc, S)


def test_wpl_reads_back_in_pymavlink_with_the_same_points(tmp_path, detour) -> None:
    from pymavlink import mavutil, mavwp

    sc, _S, ms = detour
    frame = mf.Frame()
    path = tmp_path / "m.waypoints"
    path.write_text(mf.write_mission("wpl", sc, ms, frame)[0])
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(path))
    items = [loader.wp(i) for i in range(n)]
    assert items[0].command == mavutil.mavlink.MAV_CMD_NAV_WAYPOINT and items[0].frame == 0  # home
    wps = [w for w in items[1:] if w.command == mavutil.mavlink.MAV_CMD_NAV_WAYPOINT]
    speeds = [w for w in items[1:] if w.command == mavutil.mavlink.MAV_CMD_DO_CHANGE_SPEED]
    assert len(wps) == ms[0].points.shape[0]
    assert all(w.frame == mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT for w in wps)
    g = frame.lonlatalt(sc, ms[0].points)
    home = frame.home(sc, ms[0].points[0])
    np.testing.assert_allclose([w.x for w in wps], g[:, 1], atol=1e-6)  # latitude
    np.testing.assert_allclose([w.y for w in wps], g[:, 0], atol=1e-6)  # longitude
    np.testing.assert_allclose([w.z for w in wps], g[:, 2] - home[2], atol=1e-3)
    assert len(speeds) == 1 and speeds[0].param2 == pytest.approx(5.0)  # the default 5 m/s at fleet speed


def test_local_frame_is_the_stated_origin_and_scale(detour) -> None:
    from pyproj import Geod

    sc, _S, _ms = detour
    frame = mf.Frame(scale=2.0, origin=(10.0, 20.0, 100.0))
    g = frame.lonlatalt(sc, np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 5.0], [0.0, 50.0, 0.0]]))
    np.testing.assert_allclose(g[0], [20.0, 10.0, 100.0], atol=1e-12)
    geod = Geod(ellps="WGS84")
    az, _, east = geod.inv(g[0, 0], g[0, 1], g[1, 0], g[1, 1])
    az_n, _, north = geod.inv(g[0, 0], g[0, 1], g[2, 0], g[2, 1])
    assert east == pytest.approx(100.0, abs=1e-6) and az == pytest.approx(90.0, abs=1e-6)
    assert north == pytest.approx(100.0, abs=1e-6) and az_n == pytest.approx(0.0, abs=1e-6)
    assert g[1, 2] == pytest.approx(110.0)


def test_qgc_plan_matches_the_documented_layout(detour) -> None:
    sc, _S, ms = detour
    plan = json.loads(mf.write_mission("qgc-plan", sc, ms, mf.Frame(altitude="amsl"))[0])
    assert plan["fileType"] == "Plan" and plan["version"] == 1 and plan["groundStation"] == "QGroundControl"
    assert set(plan) == {"fileType", "geoFence", "groundStation", "mission", "rallyPoints", "version"}
    mission = plan["mission"]
    assert mission["version"] == 2 and mission["firmwareType"] == 12 and mission["vehicleType"] == 2
    assert mission["globalPlanAltitudeMode"] == 2  # AMSL
    assert len(mission["plannedHomePosition"]) == 3
    wps = [it for it in mission["items"] if it["command"] == 16]
    assert len(wps) == ms[0].points.shape[0]
    for k, it in enumerate(mission["items"], start=1):
        assert it["type"] == "SimpleItem" and it["doJumpId"] == k and len(it["params"]) == 7 and it["autoContinue"]
    assert all(it["frame"] == 0 and it["Altitude"] == it["params"][6] for it in wps)  # MAV_FRAME_GLOBAL
    assert mission["items"][0]["command"] == 178
    fence = plan["geoFence"]
    assert fence["version"] == 2 and len(fence["circles"]) == sc.nofly.shape[0]
    assert all(not c["inclusion"] for c in fence["circles"]) and fence["polygons"][0]["inclusion"]
    assert plan["rallyPoints"] == {"points": [], "version": 2}


def test_geojson_loads_in_shapely(detour) -> None:
    from shapely.geometry import shape

    sc, _S, ms = detour
    doc = json.loads(mf.write_mission("geojson", sc, ms, mf.Frame())[0])
    lines = [f for f in doc["features"] if f["geometry"]["type"] == "LineString"]
    assert len(lines) == 1 and lines[0]["properties"]["world_free"] is True
    geom = shape(lines[0]["geometry"])
    assert geom.is_valid and geom.has_z and len(geom.coords) == ms[0].points.shape[0]
    np.testing.assert_allclose(np.asarray(geom.coords), mf.Frame().lonlatalt(sc, ms[0].points))


def test_kml_and_csv_hold_every_point(detour) -> None:
    import xml.etree.ElementTree as ET

    sc, _S, ms = detour
    root = ET.fromstring(mf.write_mission("kml", sc, ms, mf.Frame())[0])
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    coords = root.find(".//k:coordinates", ns).text.split()
    assert len(coords) == ms[0].points.shape[0]
    rows = list(csv.DictReader(mf.write_mission("csv", sc, ms, mf.Frame())[0].splitlines()))
    assert [r["seq"] for r in rows] == [str(k) for k in range(len(rows))]
    np.testing.assert_allclose([float(r["x"]) for r in rows], ms[0].points[:, 0], atol=1e-6)


# ------------------------------------------------------------------ the CLI
@pytest.fixture(scope="module")
def result_dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("plans")
    for sc in ("paper-single", "paper-three"):
        assert (
            main(
                [
                    "plan",
                    "--scenario",
                    sc,
                    "--algorithm",
                    "straight",
                    "--no-pictures",
                    "--quiet",
                    "--out",
                    str(root / sc),
                ]
            )
            == 0
        )
    return root


def test_export_fleet_writes_one_mission_per_uav(result_dirs, tmp_path, capsys) -> None:
    out = tmp_path / "fleet.plan"
    status = main(["export", str(result_dirs / "paper-three"), "--format", "qgc-plan", "--out", str(out)])
    assert status in (0, 1)  # the straight fleet's missions may cross an obstacle: reported, written
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["fleet-uav1.plan", "fleet-uav2.plan", "fleet-uav3.plan"]
    text = capsys.readouterr().out
    assert text.count("UAV ") >= 3 and "wrote" in text
    # the straight path of paper-single runs through a peak: the mission says so, exit 1
    status = main(["export", str(result_dirs / "paper-single"), "--format", "csv", "--out", str(tmp_path / "s.csv")])
    assert status == 1 and "NOT free" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--format", "gpx"], "argument --format"),
        (["--format", "wpl", "--speed", "nan"], "argument --speed"),
        (["--format", "wpl", "--spacing", "-1"], "argument --spacing"),
        (["--format", "wpl", "--origin", "95,0,0"], "argument --origin"),
    ],
)
def test_export_bad_arguments_are_one_line(result_dirs, tmp_path, capsys, argv, needle) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["export", str(result_dirs / "paper-single"), *argv, "--out", str(tmp_path / "m")])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err
    assert not any(tmp_path.iterdir())


def test_export_bad_folders_and_files(result_dirs, tmp_path, capsys) -> None:
    nopath = tmp_path / "nopath"
    nopath.mkdir()
    (nopath / "result.json").write_text(json.dumps({"scenario": "paper-single"}))
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "result.json").write_text('{"scenario": "paper-single", "waypoints": [[1, 2')
    existing = tmp_path / "m.waypoints"
    existing.write_text("keep me")
    cases = [
        ([str(nopath), "--out", str(tmp_path / "a.wpl")], "no path"),
        ([str(corrupt), "--out", str(tmp_path / "a.wpl")], "not valid JSON"),
        ([str(tmp_path / "missing"), "--out", str(tmp_path / "a.wpl")], "RESULT_DIR"),
        ([str(result_dirs / "paper-single"), "--out", "/proc/m.wpl"], "argument --out"),
        ([str(result_dirs / "paper-single"), "--out", str(existing)], "--force"),
    ]
    for argv, needle in cases:
        with pytest.raises(SystemExit) as exc:
            main(["export", "--format", "wpl", *argv])
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip()
        assert needle in err and "\n" not in err, err
    assert existing.read_text() == "keep me"
    assert (
        main(["export", str(result_dirs / "paper-single"), "--format", "wpl", "--out", str(existing), "--force"]) == 1
    )
    assert existing.read_text().startswith("QGC WPL 110")


# ------------------------------------------------------------------ the speeds written are the speeds flown
def metric_fleet(**kw) -> ue.Scenario:
    """Two UAVs in metres at 20 and 10 m/s: over fly's MAX_SPEED (15), so flown at 15 and 7.5."""
    base = dict(
        starts=[[100, 2000, 50], [100, 3000, 50]],
        goals=[[4900, 2000, 50], [4900, 3000, 50]],
        height_grid=ue.HeightGrid(np.zeros((2, 2)), (0.0, 5000.0, 0.0, 5000.0)),
        x_range=(0.0, 5000.0),
        y_range=(0.0, 5000.0),
        z_range=(0.0, 500.0),
        units="m",
        speed=20.0,
        uav_speed=(None, 10.0),
        min_clearance=10.0,
        penalty=2.5e7,
        penalty_slope=5e4,
        name="metric-fleet",
    )
    base.update(kw)
    return ue.Scenario(**base)


def test_a_metric_scenario_is_exported_at_the_speeds_it_is_flown() -> None:
    """The mission files of a scenario in metres say the speeds ``uavplan fly`` flies: 20 and 10 m/s
    slowed as a fleet to 15 and 7.5 (they said 20 and 10, past RotorPy's envelope and fly's 15)."""
    from uavplan_env.flight import MAX_SPEED, FlightSettings, speed_scale

    sc = metric_fleet()
    S = np.stack([np.linspace(a, b, 31) for a, b in zip(sc.starts, sc.goals, strict=True)])
    ms = missions(sc, S, spacing=500.0)
    factor, note = speed_scale(sc, ms, FlightSettings())
    assert factor == pytest.approx(MAX_SPEED / 20.0) and "flown at 0.75 of the scenario's speeds" in note
    plans = [json.loads(t)["mission"] for t in mf.write_mission("qgc-plan", sc, ms, mf.Frame())]
    assert [p["cruiseSpeed"] for p in plans] == pytest.approx([15.0, 7.5])
    changes = [i["params"][1] for p in plans for i in p["items"] if i["command"] == mf.MAV_CMD_DO_CHANGE_SPEED]
    assert changes == pytest.approx([15.0, 7.5])
    rows = list(csv.DictReader(mf.write_mission("csv", sc, ms, mf.Frame())[0].splitlines()))
    assert {(r["uav"], r["speed_m_s"]) for r in rows if r["speed_m_s"]} == {("1", "15"), ("2", "7.5")}
    # an explicit speed is the fleet's speed in m/s, not slowed: 10 at the fleet speed flies 10 and 5
    plans = [json.loads(t)["mission"] for t in mf.write_mission("qgc-plan", sc, ms, mf.Frame(speed=10.0))]
    assert [p["cruiseSpeed"] for p in plans] == pytest.approx([10.0, 5.0])
    assert speed_scale(sc, ms, FlightSettings(speed=10.0)) == (0.5, "")


def test_export_says_when_the_speeds_are_slowed_and_refuses_what_fly_refuses(tmp_path, capsys) -> None:
    toml = tmp_path / "metric.toml"
    ue.save_scenario(metric_fleet(uav_speed=(None, 30.0)), toml)  # 20 and 30 m/s: flown at 10 and 15
    run = tmp_path / "run"
    plan = ["plan", "--scenario", str(toml), "--algorithm", "straight", "--quiet", "--no-pictures", "--out", str(run)]
    assert main(plan) == 0
    out = tmp_path / "m.plan"
    export = ["export", str(run), "--scenario", str(toml)]
    assert main([*export, "--format", "qgc-plan", "--spacing", "500", "--out", str(out)]) == 0
    assert "speeds: flown at 0.5 of the scenario's speeds (at most 15 m/s)" in capsys.readouterr().out
    cruise = [json.loads((tmp_path / f"m-uav{u}.plan").read_text())["mission"]["cruiseSpeed"] for u in (1, 2)]
    assert cruise == pytest.approx([10.0, 15.0])
    # --speed 12 at the fleet speed takes UAV 2 to 18 m/s: refused in one line, as fly refuses it
    with pytest.raises(SystemExit) as exc:
        main([*export, "--format", "wpl", "--speed", "12", "--out", str(tmp_path / "x.wpl")])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and "argument --speed" in err and "at most 15 m/s" in err and "\n" not in err
    assert not (tmp_path / "x-uav1.wpl").exists()
