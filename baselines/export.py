"""``uavplan export``: a planned path as a mission file an autopilot or a GIS loads.

    uavplan plan --scenario paper-single --algorithm sdscho --out out/demo
    uavplan export out/demo --format qgc-plan --out out/demo/mission.plan
    uavplan export out/demo --format wpl --spacing 5 --out out/demo/mission.waypoints

Reads ``RESULT_DIR/result.json`` (what ``uavplan plan`` writes): the path is the planner's
``polyline`` when it has one (what it was scored on), else the ``waypoints`` as the cost flies them
(``PathCost(sc)(W, return_samples=True).samples``). Mission points come from that flown path, by
``--spacing`` (world units) or by the simplification that keeps every leg free under ``World``
(``--tolerance``, world units, default half the scenario's clearance), checked again after
(:func:`uavplan_env.flight.missions`); the check of each UAV's mission is printed, and a mission
that is not free ends with exit status 1 (the file is written all the same).

Formats (:mod:`baselines.missionfiles`): ``qgc-plan`` (QGroundControl ``.plan`` JSON), ``wpl``
(``QGC WPL 110``), ``geojson``, ``kml``, ``csv``. A fleet gets one ``qgc-plan`` / ``wpl`` file per
UAV, ``FILE`` with ``-uav1``, ``-uav2``, ... before its suffix; the other formats hold every UAV in
one file. Georeferenced scenarios are written in their own coordinates; a unitless one in a local
frame: ``--origin LAT,LON,ALT`` (default PX4's simulator home) at the map corner, ``--scale``
metres per world unit (default 1). Leg speeds are the ones ``uavplan fly`` flies (``--speed``, m/s
of a UAV at the fleet speed; default 5 for a unitless scenario, its own speeds for one in metres,
slowed with their ratios kept so that none is over 15 m/s, which a ``speeds:`` line then says).
``--altitude relative|amsl``: MAV_FRAME_GLOBAL_RELATIVE_ALT
(above home, the ground under the start; default) or MAV_FRAME_GLOBAL (above mean sea level).

Nothing is overwritten without ``--force``. Every mistake (a folder without a path, a corrupt
``result.json``, an unknown format, an unwritable ``--out``, a non-finite number) is one line on
stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from baselines.cliargs import describe, out_dir_problem
from baselines.errors import option_name

FORMAT_NAMES = ("qgc-plan", "wpl", "geojson", "kml", "csv")


def usage_error(cmd: str, message: str) -> SystemExit:
    return SystemExit(f"uavplan {cmd}: error: {message}")


def finite_positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return v


def origin_type(text: str) -> tuple[float, float, float]:
    """argparse type: ``LAT,LON,ALT`` (degrees, degrees, metres AMSL)."""
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be LAT,LON,ALT (three numbers), got {text!r}") from None
    if not (-90 < lat < 90 and -180 <= lon <= 180 and math.isfinite(alt)):
        raise argparse.ArgumentTypeError(f"must be LAT in (-90, 90), LON in [-180, 180], finite ALT, got {text!r}")
    return lat, lon, alt


def add_path_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments ``export`` and ``fly`` share: the result folder, how its missions are made, the scale."""
    from uavplan_env.flight.quadrotor import DEFAULT_SCALE, DEFAULT_SPEED

    p.add_argument("result_dir", metavar="RESULT_DIR", help="a folder with result.json (uavplan plan --out)")
    p.add_argument(
        "--scenario",
        default=None,
        help="the scenario (built-in name or TOML path; default: the one result.json names)",
    )
    p.add_argument(
        "--spacing",
        type=finite_positive,
        default=None,
        help="mission points at most this far apart along the flown path, world units "
        "(default: the feasibility-keeping simplification)",
    )
    p.add_argument(
        "--tolerance",
        type=finite_positive,
        default=None,
        help="simplification: largest distance of the flown path from a leg, world units "
        "(default half the scenario's min_clearance)",
    )
    p.add_argument(
        "--scale",
        type=finite_positive,
        default=DEFAULT_SCALE,
        help=f"metres per world unit of a unitless scenario (default {DEFAULT_SCALE:g})",
    )
    p.add_argument(
        "--speed",
        type=finite_positive,
        default=None,
        help=f"m/s of a UAV at the fleet speed (default {DEFAULT_SPEED:g} for a unitless scenario; "
        "a scenario in metres: its own speeds)",
    )
    p.add_argument("--force", action="store_true", help="overwrite files that exist")


def add_parser(subparsers) -> argparse.ArgumentParser:
    from baselines.missionfiles import ALTITUDES, DEFAULT_ORIGIN

    p = subparsers.add_parser(
        "export",
        help="write a planned path as a mission file (QGC .plan, WPL, GeoJSON, KML, CSV)",
        description=describe(__doc__),
    )
    add_path_arguments(p)
    p.add_argument("--format", required=True, choices=FORMAT_NAMES, help="the file format")
    p.add_argument("--out", dest="out_file", required=True, metavar="FILE", help="the file to write")
    p.add_argument(
        "--origin",
        type=origin_type,
        default=DEFAULT_ORIGIN,
        metavar="LAT,LON,ALT",
        help="where the map corner (x_min, y_min, z=0) of a unitless scenario sits "
        f"(default {','.join(f'{v:g}' for v in DEFAULT_ORIGIN)}: PX4's simulator home)",
    )
    p.add_argument(
        "--altitude",
        choices=ALTITUDES,
        default="relative",
        help="waypoint altitudes above home or AMSL (default relative)",
    )
    p.set_defaults(func=run)
    return p


def load_result(cmd: str, result_dir: str, scenario: str | None = None) -> tuple[Any, np.ndarray, dict]:
    """(scenario, flown-path samples (n_uav, n, 3), result.json as a dict) of ``RESULT_DIR``;
    SystemExit(one line) for a folder without a path, a corrupt file, a scenario that does not fit."""
    import uavplan_env as ue
    from uavplan_env.flight import flown_samples

    path = Path(result_dir) / "result.json"
    if not Path(result_dir).is_dir():
        raise usage_error(
            cmd, f"argument RESULT_DIR: {result_dir!r} is not a directory; allowed: a uavplan plan --out folder"
        )
    if not path.is_file():
        raise usage_error(
            cmd, f"argument RESULT_DIR: {str(path)!r} does not exist; allowed: a folder uavplan plan wrote"
        )
    try:
        result = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise usage_error(
            cmd, f"{path}: not valid JSON ({exc}); allowed: the result.json uavplan plan writes"
        ) from None
    if not isinstance(result, dict):
        raise usage_error(cmd, f"{path}: expected a JSON object, got {type(result).__name__}")
    name = scenario if scenario is not None else result.get("scenario")
    if not isinstance(name, str):
        raise usage_error(cmd, f"{path}: no 'scenario' name; pass --scenario")
    try:
        sc = ue.load_scenario(name)
    except ue.ScenarioError as exc:
        hint = "" if scenario is not None else " (result.json's scenario; pass --scenario NAME|TOML)"
        raise usage_error(cmd, f"argument --scenario: {exc}{hint}") from None
    try:
        if result.get("polyline") is not None:
            polys = [np.asarray(V, dtype=np.float64) for V in result["polyline"]]
            if len(polys) != sc.n_uav or any(V.ndim != 2 or V.shape[1] != 3 or V.shape[0] < 2 for V in polys):
                raise ValueError(f"'polyline': expected {sc.n_uav} arrays (k >= 2, 3)")
            if not all(np.all(np.isfinite(V)) for V in polys):
                raise ValueError("'polyline': contains NaN or inf")
            S = flown_samples(sc, polylines=polys)
        elif result.get("waypoints") is not None:
            W = np.asarray(result["waypoints"], dtype=np.float64)
            if W.shape != (sc.n_uav, sc.n_waypoints, 3):
                raise ValueError(f"'waypoints': expected shape ({sc.n_uav}, {sc.n_waypoints}, 3), got {W.shape}")
            if not np.all(np.isfinite(W)):
                raise ValueError("'waypoints': contains NaN or inf")
            S = flown_samples(sc, waypoints=W)
        else:
            raise ValueError("no path: neither 'waypoints' nor 'polyline'")
    except (TypeError, ValueError) as exc:
        raise usage_error(
            cmd, f"{path}: {exc}; allowed: a result.json of uavplan plan for scenario {sc.name!r}"
        ) from None
    return sc, S, result


def output_files(out: str, n_uav: int, per_uav: bool) -> list[Path]:
    """The files ``--out FILE`` names: FILE, or FILE-uav1.ext, FILE-uav2.ext, ... for a fleet."""
    p = Path(out)
    if not per_uav or n_uav == 1:
        return [p]
    return [p.with_name(f"{p.stem}-uav{u + 1}{p.suffix}") for u in range(n_uav)]


def file_problem(path: Path, force: bool) -> str | None:
    """Why ``path`` cannot be written (or would be overwritten without --force), or None."""
    if path.is_dir():
        return f"{str(path)!r} is a directory; allowed: a file path"
    if path.exists() and not force:
        return f"{str(path)!r} exists; allowed: a new path, or --force to overwrite it"
    problem = out_dir_problem(path.parent)  # probed with a temporary entry: /proc, read-only places fail
    if problem:
        return f"{str(path)!r} cannot be written: its folder {problem}"
    return None


def write_files(cmd: str, files: list[Path], texts: list[str]) -> None:
    """Write each text to its file; SystemExit(one line) if the system refuses."""
    for f, text in zip(files, texts, strict=True):
        try:
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text(text)
        except OSError as exc:
            raise usage_error(cmd, f"argument --out: {str(f)!r} cannot be written: {exc.strerror or exc}") from None


def make_missions(cmd: str, sc: Any, S: np.ndarray, args: argparse.Namespace) -> list:
    from uavplan_env.errors import ArgumentError
    from uavplan_env.flight import missions

    try:
        return missions(sc, S, spacing=args.spacing, tolerance=args.tolerance)
    except ArgumentError as exc:
        raise usage_error(cmd, f"argument --{option_name(exc)}: {exc}") from None


def describe_missions(ms: list, metres: float) -> list[str]:
    lines = []
    for m in ms:
        verdict = "free under World" if m.free else f"NOT free: leg {m.first_bad_leg} {m.reason}"
        lines.append(
            f"UAV {m.uav + 1}: {m.points.shape[0]} points ({m.method}), {m.length * metres:.1f} m, "
            f"at most {m.max_deviation * metres:.2f} m from the flown path, {verdict}"
        )
    return lines


def run(args: argparse.Namespace) -> int:
    from baselines.missionfiles import FORMATS, PER_UAV, Frame, write_mission
    from uavplan_env.errors import ArgumentError
    from uavplan_env.flight import FlightSettings, speed_scale

    sc, S, _result = load_result("export", args.result_dir, args.scenario)
    files = output_files(args.out_file, sc.n_uav, args.format in PER_UAV)
    for f in files:
        problem = file_problem(f, args.force)
        if problem:
            raise usage_error("export", f"argument --out: {problem}")
    check_scale("export", sc, args.scale)
    ms = make_missions("export", sc, S, args)
    frame = Frame(scale=args.scale, origin=args.origin, altitude=args.altitude, speed=args.speed)
    try:  # the speeds `uavplan fly` flies: refused here as there, and written as flown
        note = speed_scale(sc, ms, FlightSettings(scale=args.scale, speed=args.speed))[1]
    except ArgumentError as exc:
        raise usage_error("export", f"argument --{option_name(exc)}: {exc}") from None
    texts = write_mission(args.format, sc, ms, frame)
    write_files("export", files, texts)
    for line in describe_missions(ms, frame.metres(sc)):
        print(line)
    if note:
        print(f"speeds: {note}")
    where = (
        "its georeference"
        if getattr(sc, "georef", None) is not None
        else (f"a local frame: map corner at {','.join(f'{v:g}' for v in args.origin)}, {args.scale:g} m per unit")
    )
    print(
        f"wrote {', '.join(map(str, files))} ({args.format}, {FORMATS[args.format]}; {where}; altitude {args.altitude})"
    )
    return 0 if all(m.free for m in ms) else 1


def check_scale(cmd: str, sc: Any, scale: float) -> None:
    """A scenario in metres has scale 1: SystemExit(one line) for another ``--scale``."""
    if getattr(sc, "units", "unit") == "m" and scale != 1.0:
        raise usage_error(cmd, f"argument --scale: scenario {sc.name!r} is in metres; allowed: 1 (or leave it out)")
