"""``uavplan scenario from-dem``: a scenario from a GeoTIFF made from the shipped model, planned on at
once; every user mistake is one stderr line and exit status 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

import uavplan_env as ue
from baselines.cli import UsageExit, main

pytest.importorskip("rasterio")
import jacksboro_dem  # noqa: E402  (scripts/)

START, GOAL = "-84.38,36.59,100", "-84.11,36.64,120"


@pytest.fixture(scope="module")
def tif(tmp_path_factory):
    # a folder that does not exist yet: the script makes it (docs/cli.md's fresh-clone commands)
    return str(jacksboro_dem.write_geotiff(tmp_path_factory.mktemp("dem") / "new" / "area.tif"))


def test_from_dem_then_plan(tif, tmp_path, capsys):
    out = tmp_path / "site" / "site.toml"
    argv = ["scenario", "from-dem", tif, f"--start={START}", f"--goal={GOAL}", "--cell", "200", "--clearance", "40"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out and (tmp_path / "site" / "site.grid.npy").exists()
    sc = ue.load_scenario(out)
    assert sc.units == "m" and sc.georef.crs == "EPSG:32616" and sc.min_clearance == 40.0
    # the ends are where they were given: back to longitude, latitude, and 100 / 120 m above the ground
    pts = np.concatenate([sc.starts, sc.goals])
    np.testing.assert_allclose(ue.to_lonlat(sc.georef, pts)[:, :2], [[-84.38, 36.59], [-84.11, 36.64]], atol=1e-9)
    agl = pts[:, 2] - ue.Terrain.from_scenario(sc).height(pts[:, 0], pts[:, 1])
    np.testing.assert_allclose(agl, [100.0, 120.0], atol=1e-9)
    # samples about one cell apart along 1.5 times the straight route; the metric penalty
    trip = float(np.linalg.norm(sc.goals[0] - sc.starts[0]))
    assert sc.n_samples == int(np.ceil(1.5 * trip / 200.0)) + 1
    assert (sc.penalty, sc.penalty_slope) == ue.scenario.geo.metric_penalty(sc.box)
    assert (
        main(["plan", "--scenario", str(out), "--algorithm", "straight", "--out", str(tmp_path / "p"), "--quiet"]) == 0
    )
    res = json.loads((tmp_path / "p" / "result.json").read_text())
    assert res["units"] == "m" and res["georef"]["crs"] == "EPSG:32616" and np.isfinite(res["total_cost"])
    assert (tmp_path / "p" / "top.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ([f"--start={START}", "--out", "x.toml"], "--goal"),  # argparse: required
        ([f"--start={START}", f"--goal={GOAL}", f"--goal={GOAL}", "--out", "x.toml"], "one goal per start"),
        (
            ["--start=-84.38,36.59", f"--goal={GOAL}", "--out", "x.toml"],
            "--start: got '-84.38,36.59'; allowed: LON,LAT,AGL",
        ),
        (["--start=-84.38,36.59,-5", f"--goal={GOAL}", "--out", "x.toml"], "AGL >= 0"),
        (["--start=-85.5,36.59,100", f"--goal={GOAL}", "--out", "x.toml"], "--start 1 .*outside the raster's window"),
        (
            [f"--start={START}", f"--goal={GOAL}", "--out", "x.txt"],
            "--out: got 'x.txt'; allowed: a path ending in .toml",
        ),
        ([f"--start={START}", f"--goal={GOAL}", "--cell", "0", "--out", "x.toml"], "--cell: got '0'"),
        ([f"--start={START}", f"--goal={GOAL}", "--nodata", "zero", "--out", "x.toml"], "terrain.dem_nodata"),
        ([f"--start={START}", f"--goal={GOAL}", "--crs", "EPSG:4326", "--out", "x.toml"], "not a projected CRS"),
        (
            [f"--start={START}", f"--goal={GOAL}", "--bounds=-84.5,-84.2,36.5,36.6", "--out", "x.toml"],
            "outside the raster",
        ),
        (
            [f"--start={START}", "--goal=-84.11,36.64,1", "--clearance", "50", "--out", "x.toml"],
            r"goals\[0\].*too close",
        ),
    ],
)
def test_user_mistakes_are_one_line_and_exit_2(tif, tmp_path, capsys, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    with pytest.raises((UsageExit, SystemExit)) as info:
        main(["scenario", "from-dem", tif, *args])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    import re

    assert re.search(match, err), err
    assert not (tmp_path / "x.toml").exists()


def test_a_file_that_is_not_a_geotiff(tmp_path, capsys):
    bad = tmp_path / "area.tif"
    bad.write_text("hello\n")
    with pytest.raises(SystemExit):
        main(
            ["scenario", "from-dem", str(bad), f"--start={START}", f"--goal={GOAL}", "--out", str(tmp_path / "s.toml")]
        )
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "terrain.dem" in err and "not a readable raster" in err
