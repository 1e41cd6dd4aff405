"""Elevation rasters ([terrain] dem): the GeoTIFF path against the shipped real built-ins, the
projection's orientation against the source cells, the exact pass-through of a metric raster, nodata,
decimation, the TOML round trip, and one ScenarioError per bad input."""

from __future__ import annotations

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.scenario import fields
from uavplan_env.scenario.dem import read_dem
from uavplan_env.scenario.terrain import bilinear

rasterio = pytest.importorskip("rasterio")
pytest.importorskip("pyproj")
import jacksboro_dem  # noqa: E402  (scripts/: the script that makes the built-ins' grid)
from rasterio.transform import from_origin  # noqa: E402

REAL = ("jacksboro-single", "jacksboro-fleet")


@pytest.fixture(scope="module")
def jacksboro_tif(tmp_path_factory):
    return jacksboro_dem.write_geotiff(tmp_path_factory.mktemp("dem") / "jacksboro.tif")


def _tif(path, z, crs="EPSG:32616", transform=None, nodata=None, driver="GTiff"):
    z = np.asarray(z)
    transform = transform or from_origin(700_000.0, 4_000_000.0, 30.0, 30.0)
    kw = {} if crs is None else {"crs": crs}
    with rasterio.open(path, "w", driver=driver, width=z.shape[1], height=z.shape[0], count=1, dtype=z.dtype.name,
                       transform=transform, nodata=nodata, **kw) as dst:  # fmt: skip
        dst.write(z, 1)
    return str(path)


def _toml(tmp_path, terrain: str, uav: str = "start = [300.0, 300.0, 900.0]\ngoal = [2000.0, 2000.0, 900.0]") -> str:
    p = tmp_path / "site.toml"
    p.write_text(f'name = "site"\n[terrain]\n{terrain}\n[[uav]]\n{uav}\n')
    return str(p)


@pytest.mark.parametrize("name", REAL)
def test_the_geotiff_path_gives_the_ground_of_the_real_builtins(jacksboro_tif, name):
    dem = jacksboro_dem.project(jacksboro_tif)
    sc = ue.load_scenario(name)
    assert sc.units == "m" and sc.georef is not None and sc.georef.crs == dem.georef.crs == "EPSG:32616"
    np.testing.assert_allclose(sc.georef.origin, dem.georef.origin, rtol=0, atol=1e-6)
    assert sc.height_grid.extent == dem.grid.extent and sc.box[:2].tolist() == [
        list(dem.grid.extent[:2]),
        list(dem.grid.extent[2:]),
    ]
    # the shipped grid is the pipeline's float64 grid stored as float32: equal to float32 rounding
    np.testing.assert_allclose(sc.height_grid.z, dem.grid.z, rtol=2**-23, atol=0)
    assert np.abs(sc.height_grid.z - dem.grid.z).max() < 1e-4
    constant, slope = ue.scenario.geo.metric_penalty(sc.box)
    assert sc.penalty == constant and sc.penalty_slope == slope


def test_the_projected_ground_matches_the_source_cells_where_they_are(jacksboro_tif):
    # every source cell centre (longitude, latitude) -> world x, y: the grid's height there is the
    # cell's height up to resampling (a north-south or east-west flip would miss by hundreds of metres)
    import matplotlib.cbook as cbook

    src = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.asarray(src["elevation"], dtype=np.float64)
    rows, cols = np.mgrid[0 : z.shape[0], 0 : z.shape[1]]
    lon = float(src["xmin"]) + (cols + 0.5) * float(src["dx"])
    lat = float(src["ymin"]) - (rows + 0.5) * float(src["dy"])
    sc = ue.load_scenario("jacksboro-single")
    xyz = ue.from_lonlat(sc.georef, np.stack([lon, lat, z], axis=-1))
    x0, x1, y0, y1 = sc.height_grid.extent
    inside = (xyz[..., 0] >= x0) & (xyz[..., 0] <= x1) & (xyz[..., 1] >= y0) & (xyz[..., 1] <= y1)
    assert inside.mean() > 0.8
    diff = bilinear(xyz[..., 0], xyz[..., 1], sc.height_grid)[inside] - z[inside]
    assert (
        abs(diff.mean()) < 1.0
        and np.median(np.abs(diff)) < 8.0
        and np.corrcoef(bilinear(xyz[..., 0], xyz[..., 1], sc.height_grid)[inside], z[inside])[0, 1] > 0.99
    )
    flipped = bilinear(xyz[..., 0], y1 - xyz[..., 1], sc.height_grid)[inside] - z[inside]
    assert np.median(np.abs(flipped)) > 50.0


def test_a_metric_raster_passes_through_exactly(tmp_path):
    z = np.random.default_rng(0).uniform(100, 500, (40, 60)).astype(np.float32)
    dem = read_dem(_tif(tmp_path / "m.tif", z))
    np.testing.assert_array_equal(dem.grid.z, z[::-1].astype(np.float64))  # rows south to north
    assert dem.grid.extent == (0.0, 59 * 30.0, 0.0, 39 * 30.0) and dem.cell == 30.0
    # world (0, 0) is the south-west cell's centre
    assert dem.georef.origin == (700_015.0, 4_000_000.0 - 40 * 30.0 + 15.0) and dem.georef.crs == "EPSG:32616"
    window = read_dem(_tif(tmp_path / "m.tif", z), bounds=[700_300.0, 700_900.0, 3_999_100.0, 3_999_700.0])
    assert window.grid.z.shape == (20, 20)
    np.testing.assert_array_equal(window.grid.z, z[10:30, 10:30][::-1])


def test_nodata_is_refused_or_filled(tmp_path):
    z = np.full((30, 30), 200.0, dtype=np.float32)
    z[10:12, 10:12] = -9999.0
    path = _tif(tmp_path / "n.tif", z, nodata=-9999.0)
    with pytest.raises(ue.ScenarioError, match=r"terrain.dem: 4 of 900 cells .* nodata.*dem_nodata = 'fill'"):
        read_dem(path)
    filled = read_dem(path, nodata="fill")
    assert filled.filled == 4 and np.allclose(filled.grid.z, 200.0)
    with pytest.raises(ue.ScenarioError, match="every cell of the window"):
        read_dem(_tif(tmp_path / "all.tif", np.full((5, 5), -9999.0, np.float32), nodata=-9999.0), nodata="fill")


def test_the_grid_stays_within_the_limits(tmp_path, monkeypatch):
    z = np.random.default_rng(1).uniform(0, 100, (120, 100)).astype(np.float32)
    path = _tif(tmp_path / "big.tif", z)
    monkeypatch.setitem(fields.LIMITS, "grid_cells", 2000)  # the window is read decimated, then fitted
    dem = read_dem(path)
    assert dem.grid.z.size <= 2000 and dem.cell > 30.0
    monkeypatch.setitem(fields.LIMITS, "dem_cells", 100 * 119)  # the header alone refuses it
    with pytest.raises(
        ue.ScenarioError, match=r"100 x 120 cells; allowed: at most 11900 cells \(LIMITS\['dem_cells'\]\)"
    ):
        read_dem(path)


def test_a_dem_scenario_loads_in_metres_and_round_trips_as_a_grid(tmp_path):
    z = np.linspace(100, 400, 80 * 90, dtype=np.float32).reshape(80, 90)
    _tif(tmp_path / "area.tif", z)
    sc = ue.load_scenario(_toml(tmp_path, 'dem = "area.tif"'))
    assert sc.units == "m" and sc.georef.crs == "EPSG:32616" and sc.x_range == (0.0, 89 * 30.0)
    assert sc.z_range == (100.0, 900.0)  # lowest ground to 500 m above the highest, in 10 m
    assert (sc.penalty, sc.penalty_slope) == ue.scenario.geo.metric_penalty(sc.box)
    back = ue.load_scenario(ue.save_scenario(sc, tmp_path / "out" / "saved.toml"))
    assert back == sc and "dem" not in (tmp_path / "out" / "saved.toml").read_text()


def test_a_geographic_raster_is_projected_to_its_utm_zone_or_the_given_crs(jacksboro_tif):
    dem = read_dem(str(jacksboro_tif), bounds=[-84.3, -84.2, 36.5, 36.6])
    assert dem.georef.crs == "EPSG:32616" and 70 < dem.cell < 100 and dem.source_crs == "EPSG:4326"
    # about 9 km x 11 km less one cell on each side
    assert 8000 < dem.grid.extent[1] < 9000 and 10_000 < dem.grid.extent[3] < 11_100
    other = read_dem(str(jacksboro_tif), bounds=[-84.3, -84.2, 36.5, 36.6], crs="EPSG:32617", cell=200.0)
    assert other.georef.crs == "EPSG:32617" and other.cell == 200.0


def _bad_cases(tmp_path, tif):
    text = tmp_path / "text.tif"
    text.write_text("not a raster\n")
    png = _tif(tmp_path / "r.png", np.zeros((8, 8), np.uint8), driver="PNG")
    nocrs = _tif(tmp_path / "nocrs.tif", np.zeros((8, 8), np.float32), crs=None)
    nodata = _tif(tmp_path / "nd.tif", np.full((8, 8), -1.0, np.float32), nodata=-1.0)
    return [
        (f'dem = "{text}"', r"terrain.dem: .*not a readable raster"),
        (f'dem = "{png}"', r"terrain.dem: .*PNG raster, not a GeoTIFF"),
        (f'dem = "{nocrs}"', r"terrain.dem: .*has no CRS"),
        (f'dem = "{tmp_path}/missing.tif"', r"terrain.dem: cannot read"),
        (f'dem = "{tmp_path}"', r"terrain.dem: .*not a regular file"),
        (f'dem = "{nodata}"\ndem_nodata = "fill"', r"terrain.dem: every cell of the window"),
        (f'dem = "{tif}"\ndem_bounds = [-85.0, -84.2, 36.5, 36.6]', r"terrain.dem_bounds: .* is outside the raster"),
        (f'dem = "{tif}"\ndem_bounds = [-84.2, -84.3, 36.5, 36.6]', r"terrain.dem_bounds: min must be < max"),
        (f'dem = "{tif}"\ndem_bounds = [-84.2, -84.1999, 36.5, 36.6]', r"terrain.dem_bounds: the window holds"),
        (f'dem = "{tif}"\ndem_bounds = "all"', r"terrain.dem_bounds: expected \[x0, x1, y0, y1\]"),
        (f'dem = "{tif}"\ndem_nodata = "zero"', r"terrain.dem_nodata: got 'zero'; allowed: 'refuse' \| 'fill'"),
        (f'dem = "{tif}"\ndem_crs = "EPSG:4326"', r"terrain.dem_crs: .*not a projected CRS"),
        (f'dem = "{tif}"\ndem_cell = -5.0', r"terrain.dem_cell.*out of range"),
        (f'dem = "{tif}"\ndem_cell = 1e6', r"terrain.dem_cell: a cell of 1e\+06 m leaves"),
        ("dem = 5", r"terrain.dem: expected a GeoTIFF path string"),
        (
            'dem_bounds = [0, 1, 0, 1]\ngrid = "g.npy"\ngrid_extent = [0, 1, 0, 1]',
            r"terrain.dem_bounds: given without terrain.dem",
        ),
        (f'dem = "{tif}"\ngrid = "g.npy"\ngrid_extent = [0, 1, 0, 1]', r"terrain.dem and terrain.grid: give one"),
    ]


def test_every_bad_raster_input_is_one_scenario_error(tmp_path, jacksboro_tif):
    for terrain, match in _bad_cases(tmp_path, jacksboro_tif):
        with pytest.raises(ue.ScenarioError, match=match):
            ue.load_scenario(_toml(tmp_path, terrain))


def test_a_start_below_the_raster_ground_and_conflicting_map_keys_are_refused(tmp_path, jacksboro_tif):
    terrain = f'dem = "{jacksboro_tif}"\ndem_cell = 300.0'
    below = "start = [2500.0, 15500.0, 300.0]\ngoal = [27000.0, 21000.0, 600.0]"  # the valley floor is at ~440 m
    with pytest.raises(ue.ScenarioError, match=r"starts\[0\] .*is below the terrain"):
        ue.load_scenario(_toml(tmp_path, terrain, below))
    ok = "start = [2500.0, 15500.0, 600.0]\ngoal = [27000.0, 21000.0, 600.0]"
    p = tmp_path / "m.toml"
    for extra, match in [
        ('[map]\nunits = "unit"\n', r"map.units: 'unit' with terrain.dem"),
        ('[map.georef]\ncrs = "EPSG:32616"\norigin = [0, 0]\n', r"map.georef: given with terrain.dem"),
        ("[penalty]\nconstant = 1e4\n", r"penalty \(TOML penalty.constant\): 10000 is not above"),
    ]:
        p.write_text(f"{extra}[terrain]\n{terrain}\n[[uav]]\n{ok}\n")
        with pytest.raises(ue.ScenarioError, match=match):
            ue.load_scenario(p)


def test_the_real_ground_is_drawn_hill_shaded_from_the_north_west():
    # LightSource lights slopes facing its sun (azimuth 315: north-west) brighter than slopes facing away
    from uavplan_env.render.static import _shade, terrain_mesh

    sc = ue.load_scenario("jacksboro-single")
    X, Y, Z = terrain_mesh(sc, 200)
    rgba = _shade(sc, Z)
    assert rgba.shape == (*Z.shape, 4)
    dzdy, dzdx = np.gradient(Z, Y[:, 0], X[0])
    toward_sun = dzdx - dzdy  # normal (-dz/dx, -dz/dy, 1) . (west, north): ground falling to the north-west faces it
    light = rgba[..., :3].mean(axis=-1)
    steep = np.hypot(dzdx, dzdy) > 0.1
    assert np.corrcoef(toward_sun[steep], light[steep])[0, 1] > 0.3
