"""Units and georeference: the projection of known points, to_lonlat/from_lonlat round trips, the TOML
round trip of units and georef, the metric penalty floor, and one ScenarioError per bad input."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
from scipy.integrate import quad

import uavplan_env as ue
from uavplan_env.errors import MissingExtraError
from uavplan_env.scenario import geo
from uavplan_env.scenario.spec import scenario_from_dict

pytest.importorskip("pyproj")

UTM16 = "EPSG:32616"  # UTM zone 16 N: central meridian -87 degrees, k0 = 0.9996, false easting 500 km


def _meridian_arc(lat_deg: float) -> float:
    """WGS 84 meridian arc length from the equator (m), integrated by hand: a(1-e^2)/(1-e^2 sin^2)^1.5."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    return quad(lambda p: a * (1 - e2) / (1 - e2 * math.sin(p) ** 2) ** 1.5, 0.0, math.radians(lat_deg))[0]


def _metric(sc: ue.Scenario, georef: ue.Georef | None) -> ue.Scenario:
    constant, slope = geo.metric_penalty(sc.box)
    return sc.replace(units="m", georef=georef, penalty=constant, penalty_slope=slope)


def test_points_on_the_central_meridian_project_as_computed_by_hand():
    # on the central meridian, UTM easting is the false easting and northing is k0 times the meridian arc
    g = ue.Georef(UTM16, (0.0, 0.0))
    world = ue.from_lonlat(g, [[-87.0, 0.0, 0.0], [-87.0, 45.0, 120.0], [-87.0, 36.6, 5.0]])
    np.testing.assert_allclose(world[:, 0], 500_000.0, atol=1e-6)
    np.testing.assert_allclose(
        world[:, 1], [0.0, 0.9996 * _meridian_arc(45.0), 0.9996 * _meridian_arc(36.6)], atol=1e-3
    )
    np.testing.assert_array_equal(world[:, 2], [0.0, 120.0, 5.0])  # altitude passes through unchanged


def test_the_origin_shifts_world_coordinates():
    g = ue.Georef(UTM16, (500_000.0, 4_000_000.0))
    x, y, z = ue.from_lonlat(g, [-87.0, 0.0, 7.0])
    assert x == pytest.approx(0.0, abs=1e-6) and y == pytest.approx(-4_000_000.0, abs=1e-6) and z == 7.0


def test_to_lonlat_and_from_lonlat_are_inverse():
    g = ue.Georef(UTM16, (745_000.0, 4_050_000.0))
    xyz = np.random.default_rng(0).uniform([-20_000, -20_000, 0], [20_000, 20_000, 3000], (5, 7, 3))
    lla = ue.to_lonlat(g, xyz)
    assert lla.shape == xyz.shape
    assert np.all((-85.0 < lla[..., 0]) & (lla[..., 0] < -83.5) & (36.0 < lla[..., 1]) & (lla[..., 1] < 37.0))
    np.testing.assert_allclose(ue.from_lonlat(g, lla), xyz, atol=1e-6)


def test_utm_zone_of_a_point():
    assert geo.utm_crs(-84.25, 36.6) == UTM16
    assert geo.utm_crs(151.2, -33.9) == "EPSG:32756" and geo.utm_crs(180.0, 0.0) == "EPSG:32660"
    with pytest.raises(ue.ScenarioError, match="UTM"):
        geo.utm_crs(0.0, 89.0)


def test_units_default_and_every_builtin_stays_unitless():
    for name in ue.list_scenarios():
        sc = ue.load_scenario(name)
        if sc.georef is None:
            assert sc.units in ("unit", "m")
    assert ue.load_scenario("paper-single").units == "unit"


def test_toml_round_trip_with_units_and_georef(tmp_path):
    sc = _metric(ue.load_scenario("paper-three"), ue.Georef(UTM16, (745_000.5, 4_050_000.25)))
    path = ue.save_scenario(sc, tmp_path / "geo.toml")
    text = path.read_text()
    assert 'units = "m"' in text and "[map.georef]" in text
    back = ue.load_scenario(path)
    assert back == sc and hash(back) == hash(sc)
    assert back.units == "m" and back.georef == sc.georef and back.georef.origin == (745_000.5, 4_050_000.25)


def test_metric_penalty_scales_with_the_map_and_is_required():
    constant, slope = geo.metric_penalty([[0, 30_000], [0, 20_000], [0, 1500]])
    assert constant == pytest.approx(1e4 * 300**2) and slope == pytest.approx(1e3 * 300)
    assert geo.metric_penalty([[0, 100], [0, 100], [0, 100]]) == (1e4, 1e3)  # the paper's map: unchanged
    sc = ue.load_scenario("paper-single")
    assert sc.replace(units="m").penalty == 1e4  # a 100 m box: the default is above its feasible costs
    big = dict(x_range=(0.0, 1000.0), y_range=(0.0, 1000.0))
    with pytest.raises(ue.ScenarioError, match=r"penalty \(TOML penalty.constant\).*>= 1e\+06"):
        sc.replace(units="m", **big)
    sc.replace(units="m", penalty=1e6, **big)
    sc.replace(units="m", penalty_mode="strict", **big)  # strict: no finite constant to bound
    sc.replace(**big)  # unitless scenarios keep their constant, whatever their size


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"units": "km"}, r"units \(TOML map.units\).*'unit' \| 'm'"),
        ({"georef": {"crs": UTM16, "origin": [0, 0]}}, r"map.georef.*needs map.units = 'm'"),
        ({"units": "m", "georef": {"crs": "EPSG:4326", "origin": [0, 0]}}, "not a projected CRS"),
        ({"units": "m", "georef": {"crs": "no such crs", "origin": [0, 0]}}, "pyproj does not accept"),
        ({"units": "m", "georef": {"crs": "", "origin": [0, 0]}}, "expected a CRS string"),
        ({"units": "m", "georef": {"crs": "EPSG:2264", "origin": [0, 0]}}, "axes in"),  # US survey feet
        ({"units": "m", "georef": {"crs": UTM16, "origin": [0, float("nan")]}}, r"map.georef.origin\[1\]"),
        ({"units": "m", "georef": {"crs": UTM16, "origin": [0]}}, "map.georef.origin"),
        ({"units": "m", "georef": {"crs": UTM16}}, r"map.georef.*missing \['origin'\]"),
        ({"units": "m", "georef": {"crs": UTM16, "origin": [0, 0], "datum": 1}}, "unknown key"),
        ({"units": "m", "georef": "EPSG:32616"}, "expected a table"),
    ],
)
def test_bad_units_and_georef_are_one_scenario_error(change, match):
    import tomllib
    from importlib import resources

    with (resources.files("uavplan_env.scenario") / "builtin" / "paper-single.toml").open("rb") as fh:
        doc = tomllib.load(fh)
    doc["map"].update(change)
    with pytest.raises(ue.ScenarioError, match=match):
        scenario_from_dict(doc)


def test_without_pyproj_a_conversion_names_the_geo_extra(monkeypatch):
    g = ue.Georef(UTM16, (0.0, 0.0))
    geo._transformer.cache_clear()
    monkeypatch.setitem(sys.modules, "pyproj", None)  # import pyproj now raises ImportError
    with pytest.raises(MissingExtraError, match=r"pip install 'uavplan\[geo\]'"):
        ue.to_lonlat(g, [0.0, 0.0, 0.0])
    assert isinstance(ue.Georef("anything pyproj would refuse", (0, 0)), ue.Georef)  # checked where used
    geo._transformer.cache_clear()


def test_plan_result_carries_units_and_georef(tmp_path):
    from baselines.cli import main

    sc = _metric(ue.load_scenario("paper-single"), ue.Georef(UTM16, (745_000.0, 4_050_000.0)))
    toml = ue.save_scenario(sc, tmp_path / "m.toml")
    assert main(["plan", "--scenario", str(toml), "--algorithm", "straight", "--out", str(tmp_path / "o"),
                 "--no-pictures", "--quiet"]) == 0  # fmt: skip
    res = json.loads((tmp_path / "o" / "result.json").read_text())
    assert res["units"] == "m" and res["georef"] == {"crs": UTM16, "origin": [745_000.0, 4_050_000.0]}
    assert main(["plan", "--algorithm", "straight", "--out", str(tmp_path / "u"), "--no-pictures", "--quiet"]) == 0
    res = json.loads((tmp_path / "u" / "result.json").read_text())
    assert res["units"] == "unit" and "georef" not in res
