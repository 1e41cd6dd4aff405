"""Longitude/latitude inputs of a georeferenced scenario: GeoJSON buildings in WGS 84 (RFC 7946) or a
named CRS, and ``[[uav]] start_lonlat`` / ``goal_lonlat`` = [lon, lat, agl], each projected through
the scenario's georeference by pyproj; bad input is one ScenarioError naming the field."""

from __future__ import annotations

import copy
import json
import shutil
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.scenario.spec import scenario_from_dict

pyproj = pytest.importorskip("pyproj")

BUILTIN = resources.files("uavplan_env.scenario") / "builtin"
# two footprints of the jacksboro map in world metres (a square and an L with a courtyard-free notch)
SQUARE = np.array([[5000.0, 15000.0], [5400.0, 15000.0], [5400.0, 15300.0], [5000.0, 15300.0]])
ELL = np.array([[8000.0, 9000.0], [8600.0, 9000.0], [8600.0, 9200.0], [8200.0, 9200.0], [8200.0, 9600.0], [8000.0, 9600.0]])  # fmt: skip


@pytest.fixture(scope="module")
def real() -> ue.Scenario:
    return ue.load_scenario("jacksboro-single")


@pytest.fixture
def site(tmp_path: Path) -> tuple[dict, Path]:
    """jacksboro-single's document with its grid copied beside a temporary directory."""
    doc = tomllib.loads((BUILTIN / "jacksboro-single.toml").read_text())
    shutil.copy(str(BUILTIN / "jacksboro.grid.npy"), tmp_path)
    return doc, tmp_path


def _lonlat(sc: ue.Scenario, xy: np.ndarray) -> np.ndarray:
    """World x, y (k, 2) -> WGS 84 lon, lat (k, 2) with pyproj itself (not through uavplan)."""
    t = pyproj.Transformer.from_crs(sc.georef.crs, "EPSG:4326", always_xy=True)
    lon, lat = t.transform(xy[:, 0] + sc.georef.origin[0], xy[:, 1] + sc.georef.origin[1])
    return np.stack([lon, lat], axis=-1)


def _feature(ring: np.ndarray, height: float) -> dict:
    closed = np.vstack([ring, ring[:1]]).tolist()  # GeoJSON rings repeat their first position
    return {
        "type": "Feature",
        "properties": {"height": height},
        "geometry": {"type": "Polygon", "coordinates": [closed]},
    }


def _write(path: Path, feats: list[dict], crs: object = None) -> None:
    gj: dict = {"type": "FeatureCollection", "features": feats}
    if crs is not None:
        gj["crs"] = crs
    path.write_text(json.dumps(gj))


def test_geojson_in_lonlat_is_projected_back_onto_the_world_footprints(real, site):
    doc, tmp = site
    _write(tmp / "b.geojson", [_feature(_lonlat(real, SQUARE), 40.0), _feature(_lonlat(real, ELL), 25.0)])
    doc["threats"]["buildings"] = "b.geojson"
    sc = scenario_from_dict(doc, tmp)
    assert len(sc.buildings) == 2
    for rings, want in zip(sc.buildings.footprints, (SQUARE, ELL), strict=True):
        np.testing.assert_allclose(rings[0], want, atol=1e-6)  # a pyproj round trip: micrometres
    np.testing.assert_array_equal(sc.buildings.heights, [40.0, 25.0])
    ground = ue.Terrain.from_scenario(sc).height(SQUARE[:, 0], SQUARE[:, 1])
    assert sc.building_roofs[0] == pytest.approx(ground.min() + 40.0, abs=1e-6)
    # the planning world sees them: a point inside the square below its roof is inside a building
    v = ue.World(sc, backend="numpy").points_free(np.array([[5200.0, 15150.0, sc.building_roofs[0] - 1.0]]))
    assert "building" in str(v.reason[0])


def test_geojson_with_a_named_projected_crs_needs_no_lonlat(real, site):
    doc, tmp = site
    utm = SQUARE + np.array(real.georef.origin)
    crs = {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32616"}}
    _write(tmp / "b.geojson", [_feature(utm, 40.0)], crs)
    doc["threats"]["buildings"] = "b.geojson"
    sc = scenario_from_dict(doc, tmp)
    np.testing.assert_allclose(sc.buildings.footprints[0][0], SQUARE, atol=1e-9)
    # another projected CRS (UTM 17 N, the next zone east) goes through pyproj to the georef's
    t = pyproj.Transformer.from_crs("EPSG:32616", "EPSG:32617", always_xy=True)
    e, n = t.transform(utm[:, 0], utm[:, 1])
    _write(tmp / "b.geojson", [_feature(np.stack([e, n], axis=-1), 40.0)], {"type": "name", "properties": {"name": "EPSG:32617"}})  # fmt: skip
    np.testing.assert_allclose(scenario_from_dict(doc, tmp).buildings.footprints[0][0], SQUARE, atol=1e-6)


def test_saved_scenario_keeps_the_projected_buildings_inline(real, site, tmp_path):
    doc, tmp = site
    _write(tmp / "b.geojson", [_feature(_lonlat(real, SQUARE), 40.0)])
    doc["threats"]["buildings"] = "b.geojson"
    sc = scenario_from_dict(doc, tmp)
    out = ue.save_scenario(sc, tmp_path / "saved" / "site.toml")
    again = ue.load_scenario(out)
    assert again.buildings == sc.buildings
    assert "buildings" not in tomllib.loads(out.read_text())["threats"]  # no side file


def test_start_and_goal_lonlat_give_world_points_above_the_ground(real, site):
    doc, tmp = site
    ground = ue.Terrain.from_scenario(real)
    agl = [float(p[2] - ground.height(p[0], p[1])) for p in (real.starts[0], real.goals[0])]
    for key, p, h in (("start", real.starts[0], agl[0]), ("goal", real.goals[0], agl[1])):
        lon, lat = _lonlat(real, p[None, :2])[0]
        del doc["uav"][0][key]
        doc["uav"][0][f"{key}_lonlat"] = [float(lon), float(lat), h]
    sc = scenario_from_dict(doc, tmp)
    np.testing.assert_allclose(sc.starts, real.starts, atol=1e-6)
    np.testing.assert_allclose(sc.goals, real.goals, atol=1e-6)
    # agl is the height above the ground at the UAV's own x, y (here the least clearance allowed)
    doc["uav"][0]["start_lonlat"][2] = real.min_clearance
    s0 = scenario_from_dict(doc, tmp).starts[0]
    assert s0[2] == pytest.approx(float(ground.height(s0[0], s0[1])) + real.min_clearance, abs=1e-9)


def test_lonlat_on_the_analytic_ground_of_a_georef_map():
    g = ue.Georef("EPSG:32616", (700000.0, 4000000.0))
    t = pyproj.Transformer.from_crs("EPSG:32616", "EPSG:4326", always_xy=True)
    lon, lat = t.transform(700000.0 + 30.0, 4000000.0 + 40.0)
    doc = {
        "map": {"x": [0, 100], "y": [0, 100], "z": [0, 100], "units": "m", "georef": g.to_toml()},
        "uav": [{"start_lonlat": [lon, lat, 12.5], "goal": [90.0, 90.0, 50.0]}],
    }
    sc = scenario_from_dict(doc)
    assert sc.starts[0, :2] == pytest.approx([30.0, 40.0], abs=1e-6)
    assert sc.starts[0, 2] == pytest.approx(float(ue.Terrain.from_scenario(sc).height(30.0, 40.0)) + 12.5, abs=1e-6)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda u: u.update(start_lonlat=[1.0, 2.0]), r"uav\[0\]\.start_lonlat: expected \[lon, lat, agl\]"),
        (lambda u: u.update(start_lonlat="x"), r"uav\[0\]\.start_lonlat: expected \[lon, lat, agl\]"),
        (lambda u: u.update(start_lonlat=[200.0, 36.6, 10.0]), r"uav\[0\]\.start_lonlat\[0\] \(longitude\)"),
        (lambda u: u.update(start_lonlat=[-84.3, 95.0, 10.0]), r"uav\[0\]\.start_lonlat\[1\] \(latitude\)"),
        (lambda u: u.update(start_lonlat=[-84.3, 36.6, -1.0]), r"uav\[0\]\.start_lonlat\[2\] \(metres above ground\)"),
        (lambda u: u.update(start_lonlat=[-84.3, 36.6, float("nan")]), r"uav\[0\]\.start_lonlat\[2\]"),
        (lambda u: u.update(start_lonlat=[-84.0, 36.6, 10.0]), r"uav\[0\]\.start_lonlat: .* outside the map"),
        (lambda u: u.update(goal_lonlat=[10.0, 0.0, 10.0]), r"uav\[0\]\.goal_lonlat: "),
        (
            lambda u: u.update(start_lonlat=[-84.3, 36.6, 10.0], start=[0, 0, 0]),
            r"uav\[0\]: both start and start_lonlat",
        ),
    ],
)
def test_bad_lonlat_ends_are_one_error_naming_the_field(site, change, match):
    doc, tmp = site
    u = doc["uav"][0]
    if "start" in str(match) and "both" not in str(match):
        del u["start"]
    if "goal_lonlat" in str(match):
        del u["goal"]
    change(u)
    with pytest.raises(ue.ScenarioError, match=match):
        scenario_from_dict(doc, tmp)


def test_lonlat_without_a_georef_is_refused():
    doc = {
        "map": {"x": [0, 100], "y": [0, 100], "z": [0, 100]},
        "uav": [{"start_lonlat": [0, 0, 1], "goal": [9, 9, 50]}],
    }
    with pytest.raises(ue.ScenarioError, match=r"uav\[0\]\.start_lonlat: the scenario has no georeference"):
        scenario_from_dict(doc)


def test_missing_start_names_both_ways_of_giving_it(site):
    doc, tmp = site
    del doc["uav"][0]["start"]
    with pytest.raises(ue.ScenarioError, match=r"uav\[0\]\.start: missing; .*start_lonlat"):
        scenario_from_dict(doc, tmp)


@pytest.mark.parametrize(
    ("feats", "crs", "match"),
    [
        # world metres in a georeferenced scenario without a crs member: not a longitude, latitude
        (
            [_feature(SQUARE, 40.0)],
            None,
            r"threats\.buildings\[0\]\.footprint vertex: \(5000, 15000\) is not a longitude",
        ),
        ([_feature(SQUARE, 40.0)], "EPSG:32616", r"threats\.buildings crs: got 'EPSG:32616'"),
        ([_feature(SQUARE, 40.0)], {"type": "link", "properties": {"href": "x"}}, r"threats\.buildings crs: got"),
        (
            [_feature(SQUARE, 40.0)],
            {"type": "name", "properties": {"name": "nonsense"}},
            r"threats\.buildings crs: pyproj does not accept",
        ),
        # a geographic CRS other than WGS 84 is fine, but degrees must be degrees
        (
            [_feature(SQUARE, 40.0)],
            {"type": "name", "properties": {"name": "EPSG:4269"}},
            r"threats\.buildings\[0\]\.footprint vertex",
        ),
        # a geocentric CRS has no horizontal x, y
        (
            [_feature(SQUARE, 40.0)],
            {"type": "name", "properties": {"name": "EPSG:4978"}},
            r"neither geographic nor projected",
        ),
    ],
)
def test_bad_geojson_crs_or_coordinates_are_one_error(site, feats, crs, match):
    doc, tmp = site
    _write(tmp / "b.geojson", copy.deepcopy(feats), crs)
    doc["threats"]["buildings"] = "b.geojson"
    with pytest.raises(ue.ScenarioError, match=match):
        scenario_from_dict(doc, tmp)


def test_a_projected_footprint_that_crosses_itself_is_refused(real, site):
    doc, tmp = site
    bow = SQUARE[[0, 2, 1, 3]]  # a bow tie: valid in no frame
    _write(tmp / "b.geojson", [_feature(_lonlat(real, SQUARE), 40.0), _feature(_lonlat(real, bow), 40.0)])
    doc["threats"]["buildings"] = "b.geojson"
    with pytest.raises(ue.ScenarioError, match=r"threats\.buildings\[1\]\.footprint: invalid footprint"):
        scenario_from_dict(doc, tmp)


def test_without_a_georef_geojson_is_world_xy_and_a_crs_member_is_refused(tmp_path):
    doc = tomllib.loads((BUILTIN / "paper-single.toml").read_text())
    sq = np.array([[20.0, 60.0], [25.0, 60.0], [25.0, 66.0], [20.0, 66.0]])
    _write(tmp_path / "b.geojson", [_feature(sq, 10.0)])
    doc.setdefault("threats", {})["buildings"] = "b.geojson"
    sc = scenario_from_dict(doc, tmp_path)
    np.testing.assert_array_equal(sc.buildings.footprints[0][0], sq)  # as they are
    _write(tmp_path / "b.geojson", [_feature(sq, 10.0)], {"type": "name", "properties": {"name": "EPSG:4326"}})
    with pytest.raises(ue.ScenarioError, match=r"threats\.buildings crs: the file names the CRS 'EPSG:4326' but"):
        scenario_from_dict(doc, tmp_path)
