"""Buildings: extruded polygons (a footprint and a height), validated by shapely, from TOML or GeoJSON.

A building is a prism: its footprint (a simple polygon, optionally with holes: courtyards) extruded
from below the ground up to its **roof**. The roof is absolute,

    roof = height + the lowest ground height at the footprint's outer vertices,

so ``height`` is the building's height above the lowest corner of its plot (on flat ground simply its
height) and the prism is well defined over any ground: it spans every z <= roof over the footprint
(underground parts lie inside the terrain anyway). A point is inside a building when it is inside the
footprint by the even-odd crossing rule (:func:`inside_rings`; a point on a wall counts by the rule's
half-open convention) and its z is at most the roof.

TOML (``[[threats.building]]``, one table per building; ``holes`` optional)::

    [[threats.building]]
    footprint = [[x, y], [x, y], [x, y], ...]       # >= 3 vertices, not closed (a closing repeat is dropped)
    height = h                                      # > 0, world units above the lowest corner
    holes = [[[x, y], ...], ...]                    # inner rings, each >= 3 vertices

or a GeoJSON file of footprints (``threats.buildings = "city.geojson"``): a FeatureCollection whose
features are Polygons or MultiPolygons (one building per polygon) with a number ``height`` in their
properties. Its coordinates depend on the scenario:

* a georeferenced scenario (``[map.georef]`` or ``[terrain] dem``): the file's CRS, WGS 84 longitude,
  latitude in degrees (RFC 7946, the GeoJSON CRS) unless a ``crs`` member of the 2008 GeoJSON form
  (``"crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32616"}}``, as GDAL writes
  it) names another, geographic or projected; pyproj projects them into world x, y (metres from the
  georef's origin);
* a scenario without a georeference: the map's x, y (world units) as they are; a file with a ``crs``
  member is refused there (nothing to project it onto).

Both may be given: the file's buildings come first. Saving a scenario writes every building inline
(world x, y), so a saved scenario needs no side file.

Every bad building raises one :class:`ScenarioError` naming it (``buildings[i] (TOML
threats.building[i])``, or the GeoJSON feature) and what is allowed: shapely's validity check refuses a
self-intersecting ring, fewer than 3 distinct vertices or a zero area; a height must be in (0, 1e9];
counts are capped by ``LIMITS["buildings"]`` and ``LIMITS["building_vertices"]``, a file by
``LIMITS["geojson_bytes"]`` (checked before it is read).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uavplan_env.scenario.fields import (
    LIMITS,
    MAX_ABS,
    ScenarioError,
    as_float,
    check_regular_file,
    field_error,
    is_sequence,
    readonly,
    shorten,
)
from uavplan_env.scenario.geo import LONLAT_CRS, MAX_CRS_CHARS, Georef, project_xy

__all__ = ["Buildings", "inside_rings", "project", "read_geojson"]


def _ring(name: str, value: Any) -> np.ndarray:
    """A ring [[x, y], ...] as a read-only (k, 2) float64 array, without a closing repeat."""
    allowed = f"a list of 3 to {LIMITS['building_vertices']} vertices [x, y] (finite, magnitude <= {MAX_ABS:g})"
    if not is_sequence(value):
        raise field_error(name, f"expected a list of vertices [x, y], got {shorten(value)}", allowed)
    if len(value) > LIMITS["building_vertices"] + 1:  # counted before any vertex is read (+1: a closing repeat)
        raise field_error(name, f"{len(value)} vertices", allowed)
    rows = []
    for k, v in enumerate(value):
        if not is_sequence(v) or len(v) != 2:
            raise field_error(f"{name}[{k}]", f"expected [x, y], got {shorten(v)}", "two numbers [x, y]")
        rows.append([as_float(f"{name}[{k}]", c, -MAX_ABS, MAX_ABS) for c in v])
    ring = np.array(rows, dtype=np.float64).reshape(-1, 2)
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    if len(ring) < 3 or len(ring) > LIMITS["building_vertices"]:
        raise field_error(name, f"{len(ring)} distinct vertices", allowed)
    return readonly(ring)


def _check_polygon(name: str, outer: np.ndarray, holes: Sequence[np.ndarray]) -> None:
    """shapely's validity checks: no self-intersection, rings that do not cross, a positive area."""
    import shapely

    allowed = "a simple polygon of positive area (shapely's is_valid: no self-intersection, holes inside it)"
    try:
        poly = shapely.Polygon(outer, holes=list(holes) or None)
    except (ValueError, shapely.errors.GEOSException) as exc:
        raise field_error(name, f"not a polygon ({exc})", allowed) from None
    if not poly.is_valid:
        raise field_error(name, f"invalid footprint: {shapely.is_valid_reason(poly)}", allowed)
    if not poly.area > 0.0:
        raise field_error(name, "zero area", allowed)


@dataclass(frozen=True, eq=False)
class Buildings:
    """The buildings of a scenario: ``footprints`` (n tuples: each the outer ring (k, 2) then its holes
    (k_h, 2)), ``heights`` (n,) > 0 (world units above the lowest outer vertex's ground; see the module
    docstring for the roof). Arrays are read-only float64. Built validated by :meth:`from_tables`."""

    footprints: tuple[tuple[np.ndarray, ...], ...] = ()
    heights: np.ndarray = field(default_factory=lambda: readonly(np.zeros(0)))

    def __len__(self) -> int:
        return len(self.footprints)

    def __repr__(self) -> str:
        return f"Buildings({len(self)} buildings)"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Buildings) or len(self) != len(other):
            return False
        if not np.array_equal(self.heights, other.heights):
            return False
        return all(
            len(a) == len(b) and all(np.array_equal(r, s) for r, s in zip(a, b, strict=True))
            for a, b in zip(self.footprints, other.footprints, strict=True)
        )

    def __hash__(self) -> int:
        return hash((self.heights.tobytes(), tuple(r.tobytes() for rings in self.footprints for r in rings)))

    @staticmethod
    def from_tables(tables: Any, name: str = "buildings", offset: int = 0) -> Buildings:
        """Validated buildings from a list of tables ``{"footprint": [[x, y], ...], "height": h,
        "holes": [...]}`` (TOML ``[[threats.building]]``) or of ``(footprint, height)`` pairs;
        ``name[offset + i]`` names table i in errors."""
        if tables is None:
            return Buildings()
        if isinstance(tables, Buildings):
            return tables
        allowed = "a list of tables {footprint = [[x, y], ...], height = h, holes = [...] (optional)}"
        if not is_sequence(tables):
            raise field_error(name, f"expected a list of buildings, got {shorten(tables)}", allowed)
        if offset + len(tables) > LIMITS["buildings"]:  # counted before any building is read
            raise field_error(
                name, f"{offset + len(tables)} buildings", f"at most {LIMITS['buildings']} (LIMITS['buildings'])"
            )
        rings: list[tuple[np.ndarray, ...]] = []
        heights: list[float] = []
        for i, t in enumerate(tables):
            nm = f"{name}[{offset + i}]"
            if isinstance(t, dict):
                bad = sorted(set(t) - {"footprint", "height", "holes"})
                if bad:
                    raise field_error(nm, f"unknown key(s) {shorten(bad)}", "footprint, height, holes")
                for req in ("footprint", "height"):
                    if req not in t:
                        raise field_error(nm, f"missing {req!r}", allowed)
                fp, h, holes = t["footprint"], t["height"], t.get("holes", ())
            elif is_sequence(t) and len(t) == 2:
                (fp, h), holes = t, ()
            else:
                raise field_error(nm, f"expected a table, got {shorten(t)}", allowed)
            outer = _ring(f"{nm}.footprint", fp)
            if not is_sequence(holes) or len(holes) > LIMITS["building_vertices"]:
                raise field_error(f"{nm}.holes", f"got {shorten(holes)}", "a list of rings [[x, y], ...]")
            inner = tuple(_ring(f"{nm}.holes[{k}]", r) for k, r in enumerate(holes))
            if sum(len(r) for r in (outer, *inner)) > LIMITS["building_vertices"]:
                raise field_error(
                    nm,
                    f"{sum(len(r) for r in (outer, *inner))} vertices in all",
                    f"at most {LIMITS['building_vertices']} vertices per building, holes included",
                )
            _check_polygon(f"{nm}.footprint", outer, inner)
            heights.append(as_float(f"{nm}.height", h, 0.0, MAX_ABS, lo_open=True))
            rings.append((outer, *inner))
        return Buildings(tuple(rings), readonly(np.array(heights, dtype=np.float64)))

    def __add__(self, other: Buildings) -> Buildings:
        return Buildings(self.footprints + other.footprints, readonly(np.concatenate([self.heights, other.heights])))

    def to_tables(self) -> list[dict[str, Any]]:
        """The TOML tables ``[[threats.building]]`` of these buildings (round trip exact)."""
        out = []
        for rings, h in zip(self.footprints, self.heights, strict=True):
            t: dict[str, Any] = {"footprint": rings[0].tolist(), "height": float(h)}
            if len(rings) > 1:
                t["holes"] = [r.tolist() for r in rings[1:]]
            out.append(t)
        return out

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """``(edges (n_edges, 4) x0, y0, x1, y1 of every ring's edges, building by building; start
        (n + 1,) int64: building b's edges are rows start[b]:start[b + 1])``."""
        rows = []
        start = [0]
        for rings in self.footprints:
            for r in rings:
                rows.append(np.concatenate([r, np.roll(r, -1, axis=0)], axis=1))
            start.append(start[-1] + sum(len(r) for r in rings))
        e = np.concatenate(rows) if rows else np.zeros((0, 4))
        return e, np.array(start, dtype=np.int64)

    def bbox(self) -> np.ndarray:
        """(n, 4) xlo, xhi, ylo, yhi of each footprint."""
        if not len(self):
            return np.zeros((0, 4))
        return np.array([[r[:, 0].min(), r[:, 0].max(), r[:, 1].min(), r[:, 1].max()] for r, *_ in self.footprints])

    def roofs(self, ground: Any) -> np.ndarray:
        """(n,) absolute roof heights: ``height`` + the lowest ``ground(x, y)`` at the outer vertices."""
        if not len(self):
            return np.zeros(0)
        xy = np.concatenate([r[0] for r in self.footprints])
        g = np.asarray(ground(xy[:, 0], xy[:, 1]), dtype=np.float64)
        counts = np.array([len(r[0]) for r in self.footprints])
        low = np.minimum.reduceat(g, np.concatenate([[0], np.cumsum(counts)[:-1]]))
        return self.heights + low


def inside_rings(px: np.ndarray, py: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Even-odd crossing rule: is each point (px, py) (...,) inside the rings whose edges are ``edges``
    (..., k, 4) x0, y0, x1, y1 (broadcast; rows of NaN never cross)? The rule the cost kernel compiles
    (``uavplan_env._kernels.inside_rings``): an edge toggles when it straddles the point's y
    (half-open: ``(y0 > py) != (y1 > py)``) and crosses the horizontal ray to the point's right."""
    ax, ay, bx, by = (edges[..., i] for i in range(4))
    qx = px[..., None]
    qy = py[..., None]
    straddle = (ay > qy) != (by > qy)
    with np.errstate(invalid="ignore", divide="ignore"):
        xc = ax + (qy - ay) * (bx - ax) / np.where(straddle, by - ay, 1.0)
    return np.asarray((np.sum(straddle & (qx < xc), axis=-1) % 2) == 1)


def read_geojson(path: str, name: str = "buildings", georef: Georef | None = None) -> list[dict[str, Any]]:
    """The building tables of a GeoJSON file (a FeatureCollection of Polygon / MultiPolygon features
    with a number ``height`` property), in file order; validated by :meth:`Buildings.from_tables`.
    With ``georef`` the coordinates are in the file's CRS (WGS 84 lon/lat unless a ``crs`` member
    names another) and come back projected into world x, y (pyproj); without one they are world x, y
    and a file naming a CRS is refused (module docstring). The file's kind and size are checked before
    it is read (``LIMITS["geojson_bytes"]``)."""
    check_regular_file(name, path, LIMITS["geojson_bytes"])
    allowed = "a GeoJSON FeatureCollection of Polygon/MultiPolygon features with a number 'height' property"
    try:
        doc = json.loads(Path(path).read_bytes())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise field_error(name, f"{path!r} is not readable JSON ({shorten(str(exc), 120)})", allowed) from None
    except RecursionError:
        raise field_error(name, f"{path!r} is nested too deeply", allowed) from None
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection" or not isinstance(doc.get("features"), list):
        raise field_error(name, f"{path!r} is not a GeoJSON FeatureCollection", allowed)
    feats = doc["features"]
    if len(feats) > LIMITS["buildings"]:
        raise field_error(name, f"{len(feats)} features", f"at most {LIMITS['buildings']} (LIMITS['buildings'])")
    tables: list[dict[str, Any]] = []
    for i, f in enumerate(feats):
        nm = f"{name} feature[{i}]"
        geom = f.get("geometry") if isinstance(f, dict) else None
        props = f.get("properties") if isinstance(f, dict) else None
        if not isinstance(geom, dict) or geom.get("type") not in ("Polygon", "MultiPolygon"):
            got = geom.get("type") if isinstance(geom, dict) else shorten(geom)
            raise field_error(nm, f"geometry {got!r}", "a Polygon or MultiPolygon geometry")
        h = props.get("height") if isinstance(props, dict) else None
        if h is None:
            raise field_error(f"{nm}.properties.height", "missing", "a number > 0 (world units above the ground)")
        polys: Any = geom.get("coordinates")
        if not is_sequence(polys):
            raise field_error(nm, "coordinates missing", allowed)
        poly: Any
        for poly in polys if geom["type"] == "MultiPolygon" else [polys]:
            if not is_sequence(poly) or not len(poly):
                raise field_error(nm, f"polygon {shorten(poly)}", "a list of rings [[x, y], ...]")
            if len(tables) >= LIMITS["buildings"]:
                raise field_error(name, "more polygons than allowed", f"at most {LIMITS['buildings']} buildings")
            # GeoJSON positions may carry a third number (altitude): only x, y are read
            rings = [[p[:2] if is_sequence(p) else p for p in r] if is_sequence(r) else r for r in poly]
            tables.append({"footprint": rings[0], "height": h, "holes": rings[1:]})
    crs = _file_crs(doc, name)
    if georef is None:
        if crs is not None:
            raise field_error(
                f"{name} crs",
                f"the file names the CRS {shorten(crs)} but the scenario has no georeference to project it onto",
                "a georeferenced scenario ([map.georef] or [terrain] dem), or a file without a 'crs' member "
                "whose coordinates are the map's x, y",
            )
        return tables
    return project(Buildings.from_tables(tables, name), georef, crs or LONLAT_CRS, name).to_tables()


def _file_crs(doc: dict[str, Any], name: str) -> str | None:
    """The CRS a GeoJSON document names in its 2008-style ``crs`` member
    (``{"type": "name", "properties": {"name": ...}}``), or None (RFC 7946: WGS 84 lon/lat)."""
    if "crs" not in doc:
        return None
    c = doc["crs"]
    props = c.get("properties") if isinstance(c, dict) else None
    crs = props.get("name") if isinstance(props, dict) else None
    if not (isinstance(c, dict) and c.get("type") == "name" and isinstance(crs, str) and 0 < len(crs) <= MAX_CRS_CHARS):
        raise field_error(
            f"{name} crs",
            f"got {shorten(c)}",
            'a named CRS {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32616"}}, or no crs '
            "member (WGS 84 longitude, latitude)",
        )
    return crs


def project(buildings: Buildings, georef: Georef, crs: str, name: str = "buildings") -> Buildings:
    """``buildings`` whose footprints are in ``crs`` (longitude, latitude for a geographic CRS),
    projected into the world x, y of ``georef`` by pyproj (one batched transform); heights unchanged.
    A vertex that is not a longitude, latitude or does not project is one ScenarioError naming the
    building (``name[i].footprint``); the result is validated again (:meth:`Buildings.from_tables`)."""
    if not len(buildings):
        return buildings
    rings = [r for b in buildings.footprints for r in b]
    counts = np.array([len(r) for r in rings])
    owner = np.repeat(np.arange(len(buildings)), [sum(len(r) for r in b) for b in buildings.footprints])
    world = project_xy(georef, crs, np.concatenate(rings), name, lambda k: f"{name}[{owner[k]}].footprint vertex")
    parts = np.split(world, np.cumsum(counts)[:-1])
    tables, i = [], 0
    for b, h in zip(buildings.footprints, buildings.heights, strict=True):
        mine = parts[i : i + len(b)]
        i += len(b)
        tables.append({"footprint": mine[0].tolist(), "height": float(h), "holes": [r.tolist() for r in mine[1:]]})
    return Buildings.from_tables(tables, name)


def load_buildings(inline: Any, file: Any, base_dir: Path | None, georef: Georef | None = None) -> Buildings:
    """The buildings of a TOML document: ``threats.buildings`` (a GeoJSON path, resolved from
    ``base_dir``; projected through ``georef`` when the scenario has one) first, then the
    ``[[threats.building]]`` tables (world x, y)."""
    from_file = Buildings()
    if file is not None:
        if not isinstance(file, str) or not file or len(file) > LIMITS["path"] or "\0" in file:
            raise ScenarioError(
                f"threats.buildings: expected a GeoJSON path string, got {shorten(file)}; allowed: a path "
                f"of 1 to {LIMITS['path']} characters"
            )
        p = Path(file)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        from_file = Buildings.from_tables(read_geojson(str(p), "threats.buildings", georef), "threats.buildings")
    if inline is None:
        return from_file
    return from_file + Buildings.from_tables(inline, "buildings", offset=len(from_file))
