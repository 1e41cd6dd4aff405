"""Fly missions with RotorPy: a minimum-snap trajectory, the SE(3) controller, a quadrotor model.

:func:`fly` takes one :class:`~uavplan_env.flight.mission.Mission` per UAV and, for each UAV:

1. scales its points to metres (``settings.scale`` metres per world unit; a scenario in metres,
   ``Scenario.units == "m"``, has scale 1), merges legs shorter than :data:`MIN_LEG_SECONDS` of flight,
   splits legs longer than :data:`MAX_LEG_SECONDS` into equal pieces, and builds RotorPy's minimum-snap trajectory through the points
   (``rotorpy.trajectories.minsnap.MinSnap``: piecewise 7th-order polynomials, time allocated by
   ``v_avg`` = the UAV's speed in m/s, at rest at start and goal);
2. flies it with RotorPy's simulation loop: the ``Multirotor`` quadrotor model (``settings.vehicle``:
   RotorPy's parameter sets ``hummingbird``, 0.5 kg, or ``crazyflie``, 30 g) under the geometric
   SE(3) controller (``SE3Control``, Lee et al. 2010) at ``settings.sim_rate`` Hz, in the wind of
   ``settings.wind``, until it hovers at the goal or the time cap ``settings.max_seconds``;
3. checks the flown states against the scenario's :class:`~uavplan_env.world.World`: the segment
   between consecutive states with ``segments_free(..., limits=False)`` (terrain clearance at the
   states, exact radar and no-fly tests, the map box, and whatever else the World checks), and,
   for a fleet, the distance of every pair on the shared clock (all UAVs start at t = 0 and hover
   at their goal once arrived, as the cost's clock has it) against ``safe_separation``.

The result (:class:`FlightResult`) holds per UAV the tracking error (flown position minus the
trajectory's reference at the same time, metres), the deviation from the planned path (distance of
each flown state to the flown-path polyline of the plan, metres), the largest speed and
acceleration, and the fleet's first violation (time, UAV, reason) or None.

Speeds: ``settings.speed`` is the m/s of a UAV at the fleet-wide speed (``[fleet] speed``); each
UAV's own speed keeps its ratio to it. Its default is :data:`DEFAULT_SPEED` (5 m/s) for a unitless
scenario, whose time unit has no length in seconds, and the scenario's own speeds (m/s) for one in
metres.

The model is a multirotor. The paper's turn and climb limits (and this suite's defaults) suit
fixed-wing vehicles too, which this model does not represent: a multirotor can hover and turn on
the spot, so a path it flies cleanly may still be out of reach of a fixed-wing UAV.

RotorPy is an optional dependency (the ``fly`` extra); it is imported inside :func:`fly` only, so
``uavplan_env`` imports without it; without it :func:`require_rotorpy` raises
:class:`~uavplan_env.errors.MissingExtraError` naming the extra.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from uavplan_env.errors import ArgumentError, MissingExtraError
from uavplan_env.flight.mission import Mission
from uavplan_env.scenario import Scenario
from uavplan_env.terms import CATEGORIES, SEPARATION
from uavplan_env.world import World
from uavplan_env.world.queries import seg_point_d2

__all__ = [
    "DEFAULT_SCALE",
    "DEFAULT_SPEED",
    "FlightResult",
    "FlightSettings",
    "UAVFlight",
    "VEHICLES",
    "WIND_KINDS",
    "fly",
    "require_rotorpy",
]

#: metres per world unit of a unitless scenario: the 100-unit paper map becomes a 100 m square, the
#: clearance 3 m, the separation 5 m (a small multirotor's field; --scale changes it)
DEFAULT_SCALE = 1.0
#: m/s of a UAV at the fleet speed in a unitless scenario (a scenario in metres flies its own speeds)
DEFAULT_SPEED = 5.0
#: RotorPy's quadrotor parameter sets this module flies (module of rotorpy.vehicles holding ``quad_params``).
VEHICLES = {"hummingbird": "rotorpy.vehicles.hummingbird_params", "crazyflie": "rotorpy.vehicles.crazyflie_params"}
#: ``--wind`` kinds: none; constant:wx,wy,wz (m/s); dryden:wx,wy,wz,sx,sy,sz (mean and turbulence, m/s).
WIND_KINDS = {"none": 0, "constant": 3, "dryden": 6}
#: Speeds flown are at most this factor of the UAV's speed at the minimum-snap segments' midpoints
#: (RotorPy's v_max): a rest-to-rest 7th-order segment peaks at 35/16 of its mean speed.
V_MAX_FACTOR = 4.0
#: Legs of a mission shorter than this many seconds of flight are merged before the minimum-snap
#: fit (the point between them is dropped; start and goal stay): MinSnap allocates each leg its length
#: over the speed, and a polynomial that must stop within a fraction of a second swings wildly (on a
#: paper-single plan, a 1.9 m last leg after a 26 m one asked for 135 m/s at 5 m/s; merged below 2 s,
#: the reference peaks at 9 m/s).
MIN_LEG_SECONDS = 2.0
#: Legs longer than this many seconds of flight are split into equal pieces on the leg (the
#: trajectory still passes every mission point, and follows the straight legs closer): MinSnap's
#: quadratic program in t^7 over a 80-second leg is too ill-conditioned for its solver (a 30 km
#: jacksboro-single mission at 12 m/s found no trajectory).
MAX_LEG_SECONDS = 10.0
#: ... and never shorter than this (metres): RotorPy's MinSnap drops such points itself but then
#: mis-allocates the segment times.
MIN_LEG_M = 0.15


def require_rotorpy() -> Any:
    """Import rotorpy, or raise :class:`MissingExtraError` naming the ``fly`` extra."""
    try:
        import rotorpy
    except ModuleNotFoundError as exc:
        raise MissingExtraError(
            f"flying a mission needs RotorPy ({exc.name} is not installed); allowed: pip install 'uavplan[fly]'"
        ) from None
    return rotorpy


def _finite_positive(name: str, value: Any, unit: str) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or value <= 0:
        raise ArgumentError(f"{name}: got {value!r}; allowed: a finite number > 0 ({unit})")
    return float(value)


def parse_wind(text: str) -> tuple[str, tuple[float, ...]]:
    """``"none"``, ``"constant:wx,wy,wz"`` or ``"dryden:wx,wy,wz,sx,sy,sz"`` (m/s) -> (kind, values)."""
    kind, _, rest = str(text).partition(":")
    allowed = "none, constant:wx,wy,wz or dryden:wx,wy,wz,sx,sy,sz (m/s)"
    if kind not in WIND_KINDS:
        raise ArgumentError(f"wind: got {text!r}; allowed: {allowed}")
    try:
        values = tuple(float(v) for v in rest.split(",")) if rest else ()
    except ValueError:
        raise ArgumentError(f"wind: got {text!r}; allowed: {allowed}") from None
    if len(values) != WIND_KINDS[kind] or not all(math.isfinite(v) for v in values):
        raise ArgumentError(f"wind: got {text!r}; allowed: {allowed}, with {WIND_KINDS[kind]} finite numbers")
    if kind == "dryden" and min(values[3:]) < 0:
        raise ArgumentError(f"wind: got {text!r}; the turbulence intensities sx, sy, sz must be >= 0")
    return kind, values


@dataclass(frozen=True)
class FlightSettings:
    """How :func:`fly` flies: ``scale`` metres per world unit (a unitless scenario; a scenario in
    metres uses 1 and refuses another), ``speed`` m/s of a UAV at the fleet speed (None:
    :data:`DEFAULT_SPEED` for a unitless scenario, the scenario's own speeds for one in metres), ``sim_rate`` Hz in [20, 1000], ``max_seconds``
    the cap on simulated time per UAV, ``wind`` (:func:`parse_wind`), ``vehicle`` (:data:`VEHICLES`),
    ``seed`` (the Dryden gusts' random stream)."""

    scale: float = DEFAULT_SCALE
    speed: float | None = None
    sim_rate: float = 100.0
    max_seconds: float = 3600.0
    wind: str = "none"
    vehicle: str = "hummingbird"
    seed: int = 0

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "scale", _finite_positive("scale", self.scale, "metres per world unit"))
        if self.speed is not None:
            s(self, "speed", _finite_positive("speed", self.speed, "m/s"))
        rate = _finite_positive("sim_rate", self.sim_rate, "Hz")
        if not 20 <= rate <= 1000:
            raise ArgumentError(f"sim_rate: got {self.sim_rate!r}; allowed: a number in [20, 1000] (Hz)")
        s(self, "sim_rate", rate)
        s(self, "max_seconds", _finite_positive("max_seconds", self.max_seconds, "simulated seconds"))
        parse_wind(self.wind)
        if self.vehicle not in VEHICLES:
            raise ArgumentError(f"vehicle: got {self.vehicle!r}; allowed: {' | '.join(VEHICLES)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ArgumentError(f"seed: got {self.seed!r}; allowed: an integer >= 0")

    def speed_for(self, sc: Scenario) -> float | None:
        """m/s of a UAV at ``sc``'s fleet speed, or None for a scenario in metres flown at its own speeds."""
        if self.speed is not None:
            return self.speed
        return None if getattr(sc, "units", "unit") == "m" else DEFAULT_SPEED

    def scale_for(self, sc: Scenario) -> float:
        """Metres per world unit of ``sc``: 1 for a scenario in metres, else ``scale``."""
        if getattr(sc, "units", "unit") == "m":
            if self.scale != 1.0:
                raise ArgumentError(
                    f"scale: got {self.scale!r}; scenario {sc.name!r} is in metres, so allowed: 1 (the default)"
                )
            return 1.0
        return self.scale


@dataclass
class UAVFlight:
    """One UAV's flight: ``time`` (N,) s; ``flown`` and ``reference`` (N, 3) world units (the
    trajectory's position at the same time); ``tracking_error`` (N,) m; ``deviation`` (N,) m from
    the planned path; ``speed`` and ``accel`` (N,) m/s, m/s^2; ``exit`` RotorPy's exit status;
    ``duration`` the trajectory's planned duration, s."""

    uav: int
    time: np.ndarray
    flown: np.ndarray
    reference: np.ndarray
    tracking_error: np.ndarray
    deviation: np.ndarray
    speed: np.ndarray
    accel: np.ndarray
    exit: str
    duration: float
    speed_ms: float

    def summary(self) -> dict[str, Any]:
        return {
            "uav": self.uav,
            "speed_m_s": self.speed_ms,
            "trajectory_seconds": self.duration,
            "flown_seconds": float(self.time[-1]),
            "exit": self.exit,
            "tracking_error_max_m": float(self.tracking_error.max()),
            "tracking_error_mean_m": float(self.tracking_error.mean()),
            "deviation_max_m": float(self.deviation.max()),
            "max_speed_m_s": float(self.speed.max()),
            "max_accel_m_s2": float(self.accel.max()),
        }


@dataclass
class FlightResult:
    """The fleet's flight: ``uavs`` (one :class:`UAVFlight` each), ``feasible`` (no violation of the
    World or of separation, and every UAV reached its goal), ``violation`` (the first one in time:
    ``{"time": s, "uav": u, "reason": categories, "position": [x, y, z] world units}``, ``"uav": [u, v]``
    for separation; None when feasible), ``scale`` m per world unit, ``settings``."""

    uavs: list[UAVFlight]
    feasible: bool
    violation: dict[str, Any] | None
    scale: float
    settings: FlightSettings
    missions: list[Mission] = field(default_factory=list)

    @property
    def tracking_error_max(self) -> float:
        return max(float(f.tracking_error.max()) for f in self.uavs)

    @property
    def tracking_error_mean(self) -> float:
        return float(np.mean(np.concatenate([f.tracking_error for f in self.uavs])))

    @property
    def reason(self) -> str:
        return "" if self.violation is None else str(self.violation["reason"])

    def as_dict(self) -> dict[str, Any]:
        """The contents of ``flight.json``."""
        per = [f.summary() for f in self.uavs]
        return {
            "feasible": self.feasible,
            "first_violation": self.violation,
            "tracking_error_max_m": self.tracking_error_max,
            "tracking_error_mean_m": self.tracking_error_mean,
            "max_speed_m_s": max(p["max_speed_m_s"] for p in per),
            "max_accel_m_s2": max(p["max_accel_m_s2"] for p in per),
            "scale_m_per_unit": self.scale,
            "settings": asdict(self.settings),
            "model": "RotorPy Multirotor (quadrotor) + SE3Control, minimum-snap trajectory (MinSnap)",
            "per_uav": per,
            "missions": [m.as_dict() for m in self.missions],
        }


@contextlib.contextmanager
def _legacy_seed(seed: int) -> Iterator[None]:
    """RotorPy's Dryden gusts draw from numpy's legacy global stream: seed it for the flight and
    restore it afterwards, so the flight is reproducible and nothing else's stream moves."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def _wind_profile(settings: FlightSettings, rate: float) -> Any:
    kind, v = parse_wind(settings.wind)
    if kind == "constant":
        from rotorpy.wind.default_winds import ConstantWind

        return ConstantWind(*v)
    if kind == "dryden":
        from rotorpy.wind.dryden_winds import DrydenGust

        return DrydenGust(dt=1.0 / rate, avg_wind=np.array(v[:3]), sig_wind=np.array(v[3:]))
    return None


def _merge_close(P: np.ndarray, eps: float) -> np.ndarray:
    """P (k, 3) without the interior points that end a leg shorter than ``eps``; start and goal stay
    (a last short leg drops the point before the goal)."""
    n = P.shape[0]
    keep = [0]
    for k in range(1, n - 1):
        if np.linalg.norm(P[k] - P[keep[-1]]) >= eps:
            keep.append(k)
    if len(keep) > 1 and np.linalg.norm(P[n - 1] - P[keep[-1]]) < eps:
        keep.pop()
    return P[keep + [n - 1]] if n > 1 else P


def _split_long(P: np.ndarray, longest: float) -> np.ndarray:
    """P (k, 3) with every leg longer than ``longest`` split into equal pieces along it."""
    out = [P[:1]]
    for a, b in zip(P[:-1], P[1:], strict=True):
        n = max(int(np.ceil(np.linalg.norm(b - a) / longest - 1e-9)), 1)
        out.append(a + np.outer(np.arange(1, n + 1) / n, b - a))
    return np.concatenate(out)


def _fly_one(
    m: Mission, speed_ms: float, scale: float, origin: np.ndarray, settings: FlightSettings, planned_m: np.ndarray
) -> UAVFlight:
    import importlib

    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.trajectories.minsnap import MinSnap
    from rotorpy.vehicles.multirotor import Multirotor

    params = importlib.import_module(VEHICLES[settings.vehicle]).quad_params
    P = _merge_close((m.points - origin) * scale, max(MIN_LEG_M, MIN_LEG_SECONDS * speed_ms))
    if P.shape[0] < 2:  # start on the goal: hover there
        P = np.vstack([P[:1], P[:1] + [0.0, 0.0, 2 * MIN_LEG_M]])
    P = _split_long(P, MAX_LEG_SECONDS * speed_ms)
    try:  # MinSnap indexes its QP solution without checking it: a failed solve is a TypeError
        traj = MinSnap(P, v_avg=speed_ms, v_max=V_MAX_FACTOR * speed_ms, verbose=False)
    except TypeError:
        traj = None
    if traj is None or not np.all(np.isfinite(traj.x_poly)):
        raise ArgumentError(f"UAV {m.uav}: RotorPy's MinSnap found no trajectory through the mission's {len(P)} points")
    duration = float(traj.t_keyframes[-1])
    vehicle = Multirotor(params, initial_state={**_initial_state(params), "x": P[0].copy()})
    # hover-at-goal ends the run; the cap bounds it (the trajectory and a settling margin)
    t_final = min(settings.max_seconds, 1.2 * duration + 10.0)
    res = _simulate(vehicle, SE3Control(params), traj, _wind_profile(settings, settings.sim_rate), t_final, settings)
    t = np.asarray(res["time"], dtype=float)
    X, V, R = res["x"], res["v"], res["ref"]
    acc = np.linalg.norm(np.gradient(V, t, axis=0), axis=1) if t.size > 1 else np.zeros(t.size)
    seg = np.diff(planned_m, axis=0)
    dev = np.sqrt(seg_point_d2(planned_m[None, :-1], seg[None], X[:, None]).min(axis=1))
    return UAVFlight(
        uav=m.uav,
        time=t,
        flown=X / scale + origin,
        reference=R / scale + origin,
        tracking_error=np.linalg.norm(X - R, axis=1),
        deviation=dev,
        speed=np.linalg.norm(V, axis=1),
        accel=acc,
        exit=str(res["exit"].value),
        duration=duration,
        speed_ms=speed_ms,
    )


def _simulate(vehicle: Any, controller: Any, traj: Any, wind: Any, t_final: float, settings: FlightSettings) -> dict:
    """RotorPy's simulation loop (``rotorpy.simulate.simulate``, with its own exit tests: hover at
    the trajectory's end, over-speed, over-spin, the time cap) without the sensors it also runs: the
    controller reads the true state, so the IMU and motion-capture models would only cost time."""
    from rotorpy.simulate import safety_exit, time_exit, traj_end_exit
    from rotorpy.world import World as RotorpyWorld

    dt = 1.0 / settings.sim_rate
    empty = RotorpyWorld.empty((-1.0, 1.0, -1.0, 1.0, -1.0, 1.0))  # no blocks: safety_exit checks no collisions
    state = {k: np.array(v, dtype=float) for k, v in vehicle.initial_state.items()}
    done = traj_end_exit(state, traj)
    times, states, refs = [0.0], [state], [traj.update(0.0)]
    if wind is not None:
        state["wind"] = np.asarray(wind.update(0.0, state["x"]), dtype=float)
    control = controller.update(0.0, state, refs[-1])
    while True:
        status = safety_exit(empty, 0.0, states[-1], refs[-1], control) or done(times[-1], states[-1])
        status = status or time_exit(times[-1], t_final)
        if status:
            break
        t = times[-1] + dt
        if wind is not None:
            states[-1]["wind"] = np.asarray(wind.update(t, states[-1]["x"]), dtype=float)
        states.append(vehicle.step(states[-1], control, dt))
        times.append(t)
        refs.append(traj.update(t))
        control = controller.update(t, states[-1], refs[-1])
    return {
        "time": np.array(times),
        "x": np.array([s["x"] for s in states]),
        "v": np.array([s["v"] for s in states]),
        "ref": np.array([r["x"] for r in refs]),
        "exit": status,
    }


def _initial_state(params: dict) -> dict[str, np.ndarray]:
    """At rest, level, rotors at the hover speed of ``params`` (so the first step does not drop)."""
    hover = math.sqrt(params["mass"] * 9.81 / (params["num_rotors"] * params["k_eta"]))
    return {
        "x": np.zeros(3),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(params["num_rotors"], hover),
    }


def _shared_clock(flights: list[UAVFlight], dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(times (T,), positions (n_uav, T, 3)): every UAV on one clock, hovering where its run ended."""
    T = max(f.time[-1] for f in flights)
    t = np.arange(0.0, T + 0.5 * dt, dt)
    pos = np.stack([np.stack([np.interp(t, f.time, f.flown[:, k]) for k in range(3)], axis=1) for f in flights])
    return t, pos


def fly(
    sc: Scenario,
    missions: list[Mission],
    planned: np.ndarray,
    settings: FlightSettings | None = None,
    world: World | None = None,
) -> FlightResult:
    """Fly ``missions`` (one per UAV of ``sc``) and check the flight (module docstring).
    ``planned`` (n_uav, n, 3): the plan's flown-path samples, world units (the deviation's reference)."""
    require_rotorpy()
    settings = FlightSettings() if settings is None else settings
    if len(missions) != sc.n_uav:
        raise ArgumentError(f"missions: got {len(missions)}; allowed: one per UAV of {sc.name!r} ({sc.n_uav})")
    scale = settings.scale_for(sc)
    world = World(sc) if world is None else world
    v_units = np.array([float(m.speed[0]) if m.speed.size else float(sc.speed) for m in missions])
    speed = settings.speed_for(sc)
    factor = 1.0 if speed is None else speed / float(sc.speed)
    speeds = v_units * factor
    if not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ArgumentError(f"speed: the UAVs would fly at {speeds.tolist()} m/s; allowed: finite speeds > 0")
    flights = []
    with _legacy_seed(int(settings.seed)):
        for m, v in zip(missions, speeds, strict=True):
            origin = m.points[0]
            planned_m = (np.asarray(planned[m.uav], dtype=float) - origin) * scale
            flights.append(_fly_one(m, float(v), scale, origin, settings, planned_m))
    violations: list[dict[str, Any]] = []
    for f in flights:
        X = f.flown
        if not np.all(np.isfinite(X)):
            i = int(np.flatnonzero(~np.all(np.isfinite(X), axis=1))[0])
            violations.append({"time": float(f.time[i]), "uav": f.uav, "reason": "non-finite", "position": None})
            continue
        w = world.for_uav(f.uav)
        first = w.points_free(X[:1])
        if not first.free[0]:
            violations.append(_violation(f, 0, str(first.reason[0])))
        elif X.shape[0] > 1:
            v = w.segments_free(X[:-1], X[1:], resolution=None, limits=False)
            bad = np.flatnonzero(~v.free)
            if bad.size:
                violations.append(_violation(f, int(bad[0]) + 1, str(v.reason[bad[0]])))
        if not f.exit.startswith("Success"):
            violations.append(
                {"time": float(f.time[-1]), "uav": f.uav, "reason": f"not-arrived ({f.exit})", "position": None}
            )
    if len(flights) > 1:
        t, pos = _shared_clock(flights, 1.0 / settings.sim_rate)
        d = np.linalg.norm(pos[:, None] - pos[None, :], axis=-1)  # (U, U, T)
        iu, ju = np.triu_indices(len(flights), k=1)
        close = d[iu, ju] < sc.safe_separation  # (pairs, T)
        if close.any():
            tick = int(np.flatnonzero(close.any(axis=0))[0])
            pair = int(np.flatnonzero(close[:, tick])[0])
            violations.append(
                {
                    "time": float(t[tick]),
                    "uav": [int(iu[pair]), int(ju[pair])],
                    "reason": CATEGORIES[SEPARATION],
                    "position": None,
                    "distance": float(d[iu[pair], ju[pair], tick]),
                }
            )
    first_v = min(violations, key=lambda v: float(v["time"])) if violations else None
    return FlightResult(flights, first_v is None, first_v, scale, settings, list(missions))


def _violation(f: UAVFlight, i: int, reason: str) -> dict[str, Any]:
    return {"time": float(f.time[i]), "uav": f.uav, "reason": reason, "position": f.flown[i].tolist()}
