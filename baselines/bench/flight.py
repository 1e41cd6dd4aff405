"""``--fly`` of ``uavplan bench single|multi|versus``: each run's best path flown by RotorPy's quadrotor.

With ``--fly`` every run's best path is exported to missions (the feasibility-keeping
simplification of ``uavplan export``) and flown (:func:`uavplan_env.flight.flown_verdict`: RotorPy's
minimum-snap trajectory under its SE(3) controller, checked against the scenario's ``World`` and the
fleet's shared clock) in the worker, after the search; the run's row gains:

=========================  ============================================================
column                     meaning
=========================  ============================================================
``flight_feasible``        1 when the flight broke no World rule, kept separation and arrived
``flight_reason``          the first violation's reason ("" when feasible)
``flight_time_s``          the first violation's time, s ("" when feasible)
``flight_tracking_max_m``  the largest tracking error of the fleet, m
``flight_tracking_mean_m`` the mean tracking error over every UAV's states, m
``mission_free``           1 when every mission leg passed ``World.segments_free``
=========================  ============================================================

``--fly-scale`` (metres per world unit of a unitless scenario) and ``--fly-speed`` (m/s at the fleet
speed) default to :class:`uavplan_env.flight.FlightSettings`'s. They enter the sweep's fingerprint
only with ``--fly``, so a sweep without it keeps its fingerprint (and its ``--resume``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.bench.spec import BenchError
from baselines.errors import option_name

__all__ = ["FLY_COLUMNS", "add_fly_arguments", "fly_extras", "fly_options", "fly_section"]

FLY_COLUMNS = [
    "flight_feasible",
    "flight_reason",
    "flight_time_s",
    "flight_tracking_max_m",
    "flight_tracking_mean_m",
    "mission_free",
]


def add_fly_arguments(p: Any) -> None:
    g = p.add_argument_group("flying the best paths (extra fly: RotorPy)")
    g.add_argument("--fly", action="store_true", help="fly each run's best path with RotorPy's quadrotor")
    g.add_argument("--fly-scale", type=float, default=None, help="metres per world unit (default uavplan fly's)")
    g.add_argument("--fly-speed", type=float, default=None, help="m/s at the fleet speed (default uavplan fly's)")


def fly_options(args: Any) -> dict[str, Any] | None:
    """The flight settings of a sweep as a JSON-able dict (None without ``--fly``); BenchError
    naming the argument for a bad value or a missing extra."""
    if not getattr(args, "fly", False):
        if getattr(args, "fly_scale", None) is not None or getattr(args, "fly_speed", None) is not None:
            raise BenchError("--fly-scale/--fly-speed: they set how --fly flies; add --fly or drop them")
        return None
    from uavplan_env.errors import ArgumentError, MissingExtraError
    from uavplan_env.flight import FlightSettings, require_rotorpy

    try:
        require_rotorpy()
    except MissingExtraError as exc:
        raise BenchError(f"--fly: {exc}") from None
    kw: dict[str, Any] = {}
    if args.fly_scale is not None:
        kw["scale"] = args.fly_scale
    if args.fly_speed is not None:
        kw["speed"] = args.fly_speed
    try:
        s = FlightSettings(**kw)
    except ArgumentError as exc:
        raise BenchError(f"--fly-{option_name(exc)}: {exc}") from None
    return {"scale": s.scale, "speed": s.speed, "sim_rate": s.sim_rate, "max_seconds": s.max_seconds}


def fly_extras(sc: Any, options: dict[str, Any], waypoints: Any = None, polylines: Any = None) -> dict[str, Any]:
    """The :data:`FLY_COLUMNS` of one run's best path (``waypoints`` (n_uav, n_wp, 3) or a
    planner's ``polylines``) flown with ``options`` (:func:`fly_options`)."""
    from uavplan_env.flight import FlightSettings, flown_verdict

    if waypoints is not None and not np.all(np.isfinite(np.asarray(waypoints, dtype=float))):
        return {c: "" for c in FLY_COLUMNS}  # an agent that reported no path: nothing to fly
    r = flown_verdict(sc, waypoints=waypoints, polylines=polylines, settings=FlightSettings(**options))
    v = r.violation
    return {
        "flight_feasible": bool(r.feasible),
        "flight_reason": "" if v is None else str(v["reason"]),
        "flight_time_s": "" if v is None else float(v["time"]),
        "flight_tracking_max_m": r.tracking_error_max,
        "flight_tracking_mean_m": r.tracking_error_mean,
        "mission_free": all(m.free for m in r.missions),
    }


def _flag(v: str) -> bool:
    return v in ("1", "True", "true")


def fly_section(rows: list[dict[str, str]], tasks: list[str], algs: list[str]) -> str:
    """The summary's "flown" table (empty without ``--fly`` columns): per scenario and algorithm the
    share of best paths feasible as planned and as flown, the tracking errors and the reasons."""
    if not rows or "flight_feasible" not in rows[0]:
        return ""
    from baselines.bench.report import md_table

    out = [
        "\n## Flown by RotorPy's quadrotor (`--fly`)\n\n"
        "Each run's best path exported to missions and flown (minimum-snap trajectory, SE(3) "
        "controller, quadrotor model), the flown states checked against the scenario's World and "
        "the fleet's shared clock. Planned = the cost's verdict; flown = the flight's.\n\n"
    ]
    body = []
    for task in tasks:
        for a in algs:
            rs = [r for r in rows if r["task"] == task and r["algorithm"] == a and r.get("flight_feasible", "") != ""]
            if not rs:
                continue
            planned = np.mean([_flag(r.get("feasible", "0")) for r in rs])
            flown = np.mean([_flag(r["flight_feasible"]) for r in rs])
            tmax = [float(r["flight_tracking_max_m"]) for r in rs]
            tmean = [float(r["flight_tracking_mean_m"]) for r in rs]
            reasons: dict[str, int] = {}
            for r in rs:
                if r["flight_reason"]:
                    reasons[r["flight_reason"]] = reasons.get(r["flight_reason"], 0) + 1
            why = ", ".join(f"{k} {v}" for k, v in sorted(reasons.items())) or "-"
            body.append(
                [
                    task,
                    a,
                    str(len(rs)),
                    f"{100 * planned:.0f}%",
                    f"{100 * flown:.0f}%",
                    f"{np.median(tmax):.2f}",
                    f"{max(tmax):.2f}",
                    f"{np.mean(tmean):.2f}",
                    why,
                ]
            )
    out.append(
        md_table(
            [
                "scenario",
                "algorithm",
                "runs",
                "feasible planned",
                "feasible flown",
                "tracking max (median, m)",
                "tracking max (worst, m)",
                "tracking mean (m)",
                "first violations",
            ],
            body,
        )
    )
    return "".join(out)
