"""``uavplan plan``: one optimizer or planner on one scenario -> ``result.json``, ``path.png``, ``top.png``.

    uavplan plan --scenario paper-single --algorithm sdscho --seed 0 --pop-size 30 --iterations 300 --out out/demo
    uavplan plan --scenario paper-single --algorithm rrtstar --time-limit 2 --objective length --out out/rrt
    uavplan plan --scenario paper-single --algorithm rrtstar+cmaes --time-limit 1 --max-evals 9000 --out out/hyb
    uavplan plan --init-from out/rrt --algorithm cmaes --max-evals 9000 --out out/refined

``--algorithm`` is an optimizer (``optimizers.available()``), ``straight``, or a classical planner
(:mod:`baselines.planners`: rrtstar, informed-rrtstar, bitstar, prmstar, astar; extra ``ompl``)
with ``--time-limit`` (wall seconds per UAV), ``--objective length|cost``, ``--resolution`` and
``--margin``. A planner's ``result.json`` has the same fields as an optimizer's, scored on its
polyline (``PathCost.score_polylines``), plus ``polyline`` (per UAV, its vertices), ``fit`` (the
least-squares fit to the scenario's waypoints, which ``waypoints`` holds, and the fit's own cost
and verdict) and ``planner`` (its settings and per-UAV details). ``--no-pictures`` skips the PNGs.
A planner that finds no path for some UAV within its time limit says so on stderr, writes
``found: false`` into ``result.json`` (the straight start-goal segment stands in for that UAV and
is scored) and exits with status 3 (``NOT_FOUND``); otherwise ``found`` is true and the status 0.

Every numba kernel the run calls is compiled (first run on a machine) or loaded from numba's disk
cache before the clock starts (:func:`uavplan_env.warmup.warm_up`); ``uavplan`` prints one line
on stderr when it compiles, with the time it took.

A hybrid ``PLANNER+OPTIMIZER`` (``rrtstar+cmaes``, ``bitstar+cmaes``, ``astar+cmaes``, any pair;
:mod:`baselines.planners.hybrid`) plans for ``--time-limit`` s per UAV, fits and encodes the
polyline, and refines it with the optimizer for ``--max-evals`` evaluations (default pop-size x
iterations); ``result.json`` charges both: ``budget.planner_seconds`` (wall time) and
``evaluations`` (the optimizer's), plus ``start`` (the encoded fit's cost) and ``polyline``.
``--init-from RESULT_DIR`` refines an earlier result: its ``waypoints`` are the optimizer's start
(``x0``; CMA-ES with the hybrid's local defaults, sigma0 0.05 and no restarts).

Before planning it prints the cost terms of the straight start-goal path and a few hand-made
detours (the calibration of errata E6). ``--algorithm straight`` skips the optimizer and reports
the straight path itself. ``--animate`` also writes ``fleet.gif`` (the fleet flying its paths on
the shared clock, :func:`uavplan_env.render.animate_fleet`), ``--html`` writes ``plan.html`` (an
interactive 3-D view, :func:`uavplan_env.render.html.save_html`; needs the ``viz`` extra).

Every argument is checked before any work starts (the scenario is loaded, the optimizer built,
``--out`` probed); a mistake ends in one line naming the argument. The progress bar is live on a
terminal and a few plain lines otherwise (:mod:`baselines.progress`); ``--no-progress`` drops it,
``--quiet`` prints nothing but errors.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from baselines.cliargs import bounded_int, describe, nonnegative_int, out_dir_problem, positive_int
from baselines.errors import option_name

#: Exit status of a planner that found no path for some UAV (result.json then has ``found: false``).
NOT_FOUND = 3
#: planners budgeted by their grid, not by --time-limit (baselines.planners.grid)
GRID_PLANNERS = ("astar",)
# the paper's symbol of each cost term (uavplan_env.TERMS), for the printed tables
SYMBOL = {"path": "J_path", "height": "J_height", "curve": "J_curve", "threat": "J_o", "collision": "J_m"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "plan",
        help="plan one scenario with one optimizer or classical planner; write result.json and PNGs",
        description=describe(__doc__),
    )
    p.add_argument(
        "--scenario",
        default=None,
        help="built-in name or TOML path (default paper-single; with --init-from the result's scenario)",
    )
    from baselines.planners import PLANNERS
    from optimizers import available
    from optimizers.registry import OPTIONAL

    p.add_argument(
        "--algorithm",
        default="sdscho",
        help=f"an optimizer ({', '.join(n for n in available() if n not in OPTIONAL)}; {', '.join(OPTIONAL)} with their extras), a classical "
        f"planner ({', '.join(PLANNERS)}; extra ompl), a hybrid PLANNER+OPTIMIZER (e.g. rrtstar+cmaes) or 'straight' "
        "(default sdscho)",
    )
    p.add_argument(
        "--init-from",
        default=None,
        metavar="RESULT_DIR",
        help="start the optimizer from the waypoints of an earlier result (RESULT_DIR/result.json)",
    )
    p.add_argument("--seed", type=nonnegative_int, default=0, help="random seed, an integer >= 0 (default 0)")
    p.add_argument("--pop-size", type=bounded_int("pop_size"), default=30, help="population size (default 30)")
    p.add_argument(
        "--iterations", type=bounded_int("iterations"), default=300, help="optimizer iterations (default 300)"
    )
    p.add_argument(
        "--max-evals",
        type=positive_int,
        default=None,
        help="hard budget of cost evaluations (default: pop-size x iterations, as the algorithm spends)",
    )
    p.add_argument(
        "--encoding",
        default=None,
        help="decision-vector encoding of the waypoints: free | corridor (default: PlanningProblem's)",
    )
    p.add_argument("--out", default="out/plan", help="output directory (default out/plan)")
    p.add_argument(
        "--animate",
        action="store_true",
        help="also write fleet.gif: the fleet flying its paths on the shared clock (top view)",
    )
    p.add_argument(
        "--fps",
        type=positive_int,
        default=10,
        help="frames per second of fleet.gif, one of 1, 2, 4, 5, 10, 20, 25, 50 (default 10)",
    )
    p.add_argument(
        "--gif-seconds", type=float, default=10.0, help="length of the flight in fleet.gif, in seconds (default 10)"
    )
    p.add_argument(
        "--html",
        action="store_true",
        help="also write plan.html: an interactive 3-D view (self-contained; needs uavplan[viz])",
    )
    p.add_argument(
        "--time-limit",
        type=float,
        default=1.0,
        help="sampling planners only: wall seconds of planning per UAV, > 0 (default 1); astar has no time "
        "limit: its grid search runs to completion, its time set by --resolution",
    )
    p.add_argument("--objective", default="length", help="planners only: length | cost (default length)")
    p.add_argument(
        "--resolution",
        type=float,
        default=None,
        help="planners only: world units of terrain checks along a motion and of astar's grid "
        "(default 1; in a metric scenario its grid cell, else 1 %% of its span)",
    )
    p.add_argument(
        "--margin",
        type=float,
        default=None,
        help="planners only: obstacle inflation, world units >= 0 (default 0.5; in a metric scenario half the resolution)",
    )
    p.add_argument("--no-pictures", action="store_true", help="do not write path.png and top.png")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors (implies --no-progress)")
    p.set_defaults(func=run)
    return p


def _verdict(res, i: int = 0) -> str:
    return "feasible" if res.feasible[i] else str(res.reason[i])


def picture_contents(algorithm: str, sc, straight: np.ndarray, W: np.ndarray, final, planned):
    """What path.png / top.png (and plan.html) draw and their titles: every path drawn is labelled
    with its own cost and verdict, and the title's cost is a path that is drawn.

    -> ``(title, paths, labels, gif_title)``. An optimizer (or ``straight``): the straight path and
    the plan's waypoints (smoothed as the cost flies them), titled with the plan's cost. A planner:
    the straight path, the waypoint fit and the polyline the planner found (the path scored, drawn
    as flown: sampled along its length, not smoothed; drawn last, in the thicker line), titled with
    both costs; ``fleet.gif`` flies the fit and its title names it."""
    import uavplan_env as ue

    cost = ue.PathCost(sc)
    ref = cost(straight[None])
    plan_label = f"{algorithm}: {final.total[0]:.1f} ({_verdict(final)})"
    if algorithm == "straight":
        title = f"{sc.name}: straight, cost {final.total[0]:.1f} ({_verdict(final)})"
        return title, [W], [plan_label], title
    straight_label = f"straight: {ref.total[0]:.1f} ({_verdict(ref)})"
    if planned is None:
        title = f"{sc.name}: {algorithm}, cost {final.total[0]:.1f} ({_verdict(final)})"
        return title, [straight, W], [straight_label, plan_label], title
    fit = planned.fit_cost
    samples = cost.score_polylines(planned.polylines, return_samples=True).samples[0]  # (n_uav, n_samples, 3)
    fit_label = f"{algorithm} waypoint fit: {fit.total[0]:.1f} ({_verdict(fit)})"
    title = (
        f"{sc.name}: {algorithm} polyline {final.total[0]:.1f} ({_verdict(final)}), "
        f"waypoint fit {fit.total[0]:.1f} ({_verdict(fit)})"
    )
    gif_title = f"{sc.name}: {algorithm} waypoint fit, cost {fit.total[0]:.1f} ({_verdict(fit)})"
    return (
        title,
        [straight, W, samples],
        [straight_label, fit_label, f"{algorithm} polyline: {plan_label.split(': ', 1)[1]}"],
        gif_title,
    )


def planned_evaluations(args) -> int | None:
    """The cost evaluations the optimizer run will spend, for the progress bar: ``--max-evals`` or
    what ``--iterations`` of the algorithm's schedule need (``Optimizer.run_evaluations``: SDSCHO
    spends up to 3 N per iteration), whichever ends the run first; None when the algorithm has no
    fixed schedule (``cmaes``, the adapters) and no ``--max-evals`` (the bar then counts iterations)."""
    import optimizers

    cls = optimizers.get(args.algorithm)
    full = cls.run_evaluations(args.iterations, args.pop_size, dict(cls.default_params))
    if args.max_evals is None:
        return full
    return int(args.max_evals) if full is None else min(int(args.max_evals), full)


def planner_budget(args) -> str:
    """How a planner run is budgeted, for the line printed before it: ``"2 s each"`` (wall seconds
    per UAV) for the sampling planners; the grid's resolution for ``astar``, which has no time limit."""
    if args.algorithm in GRID_PLANNERS:
        res = "of the scenario's scale" if args.resolution is None else f"{args.resolution:g}"  # None: the default
        return f"grid resolution {res}, no time limit (the grid search runs to completion)"
    return f"{args.time_limit:g} s each"


def _fmt(v: float) -> str:
    if not np.isfinite(v):
        return f"{v:>10}"
    return f"{v:10.1f}" if abs(v) < 1e6 else f"{v:10.3g}"


def _table(rows, weights) -> str:
    from uavplan_env import TERMS

    w1, w2, w3 = weights
    names = [SYMBOL.get(k, k) for k in TERMS]
    head = f"{'path':<34} {'total':>10} " + " ".join(f"{n:>10}" for n in names) + "  verdict"
    lines = [head, "-" * len(head)]
    for name, res, i in rows:
        verdict = "feasible" if res.feasible[i] else f"infeasible: {res.reason[i]}"
        lines.append(
            f"{name[:34]:<34} {_fmt(float(res.total[i]))} "
            + " ".join(_fmt(float(res.terms[k][i])) for k in TERMS)
            + f"  {verdict}"
        )
    lines.append(
        f"(total = {w1}*J_path + {w2}*J_height + {w3}*J_curve + J_o + J_m; penalties sit inside the "
        "term they belong to)"
    )
    return "\n".join(lines)


def _finite(obj):
    """``obj`` with every non-finite float replaced by None (JSON null)."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    return obj


def _check_planner_settings(args: argparse.Namespace, planner_name: str) -> None:
    """The planner options of ``args`` as :class:`PlannerSettings` checks them, and PRM*'s objective:
    a mistake is one usage line, before any planning (planners and the planner half of a hybrid)."""
    from baselines import planners

    try:
        planners.PlannerSettings(
            time_limit=args.time_limit,
            resolution=args.resolution,
            objective=args.objective,
            margin=args.margin,
            seed=args.seed,
        )
    except ValueError as exc:
        raise _usage(f"argument --{option_name(exc)}: {exc}") from None
    if planner_name == "prmstar" and args.objective != "length":
        from baselines.planners.sampling import PRM_OBJECTIVE_ERROR

        raise _usage(f"argument --{PRM_OBJECTIVE_ERROR}")


def _usage(message: str) -> SystemExit:
    """A user mistake: ``uavplan`` prints the one line and exits with status 2."""
    return SystemExit(f"uavplan plan: error: {message}")


def _prepare(args):
    """Check every argument before any work: -> (scenario, problem). Raises SystemExit(one line)."""
    import uavplan_env as ue
    from uavplan_env.cost.problem import DEFAULT_ENCODING, ENCODINGS
    from uavplan_env.render import GIF_FPS, MAX_FRAMES

    for name in ("seed", "pop_size", "iterations", "max_evals", "fps"):  # argparse types check these for the CLI
        v, low = getattr(args, name, None), 0 if name == "seed" else 1
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < low):
            raise _usage(f"argument --{name.replace('_', '-')}: must be an integer >= {low}, got {v!r}")
    if args.fps not in GIF_FPS:  # checked with or without --animate: a bad value is a mistake either way
        raise _usage(
            f"argument --fps: got {args.fps}; allowed: one of {', '.join(map(str, GIF_FPS))} "
            "(a GIF frame delay is a whole number of 1/100 s)"
        )
    if not (np.isfinite(args.gif_seconds) and args.gif_seconds > 0):
        raise _usage(f"argument --gif-seconds: got {args.gif_seconds}; allowed: a finite number > 0")
    product = args.gif_seconds * args.fps  # inf for --gif-seconds 1e308: compared first, never ceil'ed
    if product > MAX_FRAMES or math.ceil(product - 1e-9) + 1 > MAX_FRAMES:  # animate_fleet's frame count
        raise _usage(
            f"argument --gif-seconds: {args.gif_seconds:g} s at {args.fps} fps needs {product + 1:.4g} "
            f"frames; allowed: at most {MAX_FRAMES} frames "
            f"(--gif-seconds <= {(MAX_FRAMES - 1) / args.fps:g} at --fps {args.fps})"
        )
    if args.html:
        try:
            import plotly  # noqa: F401
        except ModuleNotFoundError:
            raise _usage(
                "argument --html: needs plotly, an optional dependency; allowed: pip install 'uavplan[viz]', "
                "or drop --html"
            ) from None
    problem = out_dir_problem(args.out)
    if problem:
        raise _usage(f"argument --out: {problem}")
    start = _init_from(args)
    if args.scenario is None:
        args.scenario = "paper-single" if start is None else start.get("scenario_source", start["scenario"])
    try:
        sc = ue.load_scenario(args.scenario)
    except ue.ScenarioError as exc:
        raise _usage(f"argument --scenario: {exc}") from None
    if args.encoding is None:
        args.encoding = DEFAULT_ENCODING
    if args.encoding not in ENCODINGS:
        raise _usage(f"argument --encoding: got {args.encoding!r}; allowed: {' | '.join(ENCODINGS)}")
    prob = ue.PlanningProblem(sc, encoding=args.encoding)
    from baselines import planners
    from baselines.planners import hybrid

    if (planners.is_planner(args.algorithm) or hybrid.is_hybrid(args.algorithm)) and start is not None:
        raise _usage(
            f"argument --init-from: refines with an optimizer; allowed --algorithm: {', '.join(_optimizer_names())}"
        )
    if hybrid.is_hybrid(args.algorithm):
        try:
            planner_name, optimizer_name = hybrid.check_hybrid(args.algorithm)
        except ValueError as exc:
            raise _usage(f"argument --{exc}") from None
        _check_planner_settings(args, planner_name)
        _check_optimizer(args, prob, optimizer_name, hybrid.refine_params(optimizer_name))
    elif planners.is_planner(args.algorithm):
        if args.algorithm not in planners.available():
            raise _usage(
                f"argument --algorithm: {args.algorithm} needs {planners.PLANNERS[args.algorithm]}; allowed: "
                "pip install 'uavplan[ompl]'"
            )
        _check_planner_settings(args, args.algorithm)
        if args.algorithm == "astar":  # the grid's size, before anything is allocated
            from baselines.planners.base import default_scale
            from baselines.planners.grid import check_grid

            try:
                check_grid(sc.box, default_scale(sc)[0] if args.resolution is None else args.resolution)
            except ValueError as exc:
                raise _usage(f"argument --resolution: {exc}") from None
    elif args.algorithm != "straight":
        import optimizers
        from optimizers.registry import OPTIONAL

        if args.algorithm in OPTIONAL and args.algorithm not in optimizers.available():
            try:
                optimizers.get(args.algorithm)
            except optimizers.MissingLibraryError as exc:  # the adapter's library: name the extra
                raise _usage(f"argument --algorithm: {exc}") from None
        if args.algorithm not in optimizers.available():
            raise _usage(
                f"argument --algorithm: {args.algorithm!r} is unknown; allowed: "
                f"{', '.join(optimizers.available())}, straight, {', '.join(planners.PLANNERS)}, PLANNER+OPTIMIZER"
            )
        if start is None:
            _check_optimizer(args, prob, args.algorithm, {}, max_iter=args.iterations)
        else:
            _check_optimizer(args, prob, args.algorithm, hybrid.refine_params(args.algorithm))
    elif start is not None:
        raise _usage(
            f"argument --init-from: refines with an optimizer; allowed --algorithm: {', '.join(_optimizer_names())}"
        )
    if start is not None:
        args.start_waypoints = _start_waypoints(args, start, sc)
    return sc, prob


def _warm_up(args, sc, problem) -> None:
    """Compile (or load from numba's disk cache) every kernel this run calls before its clock starts:
    the cost's and, for a planner, the World's (:func:`uavplan_env.warmup.warm_up`), and an
    optimizer's own (a few iterations of it on a sphere function of the same bounds)."""
    from baselines import planners
    from baselines.planners import hybrid
    from uavplan_env.warmup import compile_notice, warm_up

    parts = hybrid.split_hybrid(args.algorithm)  # a hybrid warms its planner's World and its optimizer
    with compile_notice(enabled=not args.quiet):
        warm_up(sc, world=planners.is_planner(args.algorithm) or parts is not None)
        if args.algorithm == "straight" or planners.is_planner(args.algorithm):
            return
        import optimizers

        optimizers.minimize(
            lambda X: (X * X).sum(axis=1),
            problem.lower,
            problem.upper,
            algorithm=args.algorithm if parts is None else parts[1],
            pop_size=args.pop_size,
            max_iter=min(args.iterations, 10),
            seed=0,
        )


def _optimizer_names() -> list[str]:
    import optimizers

    return optimizers.available()


def _check_optimizer(args, prob, name: str, params: dict, max_iter: int | None = None) -> None:
    """The optimizer checks its own settings (population, budget, seed) without evaluating anything."""
    import optimizers

    try:
        optimizers.create(
            name,
            prob.lower,
            prob.upper,
            pop_size=args.pop_size,
            max_iter=max_iter,
            seed=args.seed,
            max_evals=args.max_evals,
            **params,
        )
    except (TypeError, ValueError) as exc:
        raise _usage(f"--algorithm {args.algorithm}: {exc}") from None


def _init_from(args) -> dict | None:
    """The earlier result named by ``--init-from`` (its parsed result.json), None without; one line on a mistake."""
    if getattr(args, "init_from", None) is None:
        return None
    path = Path(args.init_from)
    path = path / "result.json" if path.is_dir() else path
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise _usage(
            f"argument --init-from: no result.json at {path}; allowed: the --out directory of a plan run"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _usage(f"argument --init-from: cannot read {path} ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("scenario"), str) or "waypoints" not in data:
        raise _usage(f"argument --init-from: {path} is not a plan result (needs 'scenario' and 'waypoints')")
    return data


def _start_waypoints(args, start: dict, sc) -> np.ndarray:
    """(n_uav, n_waypoints, 3) the earlier result's waypoints, checked against the scenario."""
    if start["scenario"] != sc.name:
        raise _usage(
            f"argument --init-from: the result is of scenario {start['scenario']!r}, not {sc.name!r}; "
            f"allowed: --scenario {start['scenario']} (or leave --scenario out)"
        )
    try:
        W = np.asarray(start["waypoints"], dtype=float)
    except (TypeError, ValueError):
        W = np.zeros(0)
    shape = (sc.n_uav, sc.n_waypoints, 3)
    if W.shape != shape or not np.all(np.isfinite(W)):
        raise _usage(f"argument --init-from: waypoints of shape {W.shape}; allowed: finite, shape {shape}")
    return W


def run(args) -> int:
    from baselines.planners.base import default_scale
    from baselines.progress import progress_bar
    from uavplan_env import TERMS, render
    from uavplan_env.cost.calibration import reference_paths
    from uavplan_env.scenario import scenario_frame

    sc, problem = _prepare(args)
    say = (lambda *a, **k: None) if args.quiet else print
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    _warm_up(args, sc, problem)  # compiles (first run on a machine) before any clock starts
    refs = reference_paths(sc)
    ref_res = problem.cost(np.stack(list(refs.values())))
    say(
        f"scenario {sc.name}: {sc.n_uav} UAV(s), {sc.n_waypoints} waypoints, {args.encoding} encoding, "
        f"dim {problem.dim}"
    )
    say("calibration (straight start-goal path and hand-made detours):")
    say(_table([(k, ref_res, i) for i, k in enumerate(refs)], sc.weights))
    say()
    sys.stdout.flush()  # the tables before the progress lines on stderr, also when both go to one pipe

    from baselines import planners
    from baselines.planners import hybrid

    history: list[float] = []
    planned = None
    hyb = None  # a hybrid's or a refinement's record: planner seconds, start cost, optimizer settings
    t0 = time.perf_counter()
    if hybrid.is_hybrid(args.algorithm) or getattr(args, "start_waypoints", None) is not None:
        W, nfev, nit, planned, hyb, history = _refine(args, sc, problem, say)
    elif args.algorithm == "straight":
        W = refs["straight"]
        nfev, nit = 1, 0
    elif planners.is_planner(args.algorithm):
        say(f"{args.algorithm}: planning {sc.n_uav} UAV(s), {planner_budget(args)}, objective {args.objective}")
        planned = planners.plan(
            args.algorithm,
            sc,
            time_limit=args.time_limit,
            resolution=args.resolution,
            objective=args.objective,
            margin=args.margin,
            seed=args.seed,
        )
        W = planned.waypoints
        nfev, nit = 1, 0
    else:
        import optimizers

        evals = planned_evaluations(args)  # the bar counts evaluations when the run's total is known
        bar = progress_bar(
            evals or args.iterations,
            f"{args.algorithm} on {sc.name}",
            unit="evals" if evals else "it",
            enabled=not (args.no_progress or args.quiet),
        )

        def callback(opt):
            history.append(float(opt.best_f))
            # the postfix before the update: a line printed by the update shows this iteration's values
            bar.set_postfix(best=f"{opt.best_f:.1f}", **({"it": opt.nit} if evals else {"nfev": opt.nfev}))
            bar.update((opt.nfev if evals else opt.nit) - bar.n)

        try:
            res = optimizers.minimize(
                problem.objective,
                problem.lower,
                problem.upper,
                algorithm=args.algorithm,
                pop_size=args.pop_size,
                max_iter=args.iterations,
                seed=args.seed,
                max_evals=args.max_evals,
                callback=callback,
            )
        finally:
            bar.close()
        W = problem.decode(res.x)[0]
        nfev, nit = int(res.nfev), int(res.nit)
        if len(res.history):
            history = [float(v) for v in res.history]
    seconds = time.perf_counter() - t0

    # a planner: its polyline, as flown; a hybrid: the refined waypoints
    final = problem.cost(W[None]) if planned is None or hyb is not None else planned.cost
    found = planned is None or hyb is not None or all(planned.found)  # False: a planner found no path for some UAV
    shown = args.algorithm if found else f"{args.algorithm} (none found: straight)"
    result = {
        "scenario": sc.name,
        "scenario_source": str(args.scenario),  # the built-in name or TOML path (what --init-from reloads)
        **scenario_frame(sc),
        "algorithm": args.algorithm,
        "encoding": args.encoding,
        "seed": args.seed,
        "pop_size": args.pop_size,
        "iterations": nit,
        "evaluations": nfev,
        "budget": (
            {
                "pop_size": args.pop_size,
                "iterations": args.iterations,
                "max_evals": args.max_evals,
                "evaluations_used": nfev,
            }
            if planned is None and hyb is None
            else {"time_limit": args.time_limit, "evaluations_used": nfev}
            if hyb is None
            else hyb["budget"]
        ),
        "seconds": round(seconds, 3),
        "total_cost": float(final.total[0]),
        **{k: float(final.terms[k][0]) for k in TERMS},
        "feasible": bool(final.feasible[0]),
        "reason": str(final.reason[0]),
        "found": found,
        "weights": list(sc.weights),
        "per_uav": [
            {
                "total": float(final.per_uav_total[0, u]),
                **{k: float(final.per_uav_terms[k][0, u]) for k in TERMS},
                "feasible": bool(final.per_uav_feasible[0, u]),
                "reason": str(final.per_uav_reason[0, u]),
                "path_length": float(final.path_length[0, u]),
                "max_turn_deg": float(final.max_turn_deg[0, u]),
                "max_climb_deg": float(final.max_climb_deg[0, u]),
            }
            for u in range(sc.n_uav)
        ],
        "waypoints": W.tolist(),
        "history": history,
        "calibration": [
            {
                "name": k,
                "total": float(ref_res.total[i]),
                **{t: float(ref_res.terms[t][i]) for t in TERMS},
                "feasible": bool(ref_res.feasible[i]),
                "reason": str(ref_res.reason[i]),
            }
            for i, k in enumerate(refs)
        ],
    }
    if hyb is not None:
        result["hybrid"] = {k: v for k, v in hyb.items() if k != "budget"}
    if planned is not None:
        fit = planned.fit_cost
        result["polyline"] = [V.tolist() for V in planned.polylines]
        result["fit"] = {
            "total_cost": float(fit.total[0]),
            "feasible": bool(fit.feasible[0]),
            "reason": str(fit.reason[0]),
            **{k: float(fit.terms[k][0]) for k in TERMS},
            **planned.fit_info,
        }
        result["planner"] = {
            "time_limit": args.time_limit,
            "objective": args.objective,
            # the values planned with: given, or the scenario's scale (PlannerSettings.for_scenario)
            "resolution": args.resolution if args.resolution is not None else default_scale(sc)[0],
            "margin": args.margin if args.margin is not None else default_scale(sc)[1],
            "found": planned.found,
            "info": planned.info,
        }
    # strict penalty mode gives inf: written as null, keeping result.json valid JSON
    (out / "result.json").write_text(json.dumps(_finite(result), indent=2, allow_nan=False) + "\n")
    # a hybrid draws its refined waypoints (the polyline is only its start)
    title, paths, labels, gif_title = picture_contents(
        args.algorithm, sc, refs["straight"], W, final, planned if hyb is None else None
    )
    written = [out / "result.json"]
    if not args.no_pictures:
        render.save_png(sc, out / "path.png", paths, labels=labels, title=title)
        render.save_png(sc, out / "top.png", paths, labels=labels, title=title, view="top")
        written += [out / "path.png", out / "top.png"]
    if args.animate:
        anim = render.animate_fleet(sc, W, out / "fleet.gif", fps=args.fps, seconds=args.gif_seconds, title=gif_title)
        written.append(anim.path)
    if args.html:
        from uavplan_env.render.html import save_html

        written.append(save_html(sc, out / "plan.html", paths, labels=labels, title=title))

    if hyb is not None:
        b = hyb["budget"]
        say(
            f"{args.algorithm}: {b.get('planner_seconds', 0.0):.2f} s of planning, {nfev} evaluations of "
            f"refinement ({b['optimizer_seconds']:.2f} s); start {hyb['start']['total_cost']:.1f} -> "
            f"{final.total[0]:.1f}"
            + (f" (race won by the {hyb['race']['starts'][hyb['race']['winner']]} start)" if "race" in hyb else "")
        )
    elif planned is None:
        say(f"{args.algorithm}: {nit} iterations, {nfev} evaluations, {seconds:.2f} s")
    else:
        say(f"{args.algorithm}: {planned.seconds:.2f} s of planning; found {sum(planned.found)}/{sc.n_uav} UAV paths")
    rows = [("straight", ref_res, 0), (shown, final, 0)] if args.algorithm != "straight" else [("straight", final, 0)]
    if hyb is not None and planned is not None:  # a hybrid: the planner's polyline, then the refined path
        rows.insert(1, (f"{hyb['planner']} polyline", planned.cost, 0))
    elif planned is not None:
        rows.append((f"{args.algorithm} waypoint fit", planned.fit_cost, 0))
    say(_table(rows, sc.weights))
    if sc.n_uav > 1:
        per = ", ".join(f"UAV {u + 1}: {final.per_uav_total[0, u]:.1f}" for u in range(sc.n_uav))
        say(f"per UAV: {per}; average {final.per_uav_total[0].mean():.1f}")
    if args.animate:
        say(
            f"fleet.gif: {anim.frames} frames at {anim.fps} fps = {anim.frames / anim.fps:.1f} s for a flight of "
            f"{anim.flight_time:.1f} time units ({anim.time_scale:.3g} per second)"
        )
    say(f"wrote {', '.join(str(p) for p in written)}")
    if not found:
        assert planned is not None
        missing = ", ".join(str(u + 1) for u, f in enumerate(planned.found) if not f)
        print(
            f"uavplan plan: {args.algorithm} found no path for UAV {missing} within {args.time_limit:g} s; the "
            f"straight start-goal segment stands in for it (scored above; result.json: found false); exit status "
            f"{NOT_FOUND}",
            file=sys.stderr,
        )
        return NOT_FOUND
    return 0


def _refine(args, sc, problem, say):
    """A hybrid (plan, fit, encode, refine) or ``--init-from`` (refine the earlier result's waypoints):
    -> (waypoints, nfev, nit, the planner's PlanResult or None, the record for result.json, history)."""
    from baselines.planners import hybrid
    from baselines.progress import progress_bar

    max_evals = args.max_evals if args.max_evals is not None else args.pop_size * args.iterations
    planned = None
    record: dict = {}
    if hybrid.is_hybrid(args.algorithm):
        from baselines import planners

        planner_name, optimizer_name = hybrid.check_hybrid(args.algorithm)
        say(
            f"{args.algorithm}: {planner_name} plans {sc.n_uav} UAV(s) for {args.time_limit:g} s each "
            f"(objective {args.objective}), then {optimizer_name} refines for {max_evals} evaluations"
        )
        planned = planners.plan(
            planner_name,
            sc,
            time_limit=args.time_limit,
            resolution=args.resolution,
            objective=args.objective,
            margin=args.margin,
            seed=args.seed,
        )
        starts = hybrid.hybrid_starts(problem, planned)  # the planner's path, then the straight segment
        record = {"planner": planner_name, "objective": args.objective, "planner_feasible": planned.feasible}
    else:
        optimizer_name = args.algorithm
        starts = hybrid.start_vector(problem, args.start_waypoints)[None]
        record = {"init_from": str(args.init_from)}
    x0 = starts[0]
    start_cost = problem.cost(problem.decode(x0))
    params = hybrid.refine_params(optimizer_name)
    bar = progress_bar(
        max_evals, f"{optimizer_name} refining on {sc.name}", unit="ev", enabled=not (args.no_progress or args.quiet)
    )
    history: list[float] = []

    def callback(opt):
        history.append(float(opt.best_f))
        bar.update(opt.nfev - bar.n)
        bar.set_postfix(best=f"{opt.best_f:.1f}")

    try:
        res = hybrid.refine(
            problem,
            starts,
            optimizer_name,
            hybrid.RefineOptions(
                seed=args.seed, max_evals=max_evals, pop_size=args.pop_size, callback=callback, params=params
            ),
        )
    finally:
        bar.close()
    record.update(
        {
            "optimizer": optimizer_name,
            "params": params,
            "start": {
                "total_cost": float(start_cost.total[0]),
                "feasible": bool(start_cost.feasible[0]),
                "reason": str(start_cost.reason[0]),
            },
            **(
                {
                    "race": {
                        "starts": ["planner", "straight"][: len(starts)],
                        "winner": int(res.winner),
                        "runs": res.race,
                    }
                }
                if "race" in res and len(starts) > 1
                else {}
            ),
            "budget": {
                **({"time_limit": args.time_limit, "planner_seconds": round(planned.seconds, 3)} if planned else {}),
                "pop_size": args.pop_size,
                "max_evals": max_evals,
                "evaluations_used": int(res.nfev),
                "optimizer_seconds": round(float(res.seconds), 3),
            },
        }
    )
    return problem.decode(res.x)[0], int(res.nfev), int(res.nit), planned, record, [float(v) for v in res.history]
