"""``uavplan scenario from-dem``: a scenario TOML from an elevation raster (GeoTIFF).

    uavplan scenario from-dem area.tif --start LON,LAT,AGL --goal LON,LAT,AGL [--start ... --goal ...]
        [--bounds X0,X1,Y0,Y1] [--crs EPSG:...] [--cell M] [--nodata refuse|fill] --out site.toml

The raster goes through the scenario's ``[terrain] dem`` pipeline (``uavplan_env.scenario.dem``:
window, nodata, projection to the UTM zone of the window's centre or ``--crs``, grid within the
limits). Each ``--start`` / ``--goal`` is WGS 84 longitude, latitude (degrees) and a height above
the ground there (metres); give one pair per UAV, in order. The scenario is written in metres with
its georeference, as the projected grid (``site.grid.npy`` beside ``site.toml``, so it loads
without rasterio), with ``n_samples`` set so that samples are about one grid cell apart along
1.5 times the longest straight route, the penalty constant and slope of ``metric_penalty``, and
the other settings at their defaults (``--clearance``, ``--separation``, ``--speed`` set the
commonest). ``--bounds`` is the window in the raster's own CRS (longitude, latitude for a
geographic raster). Then: ``uavplan plan --scenario site.toml``. Needs the ``geo`` extra.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from baselines.cliargs import describe, out_dir_problem

PROG = "uavplan scenario from-dem"


def _usage(message: str) -> SystemExit:
    return SystemExit(f"{PROG}: error: {message}")


def _numbers(n: int, what: str) -> Any:
    """An argparse type: ``n`` comma-separated finite numbers."""

    def parse(text: str) -> tuple[float, ...]:
        parts = text.split(",")
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            values = ()
        if len(values) != n or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"got {text[:80]!r}; allowed: {what}")
        return values

    return parse


def _positive() -> Any:
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"got {text[:80]!r}; allowed: a number > 0")
        return v

    return parse


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("scenario", help="make scenarios: from-dem (a GeoTIFF)", description=describe(__doc__))
    sub = p.add_subparsers(dest="scenario_command", required=True, metavar="SUBCOMMAND")
    q = sub.add_parser("from-dem", help="a scenario TOML from an elevation raster", description=describe(__doc__))
    q.add_argument("dem", help="the GeoTIFF of ground heights in metres")
    lla = "LON,LAT,AGL: longitude, latitude (degrees, WGS 84), metres above the ground"
    q.add_argument("--start", action="append", required=True, type=_numbers(3, lla), help=lla)
    q.add_argument("--goal", action="append", required=True, type=_numbers(3, lla), help=lla)
    q.add_argument(
        "--bounds",
        type=_numbers(4, "X0,X1,Y0,Y1 in the raster's CRS"),
        help="window X0,X1,Y0,Y1 in the raster's CRS (lon/lat for a geographic raster; default all of it)",
    )
    q.add_argument("--crs", help="target projected CRS in metres (default: the UTM zone of the window's centre)")
    q.add_argument("--cell", type=_positive(), help="metres between grid nodes (default: the raster's)")
    q.add_argument("--nodata", default="refuse", help="refuse | fill: nodata cells in the window (default refuse)")
    q.add_argument("--name", default=None, help="scenario name (default: the --out file's stem)")
    q.add_argument("--clearance", type=_positive(), default=None, help="min_clearance, metres (default 3)")
    q.add_argument("--separation", type=_positive(), default=None, help="safe_separation, metres")
    q.add_argument("--speed", type=_positive(), default=None, help="fleet speed, m/s (default 1)")
    # dest out_toml: --out is a file here, not the output directory every other command checks
    q.add_argument("--out", dest="out_toml", required=True, help="the scenario TOML to write (its grid beside it)")
    q.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    import numpy as np

    import uavplan_env as ue
    from uavplan_env.errors import ScenarioError
    from uavplan_env.scenario.dem import read_dem, samples_for
    from uavplan_env.scenario.geo import metric_penalty

    if len(args.start) != len(args.goal):
        raise _usage(
            f"--start/--goal: {len(args.start)} starts and {len(args.goal)} goals; allowed: one goal per start"
        )
    out = Path(args.out_toml)
    if out.suffix != ".toml" or out.is_dir():
        raise _usage(f"argument --out: got {args.out_toml[:200]!r}; allowed: a path ending in .toml")
    problem = out_dir_problem(out.parent if str(out.parent) else ".")
    if problem:
        raise _usage(f"argument --out: its folder {problem}")
    for flag, rows in (("--start", args.start), ("--goal", args.goal)):
        for lon, lat, agl in rows:
            if not (-180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0 and agl >= 0.0):
                raise _usage(
                    f"argument {flag}: got {lon:g},{lat:g},{agl:g}; allowed: longitude in [-180, 180], "
                    "latitude in [-90, 90], AGL >= 0 metres"
                )
    try:
        dem = read_dem(str(args.dem), bounds=args.bounds, crs=args.crs, nodata=args.nodata, cell=args.cell)
        fields = dem.fields()
        grid = fields["height_grid"]
        ends = {}
        for flag, rows in (("start", args.start), ("goal", args.goal)):
            xyz = ue.from_lonlat(dem.georef, np.array(rows, dtype=np.float64))
            x0, x1, y0, y1 = grid.extent
            for u, (x, y, _) in enumerate(xyz):
                if not (x0 <= x <= x1 and y0 <= y <= y1):
                    lon, lat, _ = rows[u]
                    raise _usage(
                        f"argument --{flag} {u + 1} ({lon:g},{lat:g}): outside the raster's window "
                        f"(x {x:.0f} m, y {y:.0f} m of [0, {x1:.0f}] x [0, {y1:.0f}]); allowed: a point inside it"
                    )
            xyz[:, 2] = ue.Terrain(grid=grid).height(xyz[:, 0], xyz[:, 1]) + xyz[:, 2]
            ends[flag] = xyz
        z0, z1 = fields["z_range"]
        top = float(max(ends["start"][:, 2].max(), ends["goal"][:, 2].max()))
        fields["z_range"] = (z0, max(z1, 10.0 * math.ceil((top + 100.0) / 10.0)))  # room above the highest end
        box = np.array([fields["x_range"], fields["y_range"], fields["z_range"]])
        constant, slope = metric_penalty(box)
        longest = float(np.linalg.norm(ends["goal"] - ends["start"], axis=1).max())
        name = args.name or out.stem
        where = "the whole raster" if args.bounds is None else f"the window {list(args.bounds)}"
        settings = {
            k: v
            for k, v in (("min_clearance", args.clearance), ("safe_separation", args.separation), ("speed", args.speed))
            if v is not None
        }
        sc = ue.Scenario(
            starts=ends["start"],
            goals=ends["goal"],
            name=name,
            description=(
                f"from {Path(args.dem).name} ({where}, {dem.source_crs}) by uavplan scenario from-dem: "
                f"{dem.georef.crs} on {dem.cell:.4g} m cells"
            ),
            n_samples=samples_for(longest, dem.cell),
            penalty=constant,
            penalty_slope=slope,
            **fields,
            **settings,
        )
    except ScenarioError as exc:
        raise _usage(str(exc)) from None
    ue.save_scenario(sc, out)
    print(
        f"wrote {out} ({sc.n_uav} UAV{'s' * (sc.n_uav > 1)}, {grid.z.shape[1]} x {grid.z.shape[0]} nodes of "
        f"{dem.cell:.4g} m, {dem.georef.crs}, n_samples {sc.n_samples}) and {out.with_name(out.stem + '.grid.npy')}"
    )
    return 0
