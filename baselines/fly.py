"""``uavplan fly``: fly a planned path with a quadrotor model and check the flight against the world.

    uavplan plan --scenario paper-single --algorithm sdscho --out out/demo
    uavplan fly out/demo --dynamics rotorpy                  # -> out/demo/flight.json, flight.png
    uavplan fly out/demo --dynamics rotorpy --wind constant:3,0,0 --force

The missions are the ones ``uavplan export`` writes (same ``--spacing`` / ``--tolerance``); each
UAV flies RotorPy's minimum-snap trajectory through its mission at its speed, tracked by RotorPy's
SE(3) controller on its quadrotor model (:mod:`uavplan_env.flight.quadrotor`), and the flown states
are checked against the scenario's ``World`` and, for a fleet, against each other on the shared
clock. ``flight.json`` holds the verdict, the first violation (time, UAV, reason), the tracking
error (max, mean), the largest speed and acceleration, per UAV and for the fleet; ``flight.png``
the planned against the flown path (top view and altitude profile).

Scale of a unitless scenario: ``--scale`` metres per world unit (default 1: the 100-unit paper
map becomes a 100 m square); ``--speed`` m/s of a UAV at the fleet speed, at most 15 (default 5
for a unitless scenario, the scenario's own speeds for one in metres, slowed to at most 15 m/s;
each UAV keeps its own speed's ratio). ``--sim-rate`` Hz (default 50) and ``--max-seconds``
(default 3600 simulated seconds per UAV; a longer trajectory is refused before it is flown) bound
the simulation.
``--wind``: none, ``constant:wx,wy,wz`` or ``dryden:wx,wy,wz,sx,sy,sz`` (m/s; Dryden gusts seeded
by ``--seed``).

Exit status: 0 when the flight stayed feasible, 1 when it did not, 2 for a user mistake (one line
on stderr; nothing is overwritten without ``--force``). Needs the ``fly`` extra (rotorpy).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from baselines.cliargs import describe, nonnegative_int, out_dir_problem
from baselines.errors import option_name
from baselines.export import (
    add_path_arguments,
    check_scale,
    describe_missions,
    file_problem,
    finite_positive,
    load_result,
    usage_error,
)

DYNAMICS = ("rotorpy",)


def add_parser(subparsers) -> argparse.ArgumentParser:
    from uavplan_env.flight.quadrotor import VEHICLES, FlightSettings

    d = FlightSettings()
    p = subparsers.add_parser(
        "fly",
        help="fly a planned path with RotorPy's quadrotor; check the flight; write flight.json",
        description=describe(__doc__),
    )
    add_path_arguments(p)
    p.add_argument("--dynamics", choices=DYNAMICS, default="rotorpy", help="the vehicle model (default rotorpy)")
    p.add_argument(
        "--wind", default="none", help="none | constant:wx,wy,wz | dryden:wx,wy,wz,sx,sy,sz (m/s; default none)"
    )
    p.add_argument(
        "--sim-rate", type=finite_positive, default=d.sim_rate, help="simulation steps per second, in [20, 1000]"
    )
    p.add_argument(
        "--max-seconds", type=finite_positive, default=d.max_seconds, help="cap on simulated seconds per UAV"
    )
    p.add_argument("--vehicle", choices=tuple(VEHICLES), default=d.vehicle, help="RotorPy's parameter set")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the Dryden gusts (default 0)")
    p.add_argument(
        "--out", dest="out_dir", default=None, help="folder for flight.json, flight.png (default RESULT_DIR)"
    )
    p.add_argument("--no-pictures", action="store_true", help="do not write flight.png")
    p.set_defaults(func=run)
    return p


def settings_from(cmd: str, args: argparse.Namespace, sc: Any) -> Any:
    """The :class:`FlightSettings` of the arguments; SystemExit(one line) naming the argument."""
    from uavplan_env.errors import ArgumentError
    from uavplan_env.flight.quadrotor import FlightSettings

    check_scale(cmd, sc, args.scale)
    try:
        s = FlightSettings(
            scale=args.scale,
            speed=args.speed,
            sim_rate=args.sim_rate,
            max_seconds=args.max_seconds,
            wind=args.wind,
            vehicle=args.vehicle,
            seed=args.seed,
        )
    except ArgumentError as exc:
        raise usage_error(cmd, f"argument --{option_name(exc)}: {exc}") from None
    return s


def run(args: argparse.Namespace) -> int:
    from uavplan_env.errors import ArgumentError, MissingExtraError
    from uavplan_env.flight import fly, missions, require_rotorpy

    try:
        require_rotorpy()
    except MissingExtraError as exc:
        raise usage_error("fly", f"argument --dynamics rotorpy: {exc}") from None
    sc, S, result = load_result("fly", args.result_dir, args.scenario)
    settings = settings_from("fly", args, sc)
    out = Path(args.out_dir if args.out_dir is not None else args.result_dir)
    problem = out_dir_problem(out)
    if problem:
        raise usage_error("fly", f"argument --out: {problem}")
    targets = [out / "flight.json"] + ([] if args.no_pictures else [out / "flight.png"])
    for f in targets:
        problem = file_problem(f, args.force)
        if problem:
            raise usage_error("fly", f"argument --out: {problem}")
    try:
        ms = missions(sc, S, spacing=args.spacing, tolerance=args.tolerance)
    except ArgumentError as exc:
        raise usage_error("fly", f"argument --{option_name(exc)}: {exc}") from None
    scale = settings.scale_for(sc)
    for line in describe_missions(ms, scale):
        print(line)
    try:
        flight = fly(sc, ms, S, settings)
    except ArgumentError as exc:  # a flight RotorPy cannot fly or the budget cannot hold: one line
        field = str(exc).split(":")[0]
        if field in ("max_seconds", "speed"):  # the simulated-time budget, RotorPy's speed envelope
            raise usage_error("fly", f"argument --{field.replace('_', '-')}: {exc}") from None
        raise usage_error("fly", f"{exc}; try other --spacing, --tolerance or --speed") from None
    doc = {
        "result_dir": str(args.result_dir),
        "scenario": sc.name,
        "algorithm": result.get("algorithm"),
        "planned_feasible": result.get("feasible"),
        **flight.as_dict(),
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "flight.json").write_text(json.dumps(_finite(doc), indent=2, allow_nan=False) + "\n")
    if not args.no_pictures:
        save_flight_png(sc, S, flight, out / "flight.png", title=f"{sc.name}: {result.get('algorithm')}")
    for u in flight.uavs:
        s = u.summary()
        print(
            f"UAV {u.uav + 1}: flew {s['flown_seconds']:.1f} s at {s['speed_m_s']:.3g} m/s; tracking error "
            f"max {s['tracking_error_max_m']:.2f} m, mean {s['tracking_error_mean_m']:.2f} m; max speed "
            f"{s['max_speed_m_s']:.2f} m/s, max acceleration {s['max_accel_m_s2']:.2f} m/s^2; {s['exit']}"
        )
    v = flight.violation
    verdict = (
        "feasible" if v is None else f"INFEASIBLE: {v['reason']} at t = {v['time']:.2f} s (UAV {_uav_label(v['uav'])})"
    )
    print(f"flight: {verdict}")
    print(f"wrote {', '.join(map(str, targets))}")
    return 0 if flight.feasible else 1


def _uav_label(uav: Any) -> str:
    return " and ".join(str(u + 1) for u in uav) if isinstance(uav, list) else str(uav + 1)


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    return obj


def save_flight_png(sc: Any, planned: np.ndarray, flight: Any, path: Path, title: str = "") -> Path:
    """Planned (the cost's flown path) against flown (RotorPy): top view and altitude profiles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from uavplan_env import render
    from uavplan_env.world import World

    n = 400
    flown = np.stack([_resample(f.flown, n) for f in flight.uavs])
    top = render.render_top(sc, [planned, flown], labels=["planned", "flown (RotorPy)"], title=title)
    world = World(sc)
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5), gridspec_kw={"width_ratios": [1.1, 1]})
    a.imshow(top)
    a.axis("off")
    scale = flight.scale
    for u, f in enumerate(flight.uavs):
        P = planned[u]
        s_p = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P[:, :2], axis=0), axis=1))]) * scale
        s_f = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(f.flown[:, :2], axis=0), axis=1))]) * scale
        ground = world.ground(P[:, 0], P[:, 1]) * scale
        b.fill_between(s_p, 0, ground, color="0.85", label="ground under the plan" if u == 0 else None)
        b.plot(s_p, P[:, 2] * scale, "--", color=f"C{u}", label=f"UAV {u + 1} planned")
        b.plot(s_f, f.flown[:, 2] * scale, "-", color=f"C{u}", alpha=0.7, label=f"UAV {u + 1} flown")
    v = flight.violation
    verdict = "flight feasible" if flight.feasible else f"first violation: {v['reason']} at {v['time']:.1f} s"
    b.set_title(f"altitude profile; max tracking error {flight.tracking_error_max:.2f} m; {verdict}", fontsize=9)
    b.set_xlabel("horizontal distance flown (m)")
    b.set_ylabel("altitude (m)")
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _resample(X: np.ndarray, n: int) -> np.ndarray:
    idx = np.linspace(0, X.shape[0] - 1, n)
    return np.stack([np.interp(idx, np.arange(X.shape[0]), X[:, k]) for k in range(3)], axis=1)
