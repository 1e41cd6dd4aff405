"""Fly missions with RotorPy: a minimum-snap trajectory, the SE(3) controller, a quadrotor model.

:func:`fly` takes one :class:`~uavplan_env.flight.mission.Mission` per UAV and, for each UAV:

1. scales its points to metres (``settings.scale`` metres per world unit; a scenario in metres,
   ``Scenario.units == "m"``, has scale 1) and builds the trajectory (:func:`trajectory`): RotorPy's
   minimum-snap trajectory (``rotorpy.trajectories.minsnap.MinSnap``: piecewise 7th-order
   polynomials, each segment timed by its length over the speed) in pieces: a start from rest to
   the cruise velocity and a stop at the goal at :data:`RAMP_ACCEL`, and the cruise between them
   (legs shorter than :data:`MIN_LEG_SECONDS` of flight merged, longer than :data:`MAX_LEG_SECONDS`
   split, :data:`LEGS_PER_PIECE` legs per piece), so the reference flies the UAV's speed instead of
   overshooting it from rest; a trajectory longer than ``settings.max_seconds`` or faster than
   RotorPy's envelope (:data:`ROTORPY_AXIS_LIMIT`) is refused before it is flown;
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
metres, slowed (ratios kept) so that none is over :data:`MAX_SPEED` (``FlightResult.note`` says so);
an explicit speed over it is refused.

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
    "DEFAULT_SIM_RATE",
    "MAX_SPEED",
    "Trajectory",
    "DEFAULT_SPEED",
    "FlightResult",
    "FlightSettings",
    "UAVFlight",
    "VEHICLES",
    "WIND_KINDS",
    "fly",
    "ramp_length",
    "require_rotorpy",
    "speed_scale",
    "trajectory",
]

#: metres per world unit of a unitless scenario: the 100-unit paper map becomes a 100 m square, the
#: clearance 3 m, the separation 5 m (a small multirotor's field; --scale changes it)
DEFAULT_SCALE = 1.0
#: m/s of a UAV at the fleet speed in a unitless scenario (a scenario in metres flies its own speeds)
DEFAULT_SPEED = 5.0
#: Simulation (and controller) steps per second: half RotorPy's 100, for km-long missions (a
#: 30 km jacksboro-single flight is 2,000 simulated seconds). On the paper-single demo of
#: docs/flight.md, 50 and 100 Hz gave the same verdict, tracking error and first violation (to 0.01 s).
DEFAULT_SIM_RATE = 50.0
#: RotorPy's quadrotor parameter sets this module flies (module of rotorpy.vehicles holding ``quad_params``).
VEHICLES = {"hummingbird": "rotorpy.vehicles.hummingbird_params", "crazyflie": "rotorpy.vehicles.crazyflie_params"}
#: ``--wind`` kinds: none; constant:wx,wy,wz (m/s); dryden:wx,wy,wz,sx,sy,sz (mean and turbulence, m/s).
WIND_KINDS = {"none": 0, "constant": 3, "dryden": 6}
#: Speeds flown are at most this factor of the cruise speed at the minimum-snap segments' midpoints
#: (RotorPy's v_max, a bound on each axis; loose: the speed checks are on the whole trajectory).
V_MAX_FACTOR = 4.0
#: Legs of a mission shorter than this many seconds of flight are merged before the minimum-snap
#: fit (the point between them is dropped; start and goal stay): MinSnap allocates each leg its length
#: over the speed, and a polynomial that must stop within a fraction of a second swings wildly (on a
#: paper-single plan, a 1.9 m last leg after a 26 m one asked for 135 m/s at 5 m/s).
MIN_LEG_SECONDS = 2.0
#: Legs longer than this many seconds of flight are split into equal pieces on the leg (the
#: trajectory still passes every mission point, and follows the straight legs closer): MinSnap's
#: quadratic program in t^7 over a 80-second leg is too ill-conditioned for its solver (a 30 km
#: jacksboro-single mission at 12 m/s found no trajectory).
MAX_LEG_SECONDS = 10.0
#: ... and never shorter than this (metres): RotorPy's MinSnap drops such points itself but then
#: mis-allocates the segment times.
MIN_LEG_M = 0.15
#: Peak acceleration of the start and the stop, m/s^2 (18/7 = 2.57, about a quarter of g). MinSnap
#: gives every segment the same mean speed, so a trajectory from rest must overshoot it in its first
#: segment (on a jacksboro-single mission at 12 m/s the reference reached 21.9 m/s 8 s in, and
#: RotorPy stopped the run). So the trajectory is MinSnap pieces: a start from rest to the cruise
#: velocity along the first :func:`ramp_length` metres of the mission, the cruise (entered and left
#: at the cruise velocity along the path), and a stop at the goal; MinSnap's zero acceleration and
#: jerk at the ends of each piece make the joints smooth. On a straight leg a start is one segment
#: whose speed is the quintic smootherstep 10s^3 - 15s^4 + 6s^5 (s = t / T), whose acceleration
#: peaks at 15/8 of speed over time.
RAMP_ACCEL = 18.0 / 7.0
#: Legs of the cruise per MinSnap piece (:func:`_chunks`).
LEGS_PER_PIECE = 16
#: RotorPy ends a run faster than this on any axis as out of control (``rotorpy.simulate.safety_exit``), m/s.
ROTORPY_AXIS_LIMIT = 20.0
#: The fastest cruise speed flown, m/s: the corners of the trajectory and the controller's lag add
#: a few m/s to the cruise (a 15 m/s jacksboro-single flight peaks near 17 m/s), and RotorPy stops at
#: :data:`ROTORPY_AXIS_LIMIT`. A scenario in metres whose UAVs are faster (jacksboro-single: 20 m/s,
#: a fixed-wing speed) is flown at this speed, the UAVs' ratios kept; a faster ``speed`` is refused.
MAX_SPEED = 15.0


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
    sim_rate: float = DEFAULT_SIM_RATE
    max_seconds: float = 3600.0
    wind: str = "none"
    vehicle: str = "hummingbird"
    seed: int = 0

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "scale", _finite_positive("scale", self.scale, "metres per world unit"))
        if self.speed is not None:
            s(self, "speed", _finite_positive("speed", self.speed, "m/s"))
            if self.speed > MAX_SPEED:
                raise ArgumentError(
                    f"speed: got {self.speed!r}; allowed: a finite number in (0, {MAX_SPEED:g}] (m/s; RotorPy stops "
                    f"a run faster than {ROTORPY_AXIS_LIMIT:g} m/s on an axis)"
                )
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
    note: str = ""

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
            "speed_note": self.note,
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


def ramp_length(speed: float) -> float:
    """Metres a start from rest to ``speed`` m/s (or a stop from it) takes at :data:`RAMP_ACCEL` peak
    acceleration: the smootherstep covers ``speed * T / 2`` in ``T = 15/8 * speed / RAMP_ACCEL``."""
    return 15.0 / 16.0 * speed**2 / RAMP_ACCEL


def _arc(P: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])


def _cut(P: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The polyline P (k, 3) cut at arc length ``s`` (0 < s < length): (head, tail, the unit direction
    of the leg at the cut); the cut point ends the head and starts the tail."""
    cum = _arc(P)
    i = min(int(np.searchsorted(cum, s, side="right")) - 1, P.shape[0] - 2)
    u = (P[i + 1] - P[i]) / (cum[i + 1] - cum[i])
    c = P[i] + (s - cum[i]) * u
    return np.vstack([P[: i + 1], c]), np.vstack([c, P[i + 1 :]]), u


def _chunks(P: np.ndarray, u_start: np.ndarray, u_end: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The cruise polyline P (k, 3) in pieces of :data:`LEGS_PER_PIECE` legs, cut at the middle of
    a leg: [(points, direction in, direction out), ...]. On a straight leg at the cruise speed the
    acceleration and jerk are zero, as MinSnap makes them at a piece's ends, so the pieces join
    where the single trajectory would pass anyway; each piece's quadratic program stays small
    (one over a 30 km mission's 225 legs took a minute)."""
    n = P.shape[0] - 1
    out = []
    first, c, ua = 0, P[0], u_start
    for i in range(LEGS_PER_PIECE, n - LEGS_PER_PIECE // 2, LEGS_PER_PIECE):
        ub = (P[i + 1] - P[i]) / np.linalg.norm(P[i + 1] - P[i])
        mid = 0.5 * (P[i] + P[i + 1])
        out.append((np.vstack([c, P[first + 1 : i + 1], mid]), ua, ub))
        first, c, ua = i, mid, ub
    out.append((np.vstack([c, P[first + 1 :]]), ua, u_end))
    return out


class Trajectory:
    """RotorPy MinSnap pieces flown one after another, with RotorPy's trajectory interface
    (``update(t)`` -> flat outputs; ``t_keyframes``, s, the times of every piece's points). Each
    piece starts where the one before ends, at its end velocity, with zero acceleration and jerk."""

    def __init__(self, pieces: list[Any]) -> None:
        self.pieces = pieces
        ends = np.cumsum([float(p.t_keyframes[-1]) for p in pieces])
        self.starts = np.concatenate([[0.0], ends[:-1]])
        self.t_keyframes = np.concatenate(
            [
                p.t_keyframes[: None if k == len(pieces) - 1 else -1] + t0
                for k, (p, t0) in enumerate(zip(pieces, self.starts, strict=True))
            ]
        )

    @property
    def duration(self) -> float:
        return float(self.t_keyframes[-1])

    def finite(self) -> bool:
        return all(np.all(np.isfinite(p.x_poly)) for p in self.pieces)

    def update(self, t: float) -> dict[str, Any]:
        k = min(max(int(np.searchsorted(self.starts, t, side="right")) - 1, 0), len(self.pieces) - 1)
        return self.pieces[k].update(t - self.starts[k])

    def max_axis_speed(self, per_segment: int = 64) -> float:
        """The largest |velocity| on any axis of the whole trajectory (each segment's velocity
        polynomial at ``per_segment`` times), m/s."""
        top = 0.0
        for p in self.pieces:
            for i, dt in enumerate(np.atleast_1d(p.delta_t)):
                t = np.linspace(0.0, dt, per_segment)
                top = max(top, max(float(np.abs(np.polyval(p.x_dot_poly[i, j], t)).max()) for j in range(3)))
        return top


def trajectory(P: np.ndarray, speed: float) -> tuple[Trajectory, float]:
    """(trajectory, cruise speed m/s) through the mission points ``P`` (k >= 2, 3) metres at
    ``speed`` m/s: a start from rest over :func:`ramp_length` metres, the cruise, a stop at the
    goal (:data:`RAMP_ACCEL`), each one RotorPy ``MinSnap``; the cruise's legs merged below
    :data:`MIN_LEG_SECONDS` and split above :data:`MAX_LEG_SECONDS` of flight. A mission too short
    for a start, a cruise and a stop of equal length is flown slower so that they fit. Raises
    :class:`ArgumentError` when MinSnap finds no trajectory."""
    from rotorpy.trajectories.minsnap import MinSnap

    P = _merge_close(P, max(MIN_LEG_M, MIN_LEG_SECONDS * speed))
    if P.shape[0] < 2:  # start on the goal: hover there
        P = np.vstack([P[:1], P[:1] + [0.0, 0.0, 2 * MIN_LEG_M]])
    length = float(_arc(P)[-1])
    v = min(speed, math.sqrt(length / (3 * ramp_length(1.0))))  # a start, a cruise and a stop of equal length
    d = ramp_length(v)

    def minsnap(Q: np.ndarray, v_avg: float, **kw: Any) -> Any:
        try:  # MinSnap indexes its QP solution without checking it: a failed solve is a TypeError
            return MinSnap(Q, v_avg=v_avg, v_max=V_MAX_FACTOR * v, verbose=False, **kw)
        except TypeError:
            return None

    if d < 10 * MIN_LEG_M:  # a hop of a metre or so: one MinSnap from rest to rest
        pieces = [minsnap(P, v)]
    else:
        head, rest, u0 = _cut(P, d)
        body, tail, u1 = _cut(rest, float(_arc(rest)[-1]) - d)
        shortest = max(MIN_LEG_M, 0.5 * MIN_LEG_SECONDS * v)
        body = _split_long(_merge_close(body, max(MIN_LEG_M, MIN_LEG_SECONDS * v)), MAX_LEG_SECONDS * v)
        pieces = [minsnap(_merge_close(head, shortest), 0.5 * v, v_end=v * u0)]
        for Q, ua, ub in _chunks(body, u0, u1):
            pieces.append(minsnap(Q, v, v_start=v * ua, v_end=v * ub))
        pieces.append(minsnap(_merge_close(tail, shortest), 0.5 * v, v_start=v * u1))
    if any(p is None for p in pieces) or not Trajectory(pieces).finite():
        raise ArgumentError(f"RotorPy's MinSnap found no trajectory through the mission's {P.shape[0]} points")
    return Trajectory(pieces), v


def _fly_one(
    m: Mission, speed_ms: float, scale: float, origin: np.ndarray, settings: FlightSettings, planned_m: np.ndarray
) -> UAVFlight:
    import importlib

    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor

    params = importlib.import_module(VEHICLES[settings.vehicle]).quad_params
    P = (m.points - origin) * scale
    try:
        traj, v = trajectory(P, speed_ms)
    except ArgumentError as exc:
        raise ArgumentError(f"UAV {m.uav}: {exc}") from None
    duration = traj.duration
    if duration > settings.max_seconds:
        raise ArgumentError(
            f"max_seconds: UAV {m.uav}'s trajectory takes {duration:.0f} simulated s at {v:.3g} m/s; "
            f"allowed: --max-seconds of at least that (now {settings.max_seconds:g}), or a faster --speed"
        )
    peak = traj.max_axis_speed()
    if peak > ROTORPY_AXIS_LIMIT:
        raise ArgumentError(
            f"speed: UAV {m.uav}'s trajectory reaches {peak:.1f} m/s on an axis at {v:.3g} m/s, over RotorPy's "
            f"{ROTORPY_AXIS_LIMIT:g} m/s limit; allowed: a slower --speed"
        )
    vehicle = Multirotor(
        params,
        initial_state={**_initial_state(params), "x": P[0].copy()},
        # solve_ivp's first step: the simulation step, at most twice the motor time constant (an
        # explicit RK45 step is stable up to ~3.3 of it); saves its initial-step search per step
        integrator_kwargs={"method": "RK45", "first_step": min(1.0 / settings.sim_rate, 2.0 * params["tau_m"])},
    )
    # hover-at-goal ends the run; the cap bounds it (the trajectory and a settling margin)
    t_final = min(settings.max_seconds, 1.2 * duration + 10.0)
    res = _simulate(vehicle, SE3Control(params), traj, _wind_profile(settings, settings.sim_rate), t_final, settings)
    t = np.asarray(res["time"], dtype=float)
    X, V, R = res["x"], res["v"], res["ref"]
    acc = np.linalg.norm(np.gradient(V, t, axis=0), axis=1) if t.size > 1 else np.zeros(t.size)
    return UAVFlight(
        uav=m.uav,
        time=t,
        flown=X / scale + origin,
        reference=R / scale + origin,
        tracking_error=np.linalg.norm(X - R, axis=1),
        deviation=_deviation(planned_m, X),
        speed=np.linalg.norm(V, axis=1),
        accel=acc,
        exit=str(res["exit"].value),
        duration=duration,
        speed_ms=v,
    )


def _deviation(planned: np.ndarray, X: np.ndarray, block: int = 2048) -> np.ndarray:
    """(N,) distance of each flown state X (N, 3) to the polyline ``planned`` (n, 3), in blocks of
    states (a 30-minute flight at 100 Hz against 300 samples would be a 1.3 GB array at once)."""
    seg = np.diff(planned, axis=0)[None]
    out = [seg_point_d2(planned[None, :-1], seg, X[i : i + block, None]).min(axis=1) for i in range(0, len(X), block)]
    return np.sqrt(np.concatenate(out)) if out else np.zeros(0)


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


def _mission_speeds(sc: Scenario, missions: list[Mission]) -> np.ndarray:
    """(len(missions),) each mission's speed, world units per time unit (its UAV flies one speed)."""
    return np.array([float(m.speed[0]) if m.speed.size else float(sc.speed) for m in missions])


def speed_scale(sc: Scenario, missions: list[Mission], settings: FlightSettings) -> tuple[float, str]:
    """The factor from the missions' speeds (``Mission.speed``, world units per time unit) to the m/s
    they are flown at, and a note ("" unless the scenario's speeds were slowed). With ``settings.speed``
    (m/s of a UAV at the fleet speed) the factor is it over the fleet speed; for a scenario in metres
    flown at its own speeds it is 1, times ``MAX_SPEED`` over the fastest UAV's speed when that is over
    :data:`MAX_SPEED` (the UAVs' ratios kept). :func:`fly` flies these speeds and ``uavplan export``
    writes them. ``ArgumentError`` when a speed would not be finite and > 0, or when an explicit
    ``settings.speed`` takes a UAV over :data:`MAX_SPEED`."""
    speed = settings.speed_for(sc)
    factor = 1.0 if speed is None else speed / float(sc.speed)
    speeds = _mission_speeds(sc, missions) * factor
    if not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ArgumentError(f"speed: the UAVs would fly at {speeds.tolist()} m/s; allowed: finite speeds > 0")
    if speeds.max() <= MAX_SPEED:
        return factor, ""
    if speed is not None:
        raise ArgumentError(
            f"speed: the UAVs would fly at up to {speeds.max():.3g} m/s; allowed: at most {MAX_SPEED:g} m/s"
        )
    slow = MAX_SPEED / speeds.max()
    return factor * slow, f"flown at {slow:.3g} of the scenario's speeds (at most {MAX_SPEED:g} m/s)"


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
    factor, note = speed_scale(sc, missions, settings)
    speeds = _mission_speeds(sc, missions) * factor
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
    return FlightResult(flights, first_v is None, first_v, scale, settings, list(missions), note)


def _violation(f: UAVFlight, i: int, reason: str) -> dict[str, Any]:
    return {"time": float(f.time[i]), "uav": f.uav, "reason": reason, "position": f.flown[i].tolist()}
