"""Mission files an autopilot or a GIS loads: QGroundControl ``.plan``, ``QGC WPL 110``, GeoJSON, KML, CSV.

Every writer takes the scenario, its missions (:func:`uavplan_env.flight.missions`, world units) and
a :class:`Frame` that places the world on the globe:

* a georeferenced scenario (``Scenario.georef``) is placed by its own CRS and origin
  (:func:`uavplan_env.scenario.geo.to_lonlat`, through pyproj), altitudes in metres above mean sea level;
* a unitless one in a local frame with a stated origin: the map's corner ``(x_min, y_min, z = 0)``
  sits at ``(origin_lat, origin_lon, origin_alt)`` (default PX4's simulator home, 47.3977419 N,
  8.5455940 E, 487.989 m AMSL, so a mission loads straight into a PX4 SITL), x points east, y north,
  z up, ``scale`` metres per world unit (default 1), through an azimuthal equidistant projection
  centred on the origin (pyproj).

Altitudes: ``altitude="relative"`` (default) writes MAV_FRAME_GLOBAL_RELATIVE_ALT (3), metres above
home; home (``plannedHomePosition``, the WPL's item 0) is the ground under the UAV's start.
``altitude="amsl"`` writes MAV_FRAME_GLOBAL (0), metres above mean sea level. GeoJSON, KML and CSV
always carry the AMSL altitude (and CSV the relative one and the world coordinates too).

Speeds in m/s as ``uavplan fly`` flies them (:func:`uavplan_env.flight.speed_scale`: a unitless
scenario 5 m/s at the fleet speed unless ``speed`` says otherwise; one in metres its own speeds, slowed
with their ratios kept so that none is over ``MAX_SPEED``, 15 m/s). Per mission: one ``MAV_CMD_DO_CHANGE_SPEED`` (178, ground speed, m/s) wherever the leg speed
changes (at the start, and again only if it changes), then one ``MAV_CMD_NAV_WAYPOINT`` (16) per
point, start first. The ``.plan`` also holds a geofence: the map box as an inclusion polygon and
each no-fly zone as an exclusion circle (a fence is 2-D: it forbids the zone at every altitude,
stricter than the zone's height ``H``).
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavplan_env.flight.mission import Mission
from uavplan_env.flight.quadrotor import DEFAULT_SCALE, FlightSettings, speed_scale
from uavplan_env.scenario import Scenario

__all__ = [
    "ALTITUDES",
    "DEFAULT_ORIGIN",
    "DEFAULT_SCALE",
    "FORMATS",
    "Frame",
    "MAV_CMD_DO_CHANGE_SPEED",
    "MAV_CMD_NAV_WAYPOINT",
    "MAV_FRAME",
    "write_mission",
]

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_DO_CHANGE_SPEED = 178
#: altitude reference -> the MAV_FRAME of the waypoints
MAV_FRAME = {"relative": 3, "amsl": 0}  # MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL
#: QGroundControl's AltitudeMode of a SimpleItem / the plan (1 relative to home, 2 AMSL)
QGC_ALT_MODE = {"relative": 1, "amsl": 2}
ALTITUDES = tuple(MAV_FRAME)
#: PX4's simulator home: (lat, lon, alt AMSL m)
DEFAULT_ORIGIN = (47.3977419, 8.5455940, 487.989)
#: format -> file suffix
FORMATS = {"qgc-plan": ".plan", "wpl": ".waypoints", "geojson": ".geojson", "kml": ".kml", "csv": ".csv"}
#: formats that hold one UAV's mission (a fleet gets one file per UAV)
PER_UAV = ("qgc-plan", "wpl")
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_QUADROTOR = 2


@dataclass(frozen=True)
class Frame:
    """Where the world sits on the globe (module docstring): ``scale`` m per world unit (a
    unitless scenario), ``origin`` (lat, lon, alt AMSL) of the map corner, ``altitude``
    "relative" | "amsl", ``speed`` m/s of a UAV at the fleet speed (None: the rule of
    :meth:`uavplan_env.flight.FlightSettings.speed_for`, the speed ``uavplan fly`` flies)."""

    scale: float = DEFAULT_SCALE
    origin: tuple[float, float, float] = DEFAULT_ORIGIN
    altitude: str = "relative"
    speed: float | None = None

    def lonlatalt(self, sc: Scenario, P: np.ndarray) -> np.ndarray:
        """(k, 3) lon, lat (degrees, WGS 84) and altitude (m AMSL) of world points P (k, 3)."""
        P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
        georef = getattr(sc, "georef", None)
        if georef is not None:
            from uavplan_env.scenario.geo import to_lonlat

            return np.asarray(to_lonlat(georef, P), dtype=np.float64).reshape(-1, 3)
        from pyproj import Transformer

        lat0, lon0, alt0 = self.origin
        local = f"+proj=aeqd +lat_0={lat0} +lon_0={lon0} +datum=WGS84 +units=m +no_defs"
        tr = Transformer.from_crs(local, "EPSG:4326", always_xy=True)
        east = (P[:, 0] - sc.x_range[0]) * self.scale
        north = (P[:, 1] - sc.y_range[0]) * self.scale
        lon, lat = tr.transform(east, north)
        return np.stack([lon, lat, alt0 + P[:, 2] * self.scale], axis=1)

    def metres(self, sc: Scenario) -> float:
        """Metres per world unit of ``sc``."""
        return 1.0 if getattr(sc, "units", "unit") == "m" else self.scale

    def home(self, sc: Scenario, start: np.ndarray) -> np.ndarray:
        """(3,) lon, lat, alt AMSL of home: the ground under ``start``."""
        from uavplan_env.world import World

        g = float(World(sc).ground(start[0], start[1]))
        return self.lonlatalt(sc, np.array([start[0], start[1], g]))[0]


def _points(sc: Scenario, m: Mission, frame: Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lonlatalt (k, 3), mission altitudes (k,) in the frame's reference, home (3,))."""
    g = frame.lonlatalt(sc, m.points)
    home = frame.home(sc, m.points[0])
    alt = g[:, 2] - home[2] if frame.altitude == "relative" else g[:, 2]
    return g, alt, home


def speed_factor(sc: Scenario, ms: list[Mission], frame: Frame) -> float:
    """m/s per world unit of speed of the fleet ``ms``: the speeds ``uavplan fly`` flies
    (:func:`uavplan_env.flight.speed_scale`; ``ArgumentError`` for a speed it refuses)."""
    return speed_scale(sc, ms, FlightSettings(scale=frame.scale, speed=frame.speed))[0]


def _items(
    sc: Scenario, m: Mission, frame: Frame, factor: float
) -> tuple[list[tuple[int, int, list[float]]], np.ndarray]:
    """The mission's MAVLink items as (command, frame, params[7]) and home (3,) lon, lat, alt;
    ``factor``: :func:`speed_factor` of the fleet."""
    g, alt, home = _points(sc, m, frame)
    speeds = m.speed * factor
    fr = MAV_FRAME[frame.altitude]
    items: list[tuple[int, int, list[float]]] = []
    current = None
    for k in range(g.shape[0]):
        if k < speeds.size and speeds[k] != current:
            current = float(speeds[k])  # param1 1: ground speed; param3 -1: throttle unchanged
            items.append((MAV_CMD_DO_CHANGE_SPEED, 2, [1.0, current, -1.0, 0.0, 0.0, 0.0, 0.0]))
        items.append(
            (MAV_CMD_NAV_WAYPOINT, fr, [0.0, 0.0, 0.0, math.nan, float(g[k, 1]), float(g[k, 0]), float(alt[k])])
        )
    return items, home


def qgc_plan(sc: Scenario, m: Mission, frame: Frame, factor: float) -> str:
    """QGroundControl's ``.plan`` JSON of one mission (QGC's documented layout, version 1 / mission 2);
    ``factor``: :func:`speed_factor` of the fleet."""
    items, home = _items(sc, m, frame, factor)
    speeds = m.speed * factor
    mode = QGC_ALT_MODE[frame.altitude]
    out_items = []
    for k, (cmd, fr, params) in enumerate(items, start=1):
        item: dict[str, Any] = {
            "autoContinue": True,
            "command": cmd,
            "doJumpId": k,
            "frame": fr,
            "params": [None if isinstance(p, float) and math.isnan(p) else p for p in params],
            "type": "SimpleItem",
        }
        if cmd == MAV_CMD_NAV_WAYPOINT:
            item.update({"AMSLAltAboveTerrain": None, "Altitude": params[6], "AltitudeMode": mode})
        out_items.append(item)
    x0, x1 = sc.x_range
    y0, y1 = sc.y_range
    corners = frame.lonlatalt(sc, np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]]))
    circles = []
    metres = frame.metres(sc)
    for x, y, r, _h in np.asarray(sc.nofly, dtype=float):
        c = frame.lonlatalt(sc, np.array([x, y, 0.0]))[0]
        circles.append({"circle": {"center": [c[1], c[0]], "radius": r * metres}, "inclusion": False, "version": 1})
    plan = {
        "fileType": "Plan",
        "geoFence": {
            "circles": circles,
            "polygons": [{"inclusion": True, "polygon": [[c[1], c[0]] for c in corners], "version": 1}],
            "version": 2,
        },
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": float(speeds.max()) if speeds.size else 0.0,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "globalPlanAltitudeMode": mode,
            "hoverSpeed": float(speeds.max()) if speeds.size else 0.0,
            "items": out_items,
            "plannedHomePosition": [float(home[1]), float(home[0]), float(home[2])],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(plan, indent=2, allow_nan=False) + "\n"


def wpl(sc: Scenario, m: Mission, frame: Frame, factor: float) -> str:
    """The plain-text ``QGC WPL 110`` mission of MAVLink tools: item 0 is home (MAV_FRAME_GLOBAL),
    then the items; tab-separated, as mavlink.io's file-format page gives it. ``factor``:
    :func:`speed_factor` of the fleet."""
    items, home = _items(sc, m, frame, factor)
    rows = [(0, 1, 0, MAV_CMD_NAV_WAYPOINT, [0.0, 0.0, 0.0, 0.0, float(home[1]), float(home[0]), float(home[2])])]
    rows += [(k, 0, fr, cmd, params) for k, (cmd, fr, params) in enumerate(items, start=1)]
    lines = ["QGC WPL 110"]
    for seq, cur, fr, cmd, params in rows:
        ps = [0.0 if math.isnan(p) else p for p in params]
        lines.append("\t".join([str(seq), str(cur), str(fr), str(cmd)] + [f"{p:.10f}" for p in ps] + ["1"]))
    return "\n".join(lines) + "\n"


def _properties(sc: Scenario, m: Mission, frame: Frame, name: str, factor: float) -> dict[str, Any]:
    return {
        "name": name,
        "uav": m.uav + 1,
        "scenario": sc.name,
        "method": m.method,
        "speed_m_s": (m.speed * factor).tolist(),
        "world_free": m.free,
        "reason": m.reason,
        "first_bad_leg": m.first_bad_leg,
        "max_deviation_m": m.max_deviation * frame.metres(sc),
        "altitude": "m AMSL",
    }


def geojson(sc: Scenario, ms: list[Mission], frame: Frame) -> str:
    """A GeoJSON FeatureCollection (RFC 7946: lon, lat, alt): per UAV a LineString and its points."""
    factor = speed_factor(sc, ms, frame)
    features = []
    for m in ms:
        g, _alt, _home = _points(sc, m, frame)
        props = _properties(sc, m, frame, f"uav{m.uav + 1}", factor)
        features.append(
            {"type": "Feature", "geometry": {"type": "LineString", "coordinates": g.tolist()}, "properties": props}
        )
        for k, c in enumerate(g):
            features.append(
                {
                    "type": "Feature",
                    "geometry": {"type": "Point", "coordinates": c.tolist()},
                    "properties": {"uav": m.uav + 1, "seq": k},
                }
            )
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=1, allow_nan=False) + "\n"


def _xml(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def kml(sc: Scenario, ms: list[Mission], frame: Frame) -> str:
    """KML 2.2: one Placemark (LineString, altitudeMode absolute, i.e. AMSL) per UAV."""
    marks = []
    for m in ms:
        g, _alt, _home = _points(sc, m, frame)
        coords = " ".join(f"{c[0]:.8f},{c[1]:.8f},{c[2]:.3f}" for c in g)
        state = "free" if m.free else f"leg {m.first_bad_leg}: {m.reason}"
        marks.append(
            f"  <Placemark><name>uav{m.uav + 1}</name><description>{_xml(sc.name)}: {_xml(state)}</description>"
            f"<LineString><altitudeMode>absolute</altitudeMode><coordinates>{coords}</coordinates></LineString>"
            "</Placemark>"
        )
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2">\n<Document>\n'
        f"  <name>{_xml(sc.name)}</name>\n" + "\n".join(marks) + "\n</Document>\n</kml>\n"
    )


CSV_COLUMNS = ["uav", "seq", "x", "y", "z", "lon", "lat", "alt_amsl_m", "alt_rel_home_m", "speed_m_s"]


def csv_text(sc: Scenario, ms: list[Mission], frame: Frame) -> str:
    """One row per mission point: world coordinates, lon/lat, altitudes, the speed of the leg that
    starts there (empty at the goal)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    factor = speed_factor(sc, ms, frame)
    for m in ms:
        g, _alt, home = _points(sc, m, frame)
        speeds = m.speed * factor
        for k in range(g.shape[0]):
            x, y, z = m.points[k]
            sp = f"{speeds[k]:.6g}" if k < speeds.size else ""
            w.writerow(
                [
                    m.uav + 1,
                    k,
                    f"{x:.6f}",
                    f"{y:.6f}",
                    f"{z:.6f}",
                    f"{g[k, 0]:.8f}",
                    f"{g[k, 1]:.8f}",
                    f"{g[k, 2]:.3f}",
                    f"{g[k, 2] - home[2]:.3f}",
                    sp,
                ]
            )
    return buf.getvalue()


def write_mission(fmt: str, sc: Scenario, ms: list[Mission], frame: Frame) -> list[str]:
    """The text of each file of format ``fmt``: one per UAV for ``qgc-plan`` and ``wpl``, else one."""
    if fmt in PER_UAV:
        factor = speed_factor(sc, ms, frame)  # the fleet's: a scenario in metres is slowed as a whole
        write = qgc_plan if fmt == "qgc-plan" else wpl
        return [write(sc, m, frame, factor) for m in ms]
    if fmt == "geojson":
        return [geojson(sc, ms, frame)]
    if fmt == "kml":
        return [kml(sc, ms, frame)]
    if fmt == "csv":
        return [csv_text(sc, ms, frame)]
    raise ValueError(f"format: got {fmt!r}; allowed: {' | '.join(FORMATS)}")
