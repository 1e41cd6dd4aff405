"""Validated coercion of scenario fields: the one error type and the checks that name each field.

Every bad value raises one :class:`ScenarioError` naming the field as its TOML key and the allowed
range. Numbers that describe the world (coordinates, sizes, heights) are bounded by
:data:`MAX_ABS` = 1e9: with a 100-unit map that is far beyond any sensible input, and it keeps
every square and sum the cost model forms finite (``1e9**2 * 1e4`` samples is ~1e22), so a
scenario that loads can never produce an overflowing (non-finite) cost.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uavplan_env.errors import ScenarioError

__all__ = [
    "LIMITS",
    "MAX_ABS",
    "MAX_PENALTY",
    "MAX_SPEED",
    "MIN_SPEED",
    "N_WAYPOINTS",
    "SCHEMA",
    "TERRAIN_KEYS",
    "SETTING_RANGES",
    "TOP_LEVEL",
    "UAV_SETTINGS",
    "ScenarioError",
    "as_choice",
    "as_float",
    "as_int",
    "as_range",
    "as_table",
    "check_regular_file",
    "field_error",
    "is_sequence",
    "readonly",
    "shorten",
]

#: Largest magnitude accepted for a world number (coordinate, radius, height, width, clearance).
MAX_ABS = 1e9
#: Largest violation constant and slope: ``1e15 + 1e15 * depth`` stays finite for any depth.
MAX_PENALTY = 1e15
#: Size caps on a scenario, checked before anything costly (docs/model.md, "Limits"). Rows are
#: counted before any row is read; a file's size and kind before it is opened; a grid's shape from
#: its .npy header before its data is read.
#: the range of ``path.n_waypoints`` (waypoints per UAV), read by the scenario and by the envs' argument
N_WAYPOINTS: tuple[int, int] = (2, 200)

LIMITS: dict[str, int] = {
    "starts": 1024,  # UAVs ([[uav]] tables)
    "goals": 1024,
    "peaks": 10_000,  # terrain.peaks rows
    "radars": 10_000,  # threats.radars rows
    "nofly": 10_000,  # threats.nofly rows
    "buildings": 10_000,  # [[threats.building]] tables plus the GeoJSON file's polygons
    "building_vertices": 1024,  # vertices of one building (outer ring and holes)
    "geojson_bytes": 32 * 1024 * 1024,  # the threats.buildings GeoJSON file
    "grid_cells": 4096 * 4096,  # terrain.grid: ny * nx nodes (16.8 M, 134 MB as float64)
    "grid_bytes": 4096 * 4096 * 8 + 65_536,  # the .npy file
    "dem_cells": 16384 * 16384,  # terrain.dem: width * height from the GeoTIFF's header (268 M cells)
    "dem_bytes": 4 * 1024**3,  # terrain.dem: the GeoTIFF file (4 GiB)
    "toml_bytes": 16 * 1024 * 1024,  # a scenario TOML file
    "toml_depth": 8,  # nesting of tables/arrays (the schema needs 4)
    "name": 256,  # characters
    "description": 10_000,
    "path": 4096,  # characters of terrain.grid, threats.buildings
}


#: The TOML schema of a scenario, written once: table -> {TOML key: Scenario field}, in file order.
#: ``terrain.a`` .. ``terrain.g`` are the entries of ``terrain_constants``; ``terrain.grid`` and
#: ``terrain.grid_extent`` together make ``height_grid``; ``uav`` is an array of tables, each holding
#: one row of every field it names: ``start`` and ``goal`` (required) and the UAV's own settings
#: (optional, :data:`UAV_SETTINGS`). ``name`` and ``description`` are top-level keys. ``map.units`` and
#: ``map.georef`` (a sub-table ``[map.georef]`` with ``crs`` and ``origin``) are optional, x, y, z required.
#: ``threats.building`` (an array of tables, inline) and ``threats.buildings`` (a GeoJSON path) together
#: make ``buildings`` (:mod:`uavplan_env.scenario.buildings`).
TERRAIN_KEYS = ("a", "b", "c", "d", "e", "f", "g")
TOP_LEVEL = ("name", "description")
SCHEMA: dict[str, dict[str, str]] = {
    "map": {"x": "x_range", "y": "y_range", "z": "z_range", "units": "units", "georef": "georef"},
    "terrain": {
        **dict.fromkeys(TERRAIN_KEYS, "terrain_constants"),
        "combine": "terrain_combine",
        "peaks": "peaks",
        "grid": "height_grid",
        "grid_extent": "height_grid",
        # an elevation raster (GeoTIFF), read into height_grid and georef at load (scenario/dem.py)
        "dem": "height_grid",
        "dem_bounds": "height_grid",
        "dem_crs": "height_grid",
        "dem_nodata": "height_grid",
        "dem_cell": "height_grid",
    },
    "threats": {"radars": "radars", "nofly": "nofly", "building": "buildings", "buildings": "buildings"},
    "uav": {
        "start": "starts",
        "goal": "goals",
        "speed": "uav_speed",
        "theta_max_deg": "uav_theta_max_deg",
        "climb_max_deg": "uav_climb_max_deg",
    },
    "path": {
        "n_waypoints": "n_waypoints",
        "n_samples": "n_samples",
        "theta_max_deg": "theta_max_deg",
        "climb_max_deg": "climb_max_deg",
        "min_clearance": "min_clearance",
    },
    "cost": {"weights": "weights"},
    "fleet": {"speed": "speed", "safe_separation": "safe_separation", "timing": "timing"},
    "penalty": {"mode": "penalty_mode", "constant": "penalty", "slope": "penalty_slope"},
}


#: The settings a [[uav]] table may give for its UAV: its TOML key -> the fleet-wide Scenario field
#: it overrides (a UAV that does not give one flies with the fleet-wide value, which has the same
#: TOML key in [fleet] or [path]: ``fleet.speed``, ``path.theta_max_deg``, ``path.climb_max_deg``).
UAV_SETTINGS: dict[str, str] = {k: k for k in SCHEMA["uav"] if k not in ("start", "goal")}
#: The range of a UAV's speed, (MIN_SPEED, MAX_SPEED] world units per time unit (speed 5e-324 beside
#: 1e9 made the clock's speed ratio 0: a division by zero in one backend, "feasible" in the other).
MIN_SPEED = 1e-6
MAX_SPEED = 1e6
#: The valid range of each fleet-wide setting a UAV may override, (low, high), low excluded: written
#: once for the [fleet]/[path] value and every [[uav]] value.
SETTING_RANGES: dict[str, tuple[float, float]] = {
    # world units per time unit (m/s in a metric scenario); within a fleet the slowest flies at
    # >= 1e-12 of the fastest's speed, so both cost backends' clocks (L / (v / v_max)) stay finite and agree
    "speed": (MIN_SPEED, MAX_SPEED),
    "theta_max_deg": (0.0, 180.0),  # degrees
    "climb_max_deg": (0.0, 90.0),  # degrees; 90: no climb limit
}
#: Scenario field -> its [[uav]] TOML key ("starts" -> "start", "uav_speed" -> "speed").
_UAV_KEY = {name: key for key, name in SCHEMA["uav"].items()}


def _toml_keys() -> dict[str, str]:
    """Scenario field -> its TOML key (the first key naming it), for error messages."""
    keys = {name: name for name in TOP_LEVEL}
    for table, entries in SCHEMA.items():
        for key, name in entries.items():
            keys.setdefault(name, f"{table}.{key}")
    keys["terrain_constants"] = "terrain.a..g"
    return keys


# flat Scenario field -> TOML key (used in error messages so the user can find the field)
_TOML_KEY = _toml_keys()


def field_error(name: str, problem: str, allowed: str) -> ScenarioError:
    base = name.split("[")[0]
    if base in _UAV_KEY and "[" in name:  # row u of a per-UAV field: TOML uav[u].<key>
        idx = name[len(base) :].split("]")[0] + "]"
        key = f"uav{idx}.{_UAV_KEY[base]}"
        return ScenarioError(f"{name} (TOML {key}): {problem}; allowed: {allowed}")
    key = _TOML_KEY.get(base, base)
    suffix = name[len(name.split("[")[0]) :]
    label = name if key == name.split("[")[0] else f"{name} (TOML {key}{suffix})"
    return ScenarioError(f"{label}: {problem}; allowed: {allowed}")


def check_regular_file(name: str, path: str, max_bytes: int) -> int:
    """The size of ``path`` when it is a regular file of at most ``max_bytes``; else ScenarioError.

    Checked with ``os.stat`` before the file is opened, so a FIFO, a device or a directory is
    refused instead of read (a FIFO would block forever).
    """
    import os
    import stat

    if len(str(path)) > LIMITS["path"]:
        raise field_error(
            name, f"the path has {len(str(path))} characters", f"a path of at most {LIMITS['path']} characters"
        )
    try:
        st = os.stat(path)
    except (OSError, ValueError) as exc:
        why = getattr(exc, "strerror", None) or str(exc)
        raise field_error(name, f"cannot read {str(path)!r}: {why}", "an existing regular file") from None
    if not stat.S_ISREG(st.st_mode):
        raise field_error(name, f"{str(path)!r} is not a regular file (a FIFO, device or directory)", "a regular file")
    if st.st_size > max_bytes:
        raise field_error(name, f"{str(path)!r} is {st.st_size} bytes", f"a file of at most {max_bytes} bytes")
    return int(st.st_size)


def is_sequence(value: Any) -> bool:
    return isinstance(value, (list, tuple, np.ndarray))


def readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True)
    a.setflags(write=False)
    return a


def as_table(name: str, value: Any, ncol: int, cols: str) -> np.ndarray:
    """Coerce a list of rows (or an array) to a finite (n, ncol) float64 array."""
    if value is None:
        value = ()
    if not is_sequence(value):
        raise field_error(
            name,
            f"expected a list of rows [{cols}], got {type(value).__name__} {shorten(value)}",
            f"a list of rows of {ncol} numbers [{cols}]",
        )
    cap = LIMITS.get(name)
    if cap is not None and len(value) > cap:  # counted before any row is read
        raise field_error(name, f"{len(value)} rows", f"at most {cap} rows (LIMITS[{name!r}])")
    if isinstance(value, np.ndarray):
        arr = value
    else:
        rows = list(value)
        for i, row in enumerate(rows):
            if not is_sequence(row):
                raise field_error(
                    f"{name}[{i}]",
                    f"expected a list of {ncol} numbers [{cols}], got {shorten(row)}",
                    f"{ncol} numbers [{cols}]",
                )
            if len(row) != ncol:
                raise field_error(
                    f"{name}[{i}]", f"expected {ncol} numbers [{cols}], got {len(row)}", f"{ncol} numbers [{cols}]"
                )
            for v in row:
                if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                    raise field_error(
                        f"{name}[{i}]",
                        f"expected numbers, got {shorten(v)} ({type(v).__name__})",
                        f"{ncol} numbers [{cols}]",
                    )
                if isinstance(v, int) and abs(v) > MAX_ABS:
                    raise field_error(
                        f"{name}[{i}]",
                        f"a number is too large ({shorten(v)})",
                        f"finite numbers of magnitude <= {MAX_ABS:g}",
                    )
        arr = np.array(rows, dtype=np.float64).reshape(len(rows), ncol)
    if arr.dtype.kind not in "iuf":
        raise field_error(name, f"expected numbers, got dtype {arr.dtype}", f"(n, {ncol}) numbers [{cols}]")
    arr = np.asarray(arr, dtype=np.float64)
    if arr.size == 0:
        arr = arr.reshape(0, ncol)
    if arr.ndim != 2 or arr.shape[1] != ncol:
        raise field_error(name, f"expected shape (n, {ncol}), got {arr.shape}", f"(n, {ncol}) numbers [{cols}]")
    if not np.all(np.isfinite(arr)):
        raise field_error(name, "contains a non-finite number", "finite numbers")
    if arr.size and float(np.abs(arr).max()) > MAX_ABS:
        raise field_error(
            name,
            f"a number is too large ({float(np.abs(arr).max()):.3g})",
            f"finite numbers of magnitude <= {MAX_ABS:g}",
        )
    return readonly(arr)


def as_float(
    name: str,
    value: Any,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    allowed: str | None = None,
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise field_error(
            name, f"expected a number, got {shorten(value)} ({type(value).__name__})", allowed or "a number"
        )
    rng = allowed or (
        f"{'(' if lo_open else '['}{lo if lo is not None else '-inf'}, "
        f"{hi if hi is not None else 'inf'}{']' if hi is not None else ')'}"
    )
    try:
        v = float(value)
    except OverflowError:  # an integer beyond float range (TOML allows any number of digits)
        raise field_error(name, f"too large, got {shorten(value)}", rng) from None
    if not math.isfinite(v):
        raise field_error(name, f"must be finite, got {v}", rng)
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise field_error(name, f"out of range, got {v}", rng)
    if hi is not None and v > hi:
        raise field_error(name, f"out of range, got {v}", rng)
    return v


def as_int(name: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise field_error(
            name, f"expected an integer, got {shorten(value)} ({type(value).__name__})", f"an integer in [{lo}, {hi}]"
        )
    v = int(value)
    if not lo <= v <= hi:
        raise field_error(name, f"out of range, got {shorten(v)}", f"an integer in [{lo}, {hi}]")
    return v


def shorten(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters (a 4,000-digit integer stays one short line)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def as_range(name: str, value: Any) -> tuple[float, float]:
    if not is_sequence(value) or len(value) != 2:
        raise field_error(name, f"expected [min, max], got {shorten(value)}", "two numbers min < max")
    allowed = f"two finite numbers min < max, of magnitude <= {MAX_ABS:g}"
    lo = as_float(name, value[0], -MAX_ABS, MAX_ABS, allowed=allowed)
    hi = as_float(name, value[1], -MAX_ABS, MAX_ABS, allowed=allowed)
    if not lo < hi:
        raise field_error(name, f"min must be < max, got [{lo}, {hi}]", "two numbers min < max")
    return (lo, hi)


def as_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise field_error(name, f"got {shorten(value)}", " | ".join(repr(c) for c in choices))
    return value
