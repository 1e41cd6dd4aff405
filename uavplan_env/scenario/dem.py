"""Elevation rasters: a GeoTIFF read into a metric height grid with its georeference.

:func:`read_dem` turns a GeoTIFF of ground heights (metres) into what a scenario holds: a
:class:`~uavplan_env.scenario.terrain.HeightGrid` in metres over world x, y and the
:class:`~uavplan_env.scenario.geo.Georef` placing it on the earth. The steps, each checked before
the next and each bad input one :class:`ScenarioError` naming the TOML key (``terrain.dem*``):

1. the file: a regular file of at most ``LIMITS["dem_bytes"]``, a GeoTIFF (rasterio's ``GTiff``
   driver), with a CRS, whose header holds at most ``LIMITS["dem_cells"]`` cells (read from the
   header before any data);
2. the window ``bounds = [x0, x1, y0, y1]`` in the raster's own CRS (longitude and latitude for a
   geographic raster; default the whole raster), inside the raster, at least 2 x 2 cells;
   a window above ``LIMITS["grid_cells"]`` cells is read decimated (rasterio's ``average``
   resampling at read time), so no more than that many cells are ever held;
3. nodata (the raster's nodata value, or NaN): ``nodata = "refuse"`` (default) refuses a window with
   any, ``"fill"`` fills them by inverse-distance interpolation (``rasterio.fill.fillnodata``); an
   all-nodata window is refused either way;
4. the frame: a geographic raster (or one whose axes are not metres) is projected to the UTM zone of
   the window's centre (:func:`~uavplan_env.scenario.geo.utm_crs`), or to ``crs`` when given (a
   projected CRS in metres), by ``rasterio.warp.reproject`` (bilinear) onto square cells of ``cell``
   metres (default: the raster's own resolution there), cropped to the largest axis-aligned
   rectangle inside the window's footprint less one source cell, so every node lies on the raster;
   a raster already in metres in the target CRS at its own resolution is used as it is;
5. the grid: at most ``LIMITS["grid_cells"]`` nodes (the cell grows until it fits), world x = 0,
   y = 0 at the first node (``Georef.origin``, the south-west node), rows south to north.

rasterio (the ``geo`` extra) is imported only here; without it one :class:`MissingExtraError`
names ``pip install 'uavplan[geo]'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavplan_env.errors import MissingExtraError
from uavplan_env.scenario.fields import (
    LIMITS,
    MAX_ABS,
    ScenarioError,
    as_choice,
    as_float,
    check_regular_file,
    field_error,
    is_sequence,
    shorten,
)
from uavplan_env.scenario.geo import GEO_EXTRA, Georef, check_crs, utm_crs
from uavplan_env.scenario.terrain import HeightGrid

__all__ = ["HEADROOM", "NODATA", "Dem", "read_dem", "samples_for"]

#: what to do with nodata cells in the window: refuse the raster, or fill them
NODATA = ("refuse", "fill")
_KEY = "terrain.dem"
#: metres of map above the highest ground of a raster scenario whose document gives no [map] z
HEADROOM = 500.0


@dataclass(frozen=True, eq=False)
class Dem:
    """A raster read by :func:`read_dem`: ``grid`` (heights in metres over world x, y in metres,
    extent ``(0, (nx-1)*cell, 0, (ny-1)*cell)``), ``georef`` (the target CRS and the projected
    position of world (0, 0)), ``cell`` (metres between nodes), ``source_crs`` (the raster's CRS as
    text) and ``filled`` (how many nodata cells were filled)."""

    grid: HeightGrid
    georef: Georef
    cell: float
    source_crs: str
    filled: int

    def fields(self) -> dict[str, Any]:
        """The Scenario fields the raster sets: ``height_grid``, ``georef``, ``units`` ("m") and the
        map box where a document gives none: x, y the grid's extent, z from the lowest ground to
        :data:`HEADROOM` above the highest, in whole 10 m."""
        g = self.grid
        lo, hi = float(g.z.min()), float(g.z.max())
        return {
            "height_grid": g,
            "georef": self.georef,
            "units": "m",
            "x_range": g.extent[:2],
            "y_range": g.extent[2:],
            "z_range": (10.0 * math.floor(lo / 10.0), 10.0 * math.ceil((hi + HEADROOM) / 10.0)),
        }


def samples_for(length: float, cell: float, lo: int = 100, hi: int = 10_000) -> int:
    """Samples that put the cost's sample spacing at about one grid ``cell`` along a route of
    ``length`` metres times 1.5 (planned routes are longer than straight ones), within [lo, hi]:
    terrain is checked at the samples only."""
    return int(min(hi, max(lo, math.ceil(1.5 * length / cell) + 1)))


def _rasterio() -> Any:
    try:
        import rasterio
        import rasterio.enums
        import rasterio.fill
        import rasterio.warp
        import rasterio.windows
    except ImportError:
        raise MissingExtraError(
            f"{_KEY}: reading a GeoTIFF needs rasterio, an optional dependency: {GEO_EXTRA}"
        ) from None
    return rasterio


def _bounds(value: Any, raster: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """The window [x0, x1, y0, y1] (raster CRS), checked inside the raster ``raster`` (same order)."""
    name = "terrain.dem_bounds"
    inside = f"[x0, x1, y0, y1] with x0 < x1, y0 < y1, inside the raster's [{', '.join(f'{v:.10g}' for v in raster)}]"
    if not is_sequence(value) or len(value) != 4:
        raise field_error(name, f"expected [x0, x1, y0, y1], got {shorten(value)}", inside)
    b = tuple(as_float(f"{name}[{i}]", v, -MAX_ABS, MAX_ABS, allowed=inside) for i, v in enumerate(value))
    if not (b[0] < b[1] and b[2] < b[3]):
        raise field_error(name, f"min must be < max, got {list(b)}", inside)
    tol = 1e-9 * max(1.0, *map(abs, raster))
    if b[0] < raster[0] - tol or b[1] > raster[1] + tol or b[2] < raster[2] - tol or b[3] > raster[3] + tol:
        raise field_error(name, f"{list(b)} is outside the raster", inside)
    return (b[0], b[1], b[2], b[3])


def read_dem(
    path: str,
    bounds: Any = None,
    crs: Any = None,
    nodata: str = "refuse",
    cell: Any = None,
) -> Dem:
    """The GeoTIFF ``path`` as a metric :class:`Dem` (module docstring: the steps and their checks).

    ``bounds``: [x0, x1, y0, y1] in the raster's CRS (None: the whole raster); ``crs``: the target
    projected CRS in metres (None: the raster's own if metric, else the UTM zone of the window's
    centre); ``nodata``: "refuse" | "fill"; ``cell``: metres between grid nodes (None: the raster's
    resolution). Needs rasterio and pyproj (the ``geo`` extra).
    """
    nodata = as_choice("terrain.dem_nodata", nodata, NODATA)
    if cell is not None:
        cell = as_float("terrain.dem_cell", cell, 0.0, MAX_ABS, lo_open=True)
    if not isinstance(path, str) or not path or "\0" in path:
        raise field_error(_KEY, f"expected a GeoTIFF path, got {shorten(path)}", "a path to a GeoTIFF (.tif)")
    check_regular_file(_KEY, path, LIMITS["dem_bytes"])  # kind and size before rasterio opens it
    rio = _rasterio()
    allowed = "a readable GeoTIFF of ground heights in metres with a CRS"
    try:
        src = rio.open(path)
    except (rio.errors.RasterioIOError, rio.errors.RasterioError) as exc:
        raise field_error(_KEY, f"{path!r} is not a readable raster ({shorten(str(exc), 120)})", allowed) from None
    with src:
        if src.driver != "GTiff":
            raise field_error(_KEY, f"{path!r} is a {src.driver} raster, not a GeoTIFF", allowed)
        if src.crs is None:
            raise field_error(_KEY, f"{path!r} has no CRS (no georeference)", allowed)
        cells = int(src.width) * int(src.height)
        if cells > LIMITS["dem_cells"]:  # from the header: no data read yet
            raise field_error(
                _KEY,
                f"{path!r} is {src.width} x {src.height} cells",
                f"at most {LIMITS['dem_cells']} cells (LIMITS['dem_cells']); crop it first (gdal_translate -projwin)",
            )
        if src.count < 1 or min(src.width, src.height) < 2:
            raise field_error(_KEY, f"{path!r} has {src.count} bands of {src.width} x {src.height}", allowed)
        if src.transform.b != 0 or src.transform.d != 0:
            raise field_error(
                _KEY, f"{path!r} is rotated or sheared (its transform {tuple(src.transform)[:6]})", allowed
            )
        left, bottom, right, top = src.bounds
        raster = (min(left, right), max(left, right), min(bottom, top), max(bottom, top))
        x0, x1, y0, y1 = raster if bounds is None else _bounds(bounds, raster)
        window = rio.windows.from_bounds(x0, y0, x1, y1, transform=src.transform)
        window = window.round_offsets(op="floor").round_lengths(op="ceil")
        w, h = int(window.width), int(window.height)
        if min(w, h) >= 2:  # inside the raster: clip the rounding outwards to its edges
            window = window.intersection(rio.windows.Window(0, 0, src.width, src.height))
            w, h = int(window.width), int(window.height)
        if min(w, h) < 2:
            raise field_error(
                "terrain.dem_bounds", f"the window holds {w} x {h} cells", "a window of at least 2 x 2 cells"
            )
        scale = max(1.0, math.sqrt(w * h / LIMITS["grid_cells"]))  # decimate at read: never more than the limit
        out_w, out_h = max(2, int(w / scale)), max(2, int(h / scale))
        data = src.read(
            1, window=window, out_shape=(out_h, out_w), masked=True, resampling=rio.enums.Resampling.average
        )
        transform = src.window_transform(window) @ rio.Affine.scale(w / out_w, h / out_h)
        src_crs = src.crs
    z = np.ma.filled(data.astype(np.float64), np.nan)
    bad = ~np.isfinite(z)
    n_bad = int(bad.sum())
    if n_bad == z.size:
        raise field_error(_KEY, f"every cell of the window ({z.shape[1]} x {z.shape[0]}) is nodata", allowed)
    if n_bad and nodata == "refuse":
        raise field_error(
            _KEY,
            f"{n_bad} of {z.size} cells of the window are nodata",
            "a window without nodata, or terrain.dem_nodata = 'fill' to interpolate them",
        )
    if n_bad:
        z = rio.fill.fillnodata(np.where(bad, 0.0, z), mask=(~bad).astype(np.uint8), max_search_distance=max(z.shape))
        if not np.all(np.isfinite(z)):  # fillnodata leaves a cell unfilled only past its search distance
            raise field_error(
                _KEY, "nodata cells could not be filled", "a window whose nodata cells have valid neighbours"
            )
    if float(np.abs(z).max()) > MAX_ABS:
        raise field_error(_KEY, f"a height is too large ({float(np.abs(z).max()):.3g})", f"|height| <= {MAX_ABS:g}")
    target = _target_crs(crs, src_crs, transform, z.shape)
    grid, origin, step = _to_grid(rio, z, transform, src_crs, target, cell)
    return Dem(grid, Georef(target, origin), step, src_crs.to_string(), n_bad)


def _apply(t: Any, col: Any, row: Any) -> tuple[Any, Any]:
    """The raster position (col, row) -> (x, y) in its CRS by the affine transform ``t``."""
    return t.a * col + t.b * row + t.c, t.d * col + t.e * row + t.f


def _target_crs(crs: Any, src_crs: Any, transform: Any, shape: tuple[int, int]) -> str:
    """The target CRS as text: ``crs`` (checked), the raster's own when metric, else its centre's UTM zone."""
    import pyproj

    if crs is not None:
        if not isinstance(crs, str):
            raise field_error("terrain.dem_crs", f"expected a CRS string, got {shorten(crs)}", "e.g. 'EPSG:32616'")
        check_crs("terrain.dem_crs", crs)
        return crs
    own = pyproj.CRS.from_user_input(src_crs.to_wkt())
    if own.is_projected and {a.unit_name for a in own.axis_info[:2]} <= {"metre", "meter"}:
        epsg = own.to_epsg()
        return f"EPSG:{epsg}" if epsg else own.to_wkt()
    cx, cy = _apply(transform, shape[1] / 2.0, shape[0] / 2.0)
    lon, lat = pyproj.Transformer.from_crs(own, 4326, always_xy=True).transform(cx, cy)
    return utm_crs(float(lon), float(lat))


def _to_grid(
    rio: Any, z: np.ndarray, transform: Any, src_crs: Any, target: str, cell: float | None
) -> tuple[HeightGrid, tuple[float, float], float]:
    """Resample the (rows north to south) raster ``z`` onto a south-to-north metric grid."""
    import pyproj

    dst_crs = rio.crs.CRS.from_user_input(target)
    ny, nx = z.shape
    same = pyproj.CRS.from_user_input(src_crs.to_wkt()) == pyproj.CRS.from_user_input(target)
    own_cell = abs(transform.a) if same and math.isclose(abs(transform.a), abs(transform.e), rel_tol=1e-9) else None
    if own_cell is not None and (cell is None or cell == own_cell) and nx * ny <= LIMITS["grid_cells"]:
        # already metric, square cells, in the target CRS: the pixel centres are the nodes, exactly
        west, north = _apply(transform, 0.5, 0.5)
        origin = (float(west), float(north - (ny - 1) * own_cell))
        grid = HeightGrid(z[::-1].copy(), (0.0, (nx - 1) * own_cell, 0.0, (ny - 1) * own_cell))
        return grid, origin, own_cell
    # the window's footprint in the target CRS: its four edges, densified, and the rectangle inside
    t = np.linspace(0.0, 1.0, 257)
    edges = {
        "west": (np.zeros_like(t), t * ny),
        "east": (np.full_like(t, nx), t * ny),
        "south": (t * nx, np.full_like(t, ny)),
        "north": (t * nx, np.zeros_like(t)),
    }
    to_dst = pyproj.Transformer.from_crs(src_crs.to_wkt(), target, always_xy=True)
    px: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for k, (c, r) in edges.items():
        xs, ys = _apply(transform, c, r)
        ex, ey = to_dst.transform(np.asarray(xs), np.asarray(ys))
        px[k] = (np.asarray(ex), np.asarray(ey))
    # one source cell's size in metres, at the window's centre: the default cell and the inset
    cx, cy = _apply(transform, nx / 2.0, ny / 2.0)
    (ax, bx), (ay, by) = to_dst.transform([cx, cx + transform.a], [cy, cy])
    src_cell_x = math.hypot(bx - ax, by - ay)
    (ax, bx), (ay, by) = to_dst.transform([cx, cx], [cy, cy + transform.e])
    src_cell_y = math.hypot(bx - ax, by - ay)
    inset = max(src_cell_x, src_cell_y)
    west = float(px["west"][0].max()) + inset
    east = float(px["east"][0].min()) - inset
    south = float(px["south"][1].max()) + inset
    north = float(px["north"][1].min()) - inset
    if not (west < east and south < north):
        raise field_error("terrain.dem_bounds", "the window is too small to project", "a window of several cells")
    step = float(cell) if cell is not None else math.sqrt(src_cell_x * src_cell_y)
    while True:  # grow the cell until the grid fits the limit
        gx, gy = int((east - west) // step) + 1, int((north - south) // step) + 1
        if gx * gy <= LIMITS["grid_cells"]:
            break
        step *= math.sqrt(gx * gy / LIMITS["grid_cells"]) * (1 + 1e-9)
    if min(gx, gy) < 2:
        raise field_error(
            "terrain.dem_cell",
            f"a cell of {step:g} m leaves {gx} x {gy} nodes in the window",
            f"a cell of at most {min(east - west, north - south):g} m (2 x 2 nodes)",
        )
    # destination pixels centred on the nodes: node (i, j) at (west + i*step, south + j*step)
    dst_transform = rio.Affine(step, 0.0, west - step / 2, 0.0, -step, south + (gy - 1) * step + step / 2)
    out = np.full((gy, gx), np.nan)
    rio.warp.reproject(
        source=z,
        destination=out,
        src_transform=transform,
        src_crs=src_crs,
        dst_transform=dst_transform,
        dst_crs=dst_crs,
        src_nodata=np.nan,
        dst_nodata=np.nan,
        resampling=rio.enums.Resampling.bilinear,
    )
    if not np.all(np.isfinite(out)):  # cannot happen inside the inset footprint; never hand NaN on
        raise ScenarioError(f"{_KEY}: projecting the window left {int((~np.isfinite(out)).sum())} cells empty")
    grid = HeightGrid(out[::-1].copy(), (0.0, (gx - 1) * step, 0.0, (gy - 1) * step))
    return grid, (west, south), step
