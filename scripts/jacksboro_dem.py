"""Make the terrain of the real built-ins (jacksboro-single, jacksboro-fleet) from matplotlib's sample DEM.

matplotlib ships ``mpl-data/sample_data/jacksboro_fault_dem.npz``: a 3-arc-second elevation model
(344 x 403 cells, heights in metres, int16) of the Jacksboro fault, Tennessee, longitude
-84.41375 to -84.07792, latitude 36.44625 to 36.73292. Its fields: ``elevation`` (rows from north
to south, columns from west to east), ``xmin``/``xmax`` (the west and east edges), ``ymin`` (the
*north* edge, the first row's: matplotlib's own example lays rows out from ``ymin`` to ``ymax``)
and ``ymax`` (the south edge), ``dx``/``dy`` (the cell size, degrees).

This script writes that model into a GeoTIFF (EPSG:4326, north-up) with rasterio and reads it back
through the same pipeline as ``[terrain] dem`` (``uavplan_env.scenario.dem.read_dem``: projected to
the UTM zone of its centre, 16 N, on 100 m cells), then stores the projected grid as float32 in
``uavplan_env/scenario/builtin/jacksboro.grid.npy`` and prints the ``grid_extent`` and
``[map.georef]`` the built-in TOMLs hold. tests/test_dem.py checks that the GeoTIFF path gives that
ground again. Run from the repository root (needs the ``geo`` extra):

    .venv/bin/python scripts/jacksboro_dem.py            # writes the .npy, prints the TOML lines
    .venv/bin/python scripts/jacksboro_dem.py --tif out/jacksboro.tif   # also keep the GeoTIFF
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

#: the built-ins' grid spacing (metres): ~1.2x the model's 74 m x 93 m cells, 89 k nodes, 0.36 MB
CELL = 100.0
OUT = Path(__file__).resolve().parent.parent / "uavplan_env" / "scenario" / "builtin" / "jacksboro.grid.npy"


def write_geotiff(path: str | Path) -> Path:
    """matplotlib's Jacksboro model as a north-up EPSG:4326 GeoTIFF of int16 metres at ``path``."""
    import matplotlib.cbook as cbook
    import rasterio
    from rasterio.transform import from_origin

    dem = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.asarray(dem["elevation"])
    west, north = float(dem["xmin"]), float(dem["ymin"])  # ymin is the first (north) row's edge
    transform = from_origin(west, north, float(dem["dx"]), float(dem["dy"]))
    profile = dict(driver="GTiff", width=z.shape[1], height=z.shape[0], count=1, dtype=z.dtype.name)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with rasterio.open(path, "w", crs="EPSG:4326", transform=transform, **profile) as dst:
        dst.write(z, 1)
    return Path(path)


def project(tif: str | Path):
    """The GeoTIFF through the scenario's raster pipeline: a ``Dem`` on ``CELL`` metre cells."""
    from uavplan_env.scenario.dem import read_dem

    return read_dem(str(tif), cell=CELL)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tif", help="also keep the GeoTIFF at this path")
    ap.add_argument("--out", default=str(OUT), help=f"the .npy to write (default {OUT})")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tif = write_geotiff(args.tif or Path(tmp) / "jacksboro.tif")
        dem = project(tif)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    np.save(args.out, dem.grid.z.astype(np.float32))
    z = dem.grid.z
    print(
        f"wrote {args.out}: {z.shape[1]} x {z.shape[0]} nodes, {dem.cell:g} m, heights {z.min():.1f}..{z.max():.1f} m"
    )
    print(f"grid_extent = {list(dem.grid.extent)}")
    print(f'[map.georef]\ncrs = "{dem.georef.crs}"\norigin = {list(dem.georef.origin)}')


if __name__ == "__main__":
    main()
