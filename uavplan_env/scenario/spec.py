"""The planning world as data: a frozen, validated :class:`Scenario`, loaded from and saved to TOML.

A scenario fixes everything the cost model needs: the map box, the terrain (analytic sin/cos
baseline plus Gaussian peaks, or a user height grid), the threats (radar hemispheres and no-fly
cylinders), the fleet (one start and one goal per UAV) and the cost settings (weights, turn
limit, clearance, waypoint and sample counts, speed, separation, penalties).

Coordinates are unitless by default (``[map] units = "unit"``, errata E5): the paper's "100 km" map
is the box [0, 100]^3. With ``units = "m"`` they are metres (speeds m/s, clearance and separation
metres) and ``[map.georef]`` may place the box on the earth (:mod:`uavplan_env.scenario.geo`:
``crs``, ``origin``; world z is then metres above mean sea level).

Array-valued fields are stored as read-only float64 arrays:

=================  ============  ===========================================================
field              shape         columns
=================  ============  ===========================================================
``starts``         (n_uav, 3)    x, y, z of each UAV's start
``goals``          (n_uav, 3)    x, y, z of each UAV's goal
``peaks``          (n_peak, 5)   x_i, y_i, h_i, xs_i, ys_i (centre, height, x/y decay widths)
``radars``         (n_radar, 3)  x, y, R: a hemisphere of radius R centred on the ground (x, y, 0)
``nofly``          (n_nofly, 4)  x, y, R, H: a vertical cylinder of radius R from z = 0 to z = H
=================  ============  ===========================================================

``buildings`` is a :class:`~uavplan_env.scenario.buildings.Buildings` (footprint polygons and
heights; each an extruded prism up to its roof, ``height`` above the lowest ground at its outer
vertices: :mod:`uavplan_env.scenario.buildings`); :attr:`Scenario.building_roofs` are the roofs.

TOML layout (every key but ``map`` and ``[[uav]]`` is optional; defaults in :data:`DEFAULTS`)::

    name = "paper-single"
    description = "..."
    [map]      x = [0, 100]   y = [0, 100]   z = [0, 100]   units = "unit"      # or "m"
    [map.georef]  crs = "EPSG:32616"   origin = [easting, northing]          # optional, metres only
    [terrain]  a = 1.0 ... g = 1.0   combine = "max"   peaks = [[x, y, h, xs, ys], ...]
               grid = "heights.npy"   grid_extent = [x0, x1, y0, y1]      # optional user grid
    [threats]  radars = [[x, y, R], ...]   nofly = [[x, y, R, H], ...]
               buildings = "city.geojson"                                 # optional footprints file
    [[threats.building]]  footprint = [[x, y], ...]   height = h          # one table per building
    [[uav]]    start = [x, y, z]   goal = [x, y, z]                       # one table per UAV
               start_lonlat = [lon, lat, agl]   goal_lonlat = [...]       # or these, with a georeference
               speed = 1.5   theta_max_deg = 40.0   climb_max_deg = 30.0   # optional, the UAV's own
    [path]     n_waypoints = 10   n_samples = 100   theta_max_deg = 60.0   climb_max_deg = 45.0
               min_clearance = 3.0
    [cost]     weights = [0.4, 0.4, 0.2]
    [fleet]    speed = 1.0   safe_separation = 5.0   timing = "constant-speed"
    [penalty]  mode = "finite"   constant = 1e4   slope = 1e3

A UAV's own ``speed`` / ``theta_max_deg`` / ``climb_max_deg`` (fields ``uav_speed``,
``uav_theta_max_deg``, ``uav_climb_max_deg``: None, or one entry per UAV, None where it flies with
the fleet-wide value) fall back to ``[fleet] speed`` / ``[path] theta_max_deg`` / ``climb_max_deg``;
:meth:`Scenario.uav_setting` resolves them.

Every bad input raises one :class:`ScenarioError` naming the field (as its TOML key) and the
allowed range.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any, cast

import numpy as np

from uavplan_env.scenario.buildings import Buildings, inside_rings, load_buildings
from uavplan_env.scenario.fields import (
    LIMITS,
    MAX_ABS,
    MAX_PENALTY,
    N_WAYPOINTS,
    SCHEMA,
    SETTING_RANGES,
    TERRAIN_KEYS,
    TOP_LEVEL,
    UAV_SETTINGS,
    ScenarioError,
    check_regular_file,
    readonly,
)
from uavplan_env.scenario.fields import as_choice as _as_choice
from uavplan_env.scenario.fields import as_float as _as_float
from uavplan_env.scenario.fields import as_int as _as_int
from uavplan_env.scenario.fields import as_range as _as_range
from uavplan_env.scenario.fields import as_table as _as_table
from uavplan_env.scenario.fields import field_error as _err
from uavplan_env.scenario.fields import is_sequence as _is_sequence
from uavplan_env.scenario.fields import shorten as _short
from uavplan_env.scenario.geo import LONLAT_CRS, UNITS, Georef, metric_penalty, project_xy
from uavplan_env.scenario.terrain import HeightGrid, Terrain

__all__ = [
    "Buildings",
    "DEFAULTS",
    "Georef",
    "HeightGrid",
    "Scenario",
    "ScenarioError",
    "list_scenarios",
    "load_scenario",
    "save_scenario",
]


#: Defaults of every optional setting, with the reason for each (the paper gives none; errata E6).
DEFAULTS: dict[str, Any] = {
    # a..g = 1: the public MATLAB template's values; the baseline then varies by about +-4.3,
    # a gentle ground under the Gaussian peaks, which dominate (docs/model.md, "Defaults and why").
    "terrain_constants": (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0),
    # max(baseline, sum of peaks): the template's combination; keeps the ground visible
    # between peaks instead of raising the whole map.
    "terrain_combine": "max",
    # w = (0.4, 0.4, 0.2): the template's weights; they put the paper-single costs in the
    # paper's 150-250 range (errata E6).
    "weights": (0.4, 0.4, 0.2),
    # 60 degrees: the middle of the limits seen in public code (45, 60, 65 degrees). It is read
    # between consecutive arc-length samples, i.e. a minimum turning radius (docs/model.md).
    "theta_max_deg": 60.0,
    # 45 degrees: the steepest flight-path angle (climb or dive) of any sample interval. Fixed-wing
    # UAVs climb at 10-20 degrees, multirotors far steeper; 45 keeps a path a small UAV can fly
    # without forbidding the climbs the paper's 10 -> 70 altitude change needs.
    "climb_max_deg": 45.0,
    # 3 units = 3 % of the 100-unit map span (public code uses 3-5 %).
    "min_clearance": 3.0,
    # 10 free waypoints: the upper end of the 5-10 seen in public code; the speed targets use it.
    "n_waypoints": 10,
    # 100 samples: ~1.5-unit spacing on a 150-unit path; thin obstacles are caught by exact
    # segment checks, not by denser sampling.
    "n_samples": 100,
    # speed 1 unit per time unit: a fleet sharing it has collision geometry independent of it (it
    # only scales arrival times); a UAV may fly at its own speed ([[uav]] speed), and then the
    # ratios of the speeds shape J_m.
    "speed": 1.0,
    # safe separation 5 units: the value used by the public multi-UAV templates.
    "safe_separation": 5.0,
    # constant speed on a shared clock (UAVs hover at their goal after arriving); "synchronous"
    # maps every UAV's arc length onto a common horizon so all arrive together.
    "timing": "constant-speed",
    # finite penalty (errata E4): 1e4 per violated constraint (public code uses 1e4) -- far above
    # any feasible cost (< 2e3 on a 100-unit map) -- plus 1e3 per unit of violation depth.
    "penalty_mode": "finite",
    "penalty": 1e4,
    "penalty_slope": 1e3,
}

_TIMINGS = ("constant-speed", "synchronous")
_COMBINES = ("max", "sum")
_MODES = ("finite", "strict")

_ARRAY_FIELDS = {
    "starts": (3, "x, y, z"),
    "goals": (3, "x, y, z"),
    "peaks": (5, "x, y, h, xs, ys"),
    "radars": (3, "x, y, R"),
    "nofly": (4, "x, y, R, H"),
}


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated planning world. See the module docstring for the fields, shapes and TOML keys.

    Construct directly (``Scenario(starts=[[0, 0, 10]], goals=[[100, 100, 70]], ...)``), from
    TOML (:func:`load_scenario`) or by changing one (``sc.replace(n_waypoints=8)``). Any bad
    value raises :class:`ScenarioError`.
    """

    starts: np.ndarray
    goals: np.ndarray
    name: str = "custom"
    description: str = ""
    x_range: tuple[float, float] = (0.0, 100.0)
    y_range: tuple[float, float] = (0.0, 100.0)
    z_range: tuple[float, float] = (0.0, 100.0)
    # "unit" (the paper's unitless box) or "m" (metres, m/s); the georeference of a metric scenario
    units: str = "unit"
    georef: Georef | None = None
    terrain_constants: tuple[float, ...] = DEFAULTS["terrain_constants"]
    terrain_combine: str = DEFAULTS["terrain_combine"]
    peaks: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    height_grid: HeightGrid | None = None
    radars: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    nofly: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    buildings: Buildings = field(default_factory=Buildings)
    weights: tuple[float, float, float] = DEFAULTS["weights"]
    theta_max_deg: float = DEFAULTS["theta_max_deg"]
    climb_max_deg: float = DEFAULTS["climb_max_deg"]
    min_clearance: float = DEFAULTS["min_clearance"]
    n_waypoints: int = DEFAULTS["n_waypoints"]
    n_samples: int = DEFAULTS["n_samples"]
    speed: float = DEFAULTS["speed"]
    safe_separation: float = DEFAULTS["safe_separation"]
    timing: str = DEFAULTS["timing"]
    penalty_mode: str = DEFAULTS["penalty_mode"]
    penalty: float = DEFAULTS["penalty"]
    penalty_slope: float = DEFAULTS["penalty_slope"]
    # each UAV's own settings ([[uav]] speed / theta_max_deg / climb_max_deg): None, or one entry
    # per UAV, None where the UAV flies with the fleet-wide value (read them via uav_setting)
    uav_speed: tuple[float | None, ...] | None = None
    uav_theta_max_deg: tuple[float | None, ...] | None = None
    uav_climb_max_deg: tuple[float | None, ...] | None = None

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        s = object.__setattr__
        for nm, low in (("name", 1), ("description", 0)):
            text, cap = getattr(self, nm), LIMITS[nm]
            allowed = f"a {'non-empty ' if low else ''}string of at most {cap} characters"
            if not isinstance(text, str) or len(text) < low:
                raise _err(nm, f"expected a {'non-empty ' if low else ''}string, got {_short(text)}", allowed)
            if len(text) > cap:
                raise _err(nm, f"{len(text)} characters", allowed)
        for nm in ("x_range", "y_range", "z_range"):
            s(self, nm, _as_range(nm, getattr(self, nm)))
        s(self, "units", _as_choice("units", self.units, UNITS))
        if self.georef is not None:
            if not isinstance(self.georef, Georef):
                raise _err(
                    "georef",
                    f"expected a Georef or None, got {type(self.georef).__name__}",
                    "Georef(crs, origin) or None",
                )
            if self.units != "m":
                raise _err("georef", f"a georeference needs map.units = 'm', got {self.units!r}", "units = 'm'")
        for nm, (ncol, cols) in _ARRAY_FIELDS.items():
            s(self, nm, _as_table(nm, getattr(self, nm), ncol, cols))
        tc = self.terrain_constants
        if not _is_sequence(tc) or len(tc) != 7:
            raise _err("terrain_constants", f"expected 7 numbers a..g, got {_short(tc)}", "7 finite numbers a..g")
        s(
            self,
            "terrain_constants",
            tuple(
                _as_float(f"terrain_constants[{k}]", v, -MAX_ABS, MAX_ABS)
                for k, v in zip(TERRAIN_KEYS, tc, strict=True)
            ),
        )
        s(self, "terrain_combine", _as_choice("terrain_combine", self.terrain_combine, _COMBINES))
        if self.height_grid is not None and not isinstance(self.height_grid, HeightGrid):
            raise _err(
                "height_grid",
                f"expected a HeightGrid or None, got {type(self.height_grid).__name__}",
                "HeightGrid(z, extent) or None",
            )
        self._validate_world()
        s(self, "buildings", Buildings.from_tables(self.buildings))
        # the roofs (absolute z) are derived once: height above the lowest ground at the outer vertices
        s(self, "_roofs", readonly(self.buildings.roofs(Terrain.from_scenario(self).height)))
        w: tuple[float, ...] = self.weights
        if not _is_sequence(w) or len(w) != 3:
            raise _err(
                "weights", f"expected [w1, w2, w3], got {_short(w)}", "three numbers in [0, 1] summing to 1, w3 > 0"
            )
        w = tuple(_as_float(f"weights[{i}]", v, 0.0, 1.0) for i, v in enumerate(w))
        if abs(sum(w) - 1.0) > 1e-9:
            raise _err("weights", f"must sum to 1, got {sum(w):.12g}", "three numbers in [0, 1] summing to 1, w3 > 0")
        if w[2] <= 0.0:
            # the turn-limit penalty lives in the curve term, scaled by 1/w3 (see cost.py)
            raise _err("weights[2]", f"w3 must be > 0 (it carries the turn-limit penalty), got {w[2]}", "(0, 1]")
        s(self, "weights", w)
        for nm, (lo, hi) in SETTING_RANGES.items():  # the fleet-wide values; the per-UAV ones below
            s(self, nm, _as_float(nm, getattr(self, nm), lo, hi, lo_open=True))
        s(self, "min_clearance", _as_float("min_clearance", self.min_clearance, 0.0, MAX_ABS))
        s(self, "n_waypoints", _as_int("n_waypoints", self.n_waypoints, *N_WAYPOINTS))
        s(self, "n_samples", _as_int("n_samples", self.n_samples, 4, 10_000))
        s(self, "safe_separation", _as_float("safe_separation", self.safe_separation, 0.0, MAX_ABS))
        s(self, "timing", _as_choice("timing", self.timing, _TIMINGS))
        s(self, "penalty_mode", _as_choice("penalty_mode", self.penalty_mode, _MODES))
        # bounded so that penalty + slope * depth stays finite for any depth a loaded world allows
        s(self, "penalty", _as_float("penalty", self.penalty, 0.0, MAX_PENALTY, lo_open=True))
        s(self, "penalty_slope", _as_float("penalty_slope", self.penalty_slope, 0.0, MAX_PENALTY))
        if self.units == "m" and self.penalty_mode == "finite":
            # 1e4 is above every feasible cost of a 100-unit map; metres need it scaled (geo.metric_penalty)
            floor, slope = metric_penalty(self.box)
            if self.penalty < floor:
                raise _err(
                    "penalty",
                    f"{self.penalty:g} is not above the feasible costs of a map {np.ptp(self.box, axis=1).max():g} m across",
                    f">= {floor:g} in metres (1e4 * (largest span / 100 m)**2, above every feasible cost; "
                    f"with slope = {slope:g}: uavplan_env.scenario.geo.metric_penalty)",
                )
        self._validate_fleet()
        self._validate_uav_settings()

    def _validate_uav_settings(self) -> None:
        """Each per-UAV setting: None (every UAV flies with the fleet-wide value), or one entry per
        UAV, None (the fleet-wide value) or a number in the fleet-wide value's range. Stored as a
        tuple; all None is stored as None."""
        for key in UAV_SETTINGS:
            nm = SCHEMA["uav"][key]
            value = getattr(self, nm)
            if value is None:
                continue
            allowed = f"one entry per UAV ({self.n_uav}), each None (the fleet-wide {key}) or a number"
            if not _is_sequence(value) or len(value) != self.n_uav:
                got = str(len(value)) if _is_sequence(value) else _short(value)
                raise _err(nm, f"expected {self.n_uav} entries, got {got}", allowed)
            lo, hi = SETTING_RANGES[key]
            rows = tuple(
                None if v is None else _as_float(f"{nm}[{u}]", v, lo, hi, lo_open=True) for u, v in enumerate(value)
            )
            object.__setattr__(self, nm, None if all(v is None for v in rows) else rows)

    def _validate_world(self) -> None:
        for i, (_, _, _, xs, ys) in enumerate(self.peaks):
            if xs <= 0 or ys <= 0:
                raise _err(f"peaks[{i}]", f"decay widths xs, ys must be > 0, got {xs}, {ys}", "xs > 0, ys > 0")
        for i, (_, _, r) in enumerate(self.radars):
            if r <= 0:
                raise _err(f"radars[{i}]", f"radius R must be > 0, got {r}", "R > 0")
        for i, (_, _, r, hgt) in enumerate(self.nofly):
            if r <= 0:
                raise _err(f"nofly[{i}]", f"radius R must be > 0, got {r}", "R > 0")
            if hgt <= 0:
                raise _err(f"nofly[{i}]", f"height H must be > 0, got {hgt}", "H > 0")

    def _validate_fleet(self) -> None:
        if self.starts.shape[0] < 1:
            raise _err("starts", "at least one UAV is needed", "one [[uav]] table per UAV, at least one")
        if self.goals.shape != self.starts.shape:
            raise _err("goals", f"{self.goals.shape[0]} goals for {self.starts.shape[0]} starts", "one goal per start")
        lo, hi = self.box[:, 0], self.box[:, 1]
        box = f"inside the map box x in {self.x_range}, y in {self.y_range}, z in {self.z_range}"
        terrain = Terrain.from_scenario(self)
        for kind in ("starts", "goals"):
            pts = getattr(self, kind)
            outside = np.flatnonzero(np.any((pts < lo) | (pts > hi), axis=1))
            if outside.size:
                u = int(outside[0])
                raise _err(f"{kind}[{u}]", f"{pts[u].tolist()} is outside the map", box)
            clearance = pts[:, 2] - np.asarray(terrain.height(pts[:, 0], pts[:, 1]), dtype=np.float64)
            low = np.flatnonzero(clearance < self.min_clearance)
            if low.size:
                u = int(low[0])
                where = "below the terrain" if clearance[u] < 0 else "too close to the terrain"
                raise _err(
                    f"{kind}[{u}]",
                    f"{pts[u].tolist()} is {where} (clearance {clearance[u]:.3g} < "
                    f"min_clearance {self.min_clearance:g})",
                    f"z at least {self.min_clearance:g} above the terrain (path.min_clearance)",
                )
            for u, p in enumerate(pts):  # one UAV against all threats: O(n_uav * n_threats) time, O(n) memory
                nm = f"{kind}[{u}]"
                if len(self.radars):
                    r = self.radars
                    inside = np.flatnonzero((p[0] - r[:, 0]) ** 2 + (p[1] - r[:, 1]) ** 2 + p[2] ** 2 < r[:, 2] ** 2)
                    if inside.size:
                        i = int(inside[0])
                        x, y, rad = r[i]
                        raise _err(
                            nm,
                            f"{p.tolist()} is inside radar {i} ({x}, {y}, R={rad})",
                            "outside every radar hemisphere",
                        )
                if len(self.nofly):
                    f = self.nofly
                    inside = np.flatnonzero(
                        ((p[0] - f[:, 0]) ** 2 + (p[1] - f[:, 1]) ** 2 < f[:, 2] ** 2)
                        & (p[2] >= 0.0)
                        & (p[2] <= f[:, 3])
                    )
                    if inside.size:
                        i = int(inside[0])
                        x, y, rad, hgt = f[i]
                        raise _err(
                            nm,
                            f"{p.tolist()} is inside no-fly zone {i} ({x}, {y}, R={rad}, H={hgt})",
                            "outside every no-fly cylinder",
                        )
            if len(self.buildings):
                self._outside_buildings(kind, pts)
            if kind == "goals":
                # a trip shorter than 1 % of the map diagonal is no planning problem: the path has no
                # direction, and optimizers return loops where staying put would cost 0
                trip_min = 0.01 * float(np.linalg.norm(hi - lo))
                trip = np.linalg.norm(self.goals - self.starts, axis=-1)
                short = np.flatnonzero(trip < trip_min)
                if short.size:
                    u = int(short[0])
                    raise _err(
                        f"goals[{u}]",
                        f"{self.goals[u].tolist()} is {trip[u]:.3g} from its start {self.starts[u].tolist()}",
                        f"at least 1 % of the map diagonal = {trip_min:.3g} from the start",
                    )
            if pts.shape[0] > 1:
                # the closest pair by a k-d tree: O(n log n) time and O(n) memory (no n x n x 3 array)
                from scipy.spatial import cKDTree

                dist, nearest = cKDTree(pts).query(pts, k=2)
                i = int(np.argmin(dist[:, 1]))
                j = int(nearest[i, 1]) if int(nearest[i, 1]) != i else int(nearest[i, 0])  # ties of equal points
                if dist[i, 1] < self.safe_separation:
                    # UAVs sit at their start before departure and hover at their goal after arrival
                    raise _err(
                        kind,
                        f"UAVs {min(i, j)} and {max(i, j)} are {dist[i, 1]:.3g} apart",
                        f"pairwise distance >= safe_separation = {self.safe_separation}",
                    )

    def _outside_buildings(self, kind: str, pts: np.ndarray) -> None:
        """No start (goal) inside a building: inside its footprint (even-odd rule) at or below its roof."""
        edges, start = self.buildings.edges()
        bb = self.buildings.bbox()
        roofs = self.building_roofs
        for u, p in enumerate(pts):
            near = np.flatnonzero(
                (bb[:, 0] <= p[0]) & (p[0] <= bb[:, 1]) & (bb[:, 2] <= p[1]) & (p[1] <= bb[:, 3]) & (p[2] <= roofs)
            )
            for b in near:
                e = edges[start[b] : start[b + 1]]
                if inside_rings(np.array(p[0]), np.array(p[1]), e):
                    raise _err(
                        f"{kind}[{u}]",
                        f"{p.tolist()} is inside building {b} (roof at z = {roofs[b]:.6g})",
                        "outside every building (above its roof or off its footprint)",
                    )

    # ------------------------------------------------------------------ derived, read-only
    @property
    def building_roofs(self) -> np.ndarray:
        """(n_buildings,) absolute roof z of each building: its ``height`` plus the lowest ground
        height at its footprint's outer vertices."""
        return cast(np.ndarray, self.__dict__["_roofs"])

    @property
    def n_uav(self) -> int:
        """Number of UAVs in the fleet."""
        return int(self.starts.shape[0])

    @property
    def box(self) -> np.ndarray:
        """(3, 2) array [[x0, x1], [y0, y1], [z0, z1]]: the map box."""
        return np.array([self.x_range, self.y_range, self.z_range], dtype=np.float64)

    @property
    def theta_max(self) -> float:
        """Turn limit in radians."""
        return math.radians(self.theta_max_deg)

    @property
    def climb_max(self) -> float:
        """Climb/dive (flight-path angle) limit in radians."""
        return math.radians(self.climb_max_deg)

    def uav_setting(self, key: str) -> np.ndarray:
        """(n_uav,) float64: each UAV's value of the per-UAV setting ``key`` ("speed",
        "theta_max_deg" or "climb_max_deg"): the value its [[uav]] table gives, else the fleet-wide
        ``fleet.speed`` / ``path.theta_max_deg`` / ``path.climb_max_deg``."""
        if key not in UAV_SETTINGS:
            raise ScenarioError(f"uav_setting: got {key!r}; allowed: {' | '.join(map(repr, UAV_SETTINGS))}")
        own = getattr(self, SCHEMA["uav"][key])
        fleet = float(getattr(self, UAV_SETTINGS[key]))
        return np.array([fleet] * self.n_uav if own is None else [fleet if v is None else v for v in own])

    def subfleet(self, uavs: Any) -> Scenario:
        """The scenario of the UAVs ``uavs`` alone (indices into the fleet, in the order given):
        their starts, goals and own settings; everything else unchanged. ``PathCost(sc)(W, active=mask)`` scores
        the active UAVs exactly as ``PathCost(sc.subfleet(np.flatnonzero(mask)))`` scores them."""
        idx = np.asarray(uavs)
        if idx.dtype.kind not in "iu" or idx.ndim != 1 or not idx.size or idx.min() < 0 or idx.max() >= self.n_uav:
            raise ScenarioError(
                f"uavs: got {_short(uavs)}; allowed: a non-empty list of UAV indices in [0, {self.n_uav})"
            )
        own = {SCHEMA["uav"][k]: getattr(self, SCHEMA["uav"][k]) for k in UAV_SETTINGS}
        own = {nm: None if v is None else tuple(v[i] for i in idx) for nm, v in own.items()}
        return self.replace(starts=self.starts[idx], goals=self.goals[idx], **own)

    def replace(self, **changes: Any) -> Scenario:
        """A new validated Scenario with ``changes`` applied (unknown names raise ScenarioError)."""
        names = {f.name for f in dataclasses.fields(self)}
        bad = sorted(set(changes) - names)
        if bad:
            raise ScenarioError(f"unknown Scenario field(s) {bad}; allowed: {sorted(names)}")
        return dataclasses.replace(self, **changes)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        for f in dataclasses.fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    def __hash__(self) -> int:
        parts = []
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            parts.append(v.tobytes() if isinstance(v, np.ndarray) else v)
        return hash(tuple(parts))

    def to_dict(self, grid_path: str | None = None) -> dict[str, Any]:
        """The TOML document as a dict, table by table from the one schema (``uavplan_env.scenario.fields.SCHEMA``);
        ``grid_path`` is written for a height grid."""
        d: dict[str, Any] = {name: getattr(self, name) for name in TOP_LEVEL}
        for table, entries in SCHEMA.items():
            if table == "uav":  # an array of tables: row u of every field it names (own settings if given)
                d[table] = [
                    {
                        key: (value[u].tolist() if isinstance(value, np.ndarray) else value[u])
                        for key, name in entries.items()
                        if (value := getattr(self, name)) is not None and value[u] is not None
                    }
                    for u in range(self.n_uav)
                ]
                continue
            sub: dict[str, Any] = {}
            for key, name in entries.items():
                if name == "terrain_constants":
                    sub[key] = self.terrain_constants[TERRAIN_KEYS.index(key)]
                elif name == "georef":
                    if self.georef is not None:
                        sub[key] = self.georef.to_toml()
                elif name == "buildings":  # written inline (a GeoJSON source is read into the tables)
                    if key == "building" and len(self.buildings):
                        sub[key] = self.buildings.to_tables()
                elif name == "height_grid":  # a raster (terrain.dem) is saved as the grid it was read into
                    if self.height_grid is not None and key in ("grid", "grid_extent"):
                        sub[key] = (
                            (grid_path or self.height_grid.source) if key == "grid" else list(self.height_grid.extent)
                        )
                else:
                    value = getattr(self, name)
                    sub[key] = (
                        value.tolist()
                        if isinstance(value, np.ndarray)
                        else (list(value) if isinstance(value, tuple) else value)
                    )
            d[table] = sub
        return d


# ---------------------------------------------------------------------- TOML
_TABLES = {table: keys for table, keys in SCHEMA.items() if table != "uav"}  # the plain tables
_UAV_REQUIRED = ("start", "goal")  # the other [[uav]] keys (UAV_SETTINGS) are optional, table by table
#: a start or goal given as WGS 84 longitude, latitude (degrees) and metres above the ground there, in a
#: georeferenced scenario instead of ``start`` / ``goal``; read into world x, y, z at load (saved as x, y, z)
LONLAT_KEYS = ("start_lonlat", "goal_lonlat")
LONLAT_ALLOWED = "[lon, lat, agl]: WGS 84 degrees and metres above the ground there (>= 0)"
_TOP = {*TOP_LEVEL, *SCHEMA}


def scenario_from_dict(doc: dict[str, Any], base_dir: Path | None = None) -> Scenario:
    """Build a Scenario from a parsed TOML document (relative grid paths resolve from ``base_dir``)."""
    if not isinstance(doc, dict):
        raise ScenarioError(f"scenario: expected a TOML table, got {type(doc).__name__}")
    _check_depth(doc)
    unknown = sorted(set(doc) - _TOP)
    if unknown:
        raise ScenarioError(f"unknown top-level key(s) {_short(unknown, 200)}; allowed: {sorted(_TOP)}")
    has_dem = isinstance(doc.get("terrain"), dict) and any(str(k).startswith("dem") for k in doc["terrain"])
    for req in ("uav",) if has_dem else ("map", "uav"):  # with a raster, the map box defaults to the raster's
        if req not in doc:
            raise ScenarioError(
                f"missing required key {req!r}; allowed: a [map] table with x, y, z"
                if req == "map"
                else "missing required key 'uav'; allowed: one or more [[uav]] "
                "tables with start = [x, y, z] and goal = [x, y, z]"
            )
    kw: dict[str, Any] = {}
    for k in TOP_LEVEL:
        if k in doc:
            kw[k] = doc[k]
    terrain_consts = list(DEFAULTS["terrain_constants"])
    grid = extent = None
    dem: dict[str, Any] = {}
    inline_buildings = buildings_file = None
    for table, keys in _TABLES.items():
        sub = doc.get(table, {})
        if not isinstance(sub, dict):
            raise ScenarioError(
                f"{table}: expected a table [{table}], got {type(sub).__name__}; allowed keys: {sorted(keys)}"
            )
        bad = sorted(set(sub) - set(keys))
        if bad:
            raise ScenarioError(f"{table}: unknown key(s) {_short(bad, 200)}; allowed: {sorted(keys)}")
        if table == "map" and not has_dem:
            missing = sorted({"x", "y", "z"} - set(sub))
            if missing:
                raise ScenarioError(f"map: missing key(s) {missing}; allowed: x, y, z as [min, max]")
        for k, v in sub.items():
            target = keys[k]
            if target == "terrain_constants":
                terrain_consts[TERRAIN_KEYS.index(k)] = v
            elif target == "height_grid" and k.startswith("dem"):  # a raster: read below
                dem[k] = v
            elif target == "height_grid":  # grid and grid_extent: built below, together
                grid, extent = (v, extent) if k == "grid" else (grid, v)
            elif target == "georef":
                kw[target] = Georef.from_toml(v)
            elif target == "buildings":  # [[threats.building]] and threats.buildings: read below, together
                inline_buildings, buildings_file = (v, buildings_file) if k == "building" else (inline_buildings, v)
            else:
                kw[target] = v
    kw["terrain_constants"] = tuple(terrain_consts)
    if dem:  # before the grid: a raster with a grid is refused before either file is read
        _from_dem(dem, kw, doc, grid is not None or extent is not None, base_dir)
    if (grid is None) != (extent is None):
        raise ScenarioError(
            "terrain.grid and terrain.grid_extent: give both or neither; allowed: "
            "grid = 'file.npy' and grid_extent = [x0, x1, y0, y1]"
        )
    if grid is not None:
        if not isinstance(grid, str) or not grid or len(grid) > LIMITS["path"] or "\0" in grid:
            raise ScenarioError(
                f"terrain.grid: expected a .npy path string, got {_short(grid)}; allowed: a path "
                f"of 1 to {LIMITS['path']} characters"
            )
        p = Path(grid)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        # HeightGrid reads the .npy path itself (kind, size and header first) and checks the extent
        kw["height_grid"] = HeightGrid(
            cast(Any, str(p)), cast(Any, tuple(extent) if isinstance(extent, list) else extent), source=grid
        )
    if inline_buildings is not None or buildings_file is not None:
        kw["buildings"] = load_buildings(inline_buildings, buildings_file, base_dir, kw.get("georef"))
    uavs = doc["uav"]
    if not isinstance(uavs, list) or not uavs:
        raise ScenarioError(
            "uav: expected one or more [[uav]] tables; allowed: [[uav]] start = [x, y, z] goal = [x, y, z]"
        )
    if len(uavs) > LIMITS["starts"]:  # counted before any table is read
        raise ScenarioError(
            f"uav: {len(uavs)} [[uav]] tables; allowed: at most {LIMITS['starts']} UAVs (LIMITS['starts'])"
        )
    per_uav = SCHEMA["uav"]  # TOML key -> field; a [[uav]] table holds one row of each
    allowed = ", ".join([*per_uav, *LONLAT_KEYS])
    rows: dict[str, list[Any]] = {name: [] for name in per_uav.values()}
    lonlat: list[tuple[str, str, int, Any]] = []  # (TOML key, field, UAV, value) of start_lonlat / goal_lonlat
    for i, u in enumerate(uavs):
        if not isinstance(u, dict):
            raise ScenarioError(f"uav[{i}]: expected a table; allowed keys: {allowed}")
        bad = sorted(set(u) - set(per_uav) - set(LONLAT_KEYS))
        if bad:
            raise ScenarioError(f"uav[{i}]: unknown key(s) {_short(bad, 200)}; allowed: {allowed}")
        for k, name in per_uav.items():
            ll = f"{k}_lonlat"
            if ll in LONLAT_KEYS and ll in u:
                if k in u:
                    raise ScenarioError(
                        f"uav[{i}]: both {k} and {ll}; allowed: one of {k} = [x, y, z] or {ll} = [lon, lat, agl]"
                    )
                lonlat.append((ll, name, i, u[ll]))
            elif k in _UAV_REQUIRED and k not in u:
                raise ScenarioError(
                    f"uav[{i}].{k}: missing; allowed: {k} = [x, y, z] inside the map, or {ll} = [lon, lat, agl] "
                    "in a georeferenced scenario"
                )
            rows[name].append(u.get(k))  # an own setting not given: None, the fleet-wide value
    if lonlat:
        _resolve_lonlat(lonlat, kw, rows)
    for name in [n for k, n in per_uav.items() if k in UAV_SETTINGS]:
        if all(v is None for v in rows[name]):  # no UAV gives its own: the default
            del rows[name]
    kw.update(rows)
    return Scenario(**kw)


def _resolve_lonlat(entries: list[tuple[str, str, int, Any]], kw: dict[str, Any], rows: dict[str, list[Any]]) -> None:
    """Put each ``start_lonlat`` / ``goal_lonlat`` = [lon, lat, agl] into ``rows`` as world [x, y, z]:
    x, y through the georeference (pyproj, one batched call), z = the ground there + agl."""
    georef = kw.get("georef")
    if georef is None:
        key, _, i, _ = entries[0]
        raise _err(
            f"uav[{i}].{key}",
            "the scenario has no georeference to place a longitude, latitude on",
            "[map.georef] or [terrain] dem with it, or start/goal = [x, y, z] in world coordinates",
        )
    points = []
    for key, _, i, v in entries:
        nm = f"uav[{i}].{key}"
        if not _is_sequence(v) or len(v) != 3:
            raise _err(nm, f"expected [lon, lat, agl], got {_short(v)}", LONLAT_ALLOWED)
        points.append(
            [
                _as_float(f"{nm}[0] (longitude)", v[0], -180.0, 180.0),
                _as_float(f"{nm}[1] (latitude)", v[1], -90.0, 90.0),
                _as_float(f"{nm}[2] (metres above ground)", v[2], 0.0, MAX_ABS),
            ]
        )
    p = np.array(points, dtype=np.float64)
    xy = project_xy(georef, LONLAT_CRS, p[:, :2], "uav", lambda k: f"uav[{entries[k][2]}].{entries[k][0]}")
    xr, yr = (_as_range(f, kw.get(f, (0.0, 100.0))) for f in ("x_range", "y_range"))
    for k, (key, _, i, _) in enumerate(entries):
        if not (xr[0] <= xy[k, 0] <= xr[1] and yr[0] <= xy[k, 1] <= yr[1]):
            raise _err(
                f"uav[{i}].{key}",
                f"({p[k, 0]:g}, {p[k, 1]:g}) lies at x = {xy[k, 0]:.1f}, y = {xy[k, 1]:.1f}, outside the map",
                f"a longitude, latitude inside the map x in [{xr[0]:g}, {xr[1]:g}], y in [{yr[0]:g}, {yr[1]:g}]",
            )
    peaks = _as_table("peaks", kw.get("peaks", np.zeros((0, 5))), 5, _ARRAY_FIELDS["peaks"][1])
    consts = [
        _as_float(f"terrain_constants[{k}]", c, -MAX_ABS, MAX_ABS)
        for k, c in zip(TERRAIN_KEYS, kw["terrain_constants"], strict=True)
    ]
    combine = _as_choice("terrain_combine", kw.get("terrain_combine", DEFAULTS["terrain_combine"]), _COMBINES)
    ground = Terrain(consts, peaks, combine, kw.get("height_grid")).height(xy[:, 0], xy[:, 1])
    for k, (_, name, i, _) in enumerate(entries):
        rows[name][i] = [float(xy[k, 0]), float(xy[k, 1]), float(ground[k] + p[k, 2])]


def _from_dem(
    dem: dict[str, Any], kw: dict[str, Any], doc: dict[str, Any], has_grid: bool, base_dir: Path | None
) -> None:
    """Read ``[terrain] dem`` into ``kw``: the height grid and georef, units "m", the map box and the
    penalty where the document gives none (scenario/dem.py reads and checks the raster)."""
    from uavplan_env.scenario.dem import read_dem

    if "dem" not in dem:
        raise ScenarioError(f"terrain.{sorted(dem)[0]}: given without terrain.dem; allowed: with dem = 'area.tif' only")
    if has_grid:
        raise ScenarioError("terrain.dem and terrain.grid: give one; allowed: a raster (dem) or a .npy grid (grid)")
    if "georef" in kw:
        raise ScenarioError(
            "map.georef: given with terrain.dem, whose georeference comes from the raster; allowed: omit map.georef"
        )
    if kw.get("units", "m") != "m":
        raise ScenarioError(f"map.units: {_short(kw['units'])} with terrain.dem (heights in metres); allowed: 'm'")
    path = dem["dem"]
    if not isinstance(path, str) or not path or len(path) > LIMITS["path"] or "\0" in path:
        raise ScenarioError(
            f"terrain.dem: expected a GeoTIFF path string, got {_short(path)}; allowed: a path of 1 to "
            f"{LIMITS['path']} characters"
        )
    p = Path(path)
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    raster = read_dem(
        str(p),
        bounds=dem.get("dem_bounds"),
        crs=dem.get("dem_crs"),
        nodata=dem.get("dem_nodata", "refuse"),
        cell=dem.get("dem_cell"),
    )
    for k, v in raster.fields().items():  # the grid, georef and units; the map box where not given
        kw[k] = v if k in ("height_grid", "georef", "units") else kw.get(k, v)
    given = doc.get("penalty")
    penalty: dict[str, Any] = given if isinstance(given, dict) else {}
    if "constant" not in penalty or "slope" not in penalty:
        try:
            box = np.array([_as_range(k, kw[k]) for k in ("x_range", "y_range", "z_range")])
        except ScenarioError:
            return  # the Scenario names the bad range
        constant, slope = metric_penalty(box)
        kw.setdefault("penalty", constant)
        kw.setdefault("penalty_slope", slope)


def _builtin_dir() -> Traversable:
    return resources.files("uavplan_env.scenario") / "builtin"


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios (the TOML files in ``uavplan_env/scenarios``), sorted."""
    return sorted(p.name[:-5] for p in _builtin_dir().iterdir() if p.name.endswith(".toml"))


def load_scenario(spec: str | Path | Scenario) -> Scenario:
    """A Scenario from a built-in name, a TOML path, or a Scenario (returned as is)."""
    if isinstance(spec, Scenario):
        return spec
    if not isinstance(spec, (str, Path)):
        raise ScenarioError(f"scenario: expected a built-in name, a TOML path or a Scenario, got {type(spec).__name__}")
    name = str(spec)
    if isinstance(spec, str) and name in list_scenarios():
        res = _builtin_dir() / f"{name}.toml"
        with resources.as_file(res) as p:
            return _load_path(Path(p))
    p = Path(spec)
    if len(name) > LIMITS["path"]:
        raise ScenarioError(f"scenario: a name or path of {len(name)} characters; allowed: at most {LIMITS['path']}")
    try:
        is_file = p.is_file()
    except (OSError, ValueError):  # a component longer than NAME_MAX, a NUL byte
        is_file = False
    if not is_file:
        raise ScenarioError(
            f"scenario: {_short(name, 300)} is neither a built-in name nor a TOML file; "
            f"allowed: one of {list_scenarios()} or a path to a .toml file"
        )
    return _load_path(p)


def _load_path(p: Path) -> Scenario:
    check_regular_file("scenario", str(p), LIMITS["toml_bytes"])  # kind and size before reading
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ScenarioError(
            f"scenario file {str(p)!r}: cannot read it ({exc.strerror}); allowed: a readable UTF-8 TOML file"
        ) from None
    try:
        text = raw.decode("utf-8")  # TOML is UTF-8 by definition (toml.io, "Spec")
    except UnicodeDecodeError as exc:
        what = (
            "is UTF-16/32 (it starts with a byte-order mark)"
            if raw[:2] in (b"\xff\xfe", b"\xfe\xff")
            else f"is not UTF-8 text (byte {raw[exc.start]:#04x} at offset {exc.start})"
        )
        raise ScenarioError(f"scenario file {str(p)!r}: {what}; allowed: a UTF-8 TOML file") from None
    where = f"scenario file {_short(str(p), 300)}"
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: not valid TOML ({exc}); allowed: a TOML file (toml.io)") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits (Python's int-string limit)
        raise ScenarioError(
            f"{where}: not readable TOML ({_short(str(exc), 120)}); allowed: a TOML file "
            "whose integers have at most 4300 digits"
        ) from None
    except RecursionError:
        raise ScenarioError(
            f"{where}: nested too deeply for the TOML parser; allowed: tables and arrays nested "
            f"at most {LIMITS['toml_depth']} deep"
        ) from None
    return scenario_from_dict(doc, base_dir=p.parent)


def _check_depth(doc: Any) -> None:
    """Tables and arrays nested at most ``LIMITS["toml_depth"]`` deep (iterative: no recursion)."""
    stack = [(doc, 0)]
    cap = LIMITS["toml_depth"]
    while stack:
        value, depth = stack.pop()
        if depth > cap:
            raise ScenarioError(
                f"scenario: tables/arrays nested more than {cap} deep; allowed: at most {cap} "
                "(LIMITS['toml_depth']; the schema needs 4)"
            )
        if isinstance(value, dict):
            stack.extend((v, depth + 1) for v in value.values())
        elif isinstance(value, (list, tuple)):
            stack.extend((v, depth + 1) for v in value)


def save_scenario(sc: Scenario, path: str | Path) -> Path:
    """Write ``sc`` as TOML to ``path``; a height grid goes to ``<stem>.grid.npy`` beside it."""
    import tomli_w

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    grid_path = None
    if sc.height_grid is not None:
        grid_file = path.with_name(path.stem + ".grid.npy")
        np.save(grid_file, np.asarray(sc.height_grid.z))
        grid_path = grid_file.name
    with path.open("wb") as fh:
        tomli_w.dump(sc.to_dict(grid_path=grid_path), fh)
    return path
