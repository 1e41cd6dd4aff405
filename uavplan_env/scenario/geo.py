"""Units and georeference of a scenario: where world (x, y, z) lies on the earth.

``[map] units`` is ``"unit"`` (the paper's unitless box, the default: every built-in of the paper's
world) or ``"m"`` (metres; speeds in m/s, clearance and separation in metres). A metric scenario
may carry a :class:`Georef` (``[map.georef]``): a projected CRS whose axes are metres east and north
(e.g. ``"EPSG:32616"``, UTM zone 16 N) and ``origin``, the projected (easting, northing) of world
x = 0, y = 0. So

    easting = origin[0] + x,   northing = origin[1] + y,   altitude = z

and world z is metres above mean sea level for elevation-raster scenarios (the vertical datum of the
raster's heights; the sea-level geoid of SRTM-like models), so ``z - ground`` is the height above
ground. :func:`to_lonlat` / :func:`from_lonlat` convert between world coordinates and WGS 84
longitude, latitude (degrees) and altitude (z as it is: no vertical datum shift).

pyproj (the ``geo`` extra, ``pip install 'uavplan[geo]'``) is imported only when a conversion or a
CRS check needs it: a scenario with a georeference loads and plans in a core install, and its CRS
is checked when pyproj is importable (a CRS pyproj does not know, or one whose axes are not metres,
is refused then).

Penalties in metres: the default ``penalty.constant`` 1e4 is "above any feasible cost on a 100-unit
map" (docs/model.md). J_path grows with the map's span and J_height (a variance of z) with its
square, so a metric scenario must give ``[penalty] constant >= 1e4 * s**2`` with ``s`` the largest
span of its box over 100 (:func:`metric_penalty` gives the floor and the matching slope,
``1e3 * s`` per metre of violation depth, which keeps "a depth of 1 % of the span costs 10 % of the
constant" as on the paper's map).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from uavplan_env._arrays import float_array
from uavplan_env.errors import MissingExtraError
from uavplan_env.scenario.fields import MAX_ABS, ScenarioError, as_float, field_error, is_sequence, shorten

if TYPE_CHECKING:  # the scenario holds a Georef; this module only reads the scenario's fields
    from uavplan_env.scenario.spec import Scenario

__all__ = [
    "GEO_EXTRA",
    "LONLAT_CRS",
    "UNITS",
    "Georef",
    "check_crs",
    "from_lonlat",
    "metric_penalty",
    "project_xy",
    "scenario_frame",
    "source_crs",
    "to_lonlat",
    "utm_crs",
]

#: the values of ``[map] units``: the paper's unitless box (default) or metres
UNITS = ("unit", "m")
#: how to install what the georeferenced parts need
GEO_EXTRA = "pip install 'uavplan[geo]'"
#: the longest CRS text accepted (an EPSG code, a PROJ string or a WKT2 string)
MAX_CRS_CHARS = 8192
#: WGS 84 longitude, latitude (degrees): the CRS of GeoJSON (RFC 7946) and of ``start_lonlat``
LONLAT_CRS = "EPSG:4326"


def _pyproj(what: str) -> Any:
    try:
        import pyproj
    except ImportError:
        raise MissingExtraError(f"{what} needs pyproj, an optional dependency: {GEO_EXTRA}") from None
    return pyproj


def check_crs(name: str, crs: Any) -> Any:
    """The ``pyproj.CRS`` of ``crs`` when it is a projected CRS in metres; else one ScenarioError
    naming ``name``. Needs pyproj."""
    pyproj = _pyproj(name)
    allowed = "a projected CRS in metres that pyproj accepts, e.g. 'EPSG:32616' (UTM zone 16 N)"
    try:
        c = pyproj.CRS.from_user_input(crs)
    except pyproj.exceptions.CRSError as exc:
        raise field_error(name, f"pyproj does not accept {shorten(crs)} ({shorten(str(exc), 120)})", allowed) from None
    if not c.is_projected:
        raise field_error(name, f"{c.name!r} is not a projected CRS (its axes are not metres)", allowed)
    units = {a.unit_name for a in c.axis_info[:2]}
    if units not in ({"metre"}, {"meter"}):
        raise field_error(name, f"{c.name!r} has axes in {sorted(units)}", allowed)
    return c


@dataclass(frozen=True)
class Georef:
    """Where a metric scenario lies: ``crs`` (a projected CRS in metres, text pyproj accepts, e.g.
    ``"EPSG:32616"``) and ``origin`` (easting, northing) of world x = 0, y = 0, metres in that CRS.
    World x, y are metres east and north of the origin; z is metres above mean sea level for
    elevation-raster scenarios. The CRS is checked with pyproj when pyproj is importable."""

    crs: str
    origin: tuple[float, float]

    def __post_init__(self) -> None:
        crs = self.crs
        allowed = "a projected CRS in metres as text pyproj accepts, e.g. 'EPSG:32616'"
        if not isinstance(crs, str) or not crs.strip() or len(crs) > MAX_CRS_CHARS or "\0" in crs:
            got = f"{len(crs)} characters" if isinstance(crs, str) and len(crs) > MAX_CRS_CHARS else shorten(crs)
            raise field_error(
                "map.georef.crs", f"expected a CRS string, got {got}", f"{allowed}, <= {MAX_CRS_CHARS} chars"
            )
        o = self.origin
        if not is_sequence(o) or len(o) != 2:
            raise field_error(
                "map.georef.origin", f"expected [easting, northing], got {shorten(o)}", "two finite numbers"
            )
        origin = tuple(as_float(f"map.georef.origin[{i}]", v, -MAX_ABS, MAX_ABS) for i, v in enumerate(o))
        object.__setattr__(self, "origin", origin)
        try:
            _pyproj("map.georef.crs")
        except MissingExtraError:  # a core install: checked where it is used (to_lonlat needs pyproj)
            return
        check_crs("map.georef.crs", crs)

    @classmethod
    def from_toml(cls, value: Any) -> Georef:
        """The Georef of a ``[map.georef]`` table ``{crs = "...", origin = [E, N]}``."""
        if isinstance(value, Georef):
            return value
        allowed = "a table [map.georef] with crs = 'EPSG:...' and origin = [easting, northing]"
        if not isinstance(value, Mapping):
            raise field_error("map.georef", f"expected a table, got {type(value).__name__}", allowed)
        keys = set(value)
        if keys != {"crs", "origin"}:
            problem = f"missing {sorted({'crs', 'origin'} - keys)}" if keys < {"crs", "origin"} else None
            problem = problem or f"unknown key(s) {shorten(sorted(keys - {'crs', 'origin'}), 120)}"
            raise field_error("map.georef", problem, allowed)
        return cls(value["crs"], value["origin"])

    def to_toml(self) -> dict[str, Any]:
        return {"crs": self.crs, "origin": list(self.origin)}


@functools.lru_cache(maxsize=16)
def _transformer(src: str, dst: str) -> Any:
    pyproj = _pyproj("to_lonlat/from_lonlat")
    return pyproj.Transformer.from_crs(src, dst, always_xy=True)  # x = easting / longitude first


def _lonlat_transformer(crs: str, inverse: bool) -> Any:
    """WGS 84 lon/lat -> ``crs`` (``inverse``) or back; ``crs`` checked as a projected CRS in metres."""
    check_crs("map.georef.crs", crs)
    return _transformer(LONLAT_CRS, crs) if inverse else _transformer(crs, LONLAT_CRS)


def _points(name: str, value: ArrayLike) -> np.ndarray:
    a = float_array(value, name, "an array of shape (..., 3) of real numbers")  # strings, bools, complex: named
    if a.ndim < 1 or a.shape[-1] != 3:
        raise ScenarioError(f"{name}: expected an array of shape (..., 3), got shape {a.shape}")
    return a


def to_lonlat(georef: Georef, xyz: ArrayLike) -> np.ndarray:
    """World points ``xyz`` (..., 3) in metres -> (..., 3) WGS 84 longitude, latitude (degrees),
    altitude (z unchanged). Needs pyproj (``pip install 'uavplan[geo]'``)."""
    p = _points("xyz", xyz)
    t = _lonlat_transformer(georef.crs, False)
    lon, lat = t.transform(p[..., 0] + georef.origin[0], p[..., 1] + georef.origin[1])
    return np.stack([np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64), p[..., 2]], axis=-1)


def from_lonlat(georef: Georef, lonlatalt: ArrayLike) -> np.ndarray:
    """WGS 84 longitude, latitude (degrees), altitude (..., 3) -> world points (..., 3) in metres
    (the inverse of :func:`to_lonlat`). Needs pyproj."""
    p = _points("lonlatalt", lonlatalt)
    e, n = _lonlat_transformer(georef.crs, True).transform(p[..., 0], p[..., 1])
    x = np.asarray(e, dtype=np.float64) - georef.origin[0]
    y = np.asarray(n, dtype=np.float64) - georef.origin[1]
    return np.stack([x, y, p[..., 2]], axis=-1)


def source_crs(name: str, crs: Any) -> Any:
    """The ``pyproj.CRS`` of coordinates given in ``crs`` (a geographic CRS in degrees, e.g.
    ``"EPSG:4326"``, or a projected one), else one ScenarioError naming ``name``. Needs pyproj."""
    pyproj = _pyproj(name)
    allowed = "a geographic or projected CRS that pyproj accepts, e.g. 'EPSG:4326' or 'urn:ogc:def:crs:EPSG::32616'"
    if not isinstance(crs, str) or not crs.strip() or len(crs) > MAX_CRS_CHARS or "\0" in crs:
        raise field_error(name, f"expected a CRS name, got {shorten(crs)}", f"{allowed}, <= {MAX_CRS_CHARS} chars")
    try:
        c = pyproj.CRS.from_user_input(crs)
    except pyproj.exceptions.CRSError as exc:
        raise field_error(name, f"pyproj does not accept {shorten(crs)} ({shorten(str(exc), 120)})", allowed) from None
    if not (c.is_geographic or c.is_projected):
        raise field_error(name, f"{c.name!r} is neither geographic nor projected", allowed)
    return c


def project_xy(
    georef: Georef, crs: str, xy: ArrayLike, name: str, field_of: Callable[[int], str] | None = None
) -> np.ndarray:
    """Horizontal positions ``xy`` (k, 2) given in ``crs`` (longitude, latitude in degrees for a
    geographic CRS: the axis order of GeoJSON) -> world x, y (k, 2) metres of ``georef``, through
    pyproj. A geographic position outside lon [-180, 180], lat [-90, 90], or one pyproj cannot
    project, is one ScenarioError naming ``field_of(k)`` (default ``name[k]``); a CRS pyproj does
    not accept names ``name``. Needs pyproj."""
    src = source_crs(f"{name} crs", crs)
    check_crs("map.georef.crs", georef.crs)
    at = field_of or (lambda k: f"{name}[{k}]")
    p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if src.is_geographic:
        bad = ~((np.abs(p[:, 0]) <= 180.0) & (np.abs(p[:, 1]) <= 90.0))
        if bad.any():
            k = int(np.argmax(bad))
            raise field_error(
                at(k),
                f"({p[k, 0]:g}, {p[k, 1]:g}) is not a longitude, latitude in degrees",
                f"longitude in [-180, 180], latitude in [-90, 90] ({src.name})",
            )
    e, n = _transformer(src.srs, georef.crs).transform(p[:, 0], p[:, 1])
    x = np.asarray(e, dtype=np.float64) - georef.origin[0]
    y = np.asarray(n, dtype=np.float64) - georef.origin[1]
    out = np.stack([x, y], axis=-1)
    lost = ~(np.isfinite(out).all(axis=1) & (np.abs(out) <= MAX_ABS).all(axis=1))
    if lost.any():
        k = int(np.argmax(lost))
        raise field_error(
            at(k),
            f"({p[k, 0]:g}, {p[k, 1]:g}) in {src.name} does not project into {georef.crs} within the world's range",
            f"a position inside the area of use of both CRSs (world |x|, |y| <= {MAX_ABS:g})",
        )
    return out


def utm_crs(lon: float, lat: float) -> str:
    """The WGS 84 UTM zone of a point, as ``"EPSG:326ZZ"`` (north) or ``"EPSG:327ZZ"`` (south).

    The standard 6-degree zones (zone = floor((lon + 180) / 6) + 1), without the Norway/Svalbard
    exceptions (a metric frame, not a map sheet: any zone near the area is metric)."""
    if not (math.isfinite(lon) and math.isfinite(lat) and -180.0 <= lon <= 180.0 and -80.0 <= lat <= 84.0):
        raise ScenarioError(
            f"utm_crs: ({lon}, {lat}) has no UTM zone; allowed: longitude in [-180, 180], latitude in [-80, 84]"
        )
    zone = min(int((lon + 180.0) // 6.0) + 1, 60)
    return f"EPSG:{32600 + zone if lat >= 0 else 32700 + zone}"


def metric_penalty(box: ArrayLike) -> tuple[float, float]:
    """(constant, slope): the smallest penalty constant a metric scenario with map box ``box``
    ((3, 2) [[x0, x1], [y0, y1], [z0, z1]], metres) may use, ``1e4 * s**2``, and the slope
    ``1e3 * s`` per metre of violation depth, where ``s = max(1, largest span / 100)``: the paper's
    1e4 and 1e3 scaled as J_height (span squared) and a violation depth (span) grow."""
    b = np.asarray(box, dtype=np.float64).reshape(3, 2)
    s = max(1.0, float(np.max(b[:, 1] - b[:, 0])) / 100.0)
    return 1e4 * s * s, 1e3 * s


def scenario_frame(sc: Scenario) -> dict[str, Any]:
    """What result files carry about a scenario's frame: ``{"units": ...}`` plus ``"georef":
    {"crs", "origin"}`` when it has one (JSON-able)."""
    frame: dict[str, Any] = {"units": sc.units}
    if sc.georef is not None:
        frame["georef"] = sc.georef.to_toml()
    return frame
