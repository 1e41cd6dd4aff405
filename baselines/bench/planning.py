"""Shared body of ``uavplan bench single`` and ``uavplan bench multi`` (Tables 3 and 4).

A task is a scenario (built-in name such as ``paper-single``, ``paper-three``, ``dense-threats``,
``crossing-fleet``, or a TOML path). Each run minimises ``PlanningProblem(sc).objective``: ONE
decision vector for the whole fleet (the paper plans the three UAVs jointly), whose total cost is
the sum of the per-UAV costs, in the waypoint encoding ``--encoding`` (``free``: x, y, z per
waypoint; ``corridor``: lateral offset and altitude at fixed stations of each start-goal axis; see
:mod:`uavplan_env.cost.problem`). The best vector is re-evaluated once for its terms and feasibility.

Extra columns: ``n_uav``, ``feasible`` (0/1), ``reason`` (violated categories, "" if feasible),
``per_uav`` (the per-UAV costs, ``;``-separated), ``fleet_average`` (total / n_uav, the paper's
"Average Cost" of Table 4) and the unweighted cost terms ``path``, ``height``, ``curve``,
``threat``, ``collision``. With ``--fly`` each run's best path is also flown by RotorPy's
quadrotor and the row gains the columns of :mod:`baselines.bench.flight`.

Classical planners (:mod:`baselines.planners`: rrtstar, informed-rrtstar, bitstar, prmstar,
astar) run beside the optimizers when named in ``--algorithms``, with ``--time-limit`` (wall
seconds per UAV), ``--objective``, ``--resolution`` and ``--margin``. A planner's run is scored on
its polyline (``best``, ``feasible``, terms: :meth:`uavplan_env.PathCost.score_polylines`); its
``x`` is the fit of the polyline to the scenario's waypoints in the sweep's encoding, and
``fit_total`` / ``fit_feasible`` are that decision vector's own cost and verdict (what the path
pictures draw). ``evaluations`` is 0 for a planner: its budget is wall time (``seconds``).

Hybrids ``PLANNER+OPTIMIZER`` (:mod:`baselines.planners.hybrid`) plan with the planner settings,
then refine the fit for ``pop_size x iterations`` evaluations: ``evaluations`` are the
optimizer's, ``planner_seconds`` the planner's wall time, ``seconds`` the two together.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.bench.runner import Plan, common_fingerprint, make_specs
from baselines.bench.spec import BenchError, RunSpec
from baselines.bench.tasks import (
    add_params_argument,
    drive,
    make_optimizer,
    parse_params,
    resolve_scenario,
    scenario_task,
)
from baselines.errors import option_name
from uavplan_env.cost.problem import DEFAULT_ENCODING, ENCODINGS
from uavplan_env.terms import TERMS

TERM_COLUMNS = list(TERMS)
EXTRA_COLUMNS = (
    ["n_uav", "feasible", "reason", "per_uav", "fleet_average"]
    + TERM_COLUMNS
    + ["fit_total", "fit_feasible", "planner_seconds"]
)

__all__ = [
    "EXTRA_COLUMNS",
    "PlanningBench",
    "add_arguments",
    "add_planner_arguments",
    "parse_scenarios",
    "plan",
    "execute",
    "outcome_extras",
]


def add_arguments(p: Any, default: list[str]) -> None:
    p.add_argument(
        "--scenarios",
        default=None,
        help=f"comma list of built-in scenario names or TOML paths (default {','.join(default)})",
    )
    p.add_argument(
        "--encoding",
        choices=ENCODINGS,
        default=DEFAULT_ENCODING,
        help=f"waypoint encoding of the decision vector (default {DEFAULT_ENCODING})",
    )
    add_params_argument(p)
    add_planner_arguments(p, "classical planners (baselines.planners, extra ompl)")
    from baselines.bench.flight import add_fly_arguments

    add_fly_arguments(p)


def add_planner_arguments(p: Any, title: str) -> None:
    """The planners' options (``--time-limit --objective --resolution --margin``) in a group ``title``;
    read back by :func:`planner_options`."""
    g = p.add_argument_group(title)
    g.add_argument("--time-limit", type=float, default=1.0, help="planners: wall seconds per UAV (default 1)")
    g.add_argument("--objective", default="length", help="planners: length | cost (default length)")
    g.add_argument(
        "--resolution",
        type=float,
        default=None,
        help="planners: world units of checks and grid (default 1; metric scenarios: the grid cell)",
    )
    g.add_argument(
        "--margin",
        type=float,
        default=None,
        help="planners: obstacle inflation, world units (default 0.5; metric scenarios: half the resolution)",
    )


def split_algorithms(text: str | None) -> tuple[list[str], list[str]]:
    """``--algorithms`` -> (all names in order, the planner names among them); optimizers are checked
    by :func:`baselines.bench.functions.parse_algorithms`, planners by :mod:`baselines.planners`."""
    from baselines import planners
    from baselines.bench.functions import parse_algorithms

    if text is None:
        return parse_algorithms(None), []
    from baselines.planners.hybrid import check_hybrid, is_hybrid

    names = [k.strip().lower() for k in text.split(",") if k.strip()]
    if not names:
        raise BenchError(f"--algorithms is empty (got {text!r}); allowed: a comma list of optimizers and planners")
    planner_names = [n for n in names if planners.is_planner(n) or is_hybrid(n)]
    for n in planner_names:
        if is_hybrid(n):
            try:
                check_hybrid(n)
            except ValueError as exc:
                raise BenchError(f"--algorithms: {str(exc).removeprefix('algorithm: ')}") from None
        elif n not in planners.available():
            raise BenchError(f"--algorithms: planner {n!r} needs {planners.PLANNERS[n]}: pip install 'uavplan[ompl]'")
    others = [n for n in names if n not in planner_names]
    opt = parse_algorithms(",".join(others)) if others else []
    return [n for n in names if n in planner_names or n in opt], planner_names


def planner_options(args: Any, planner_names: list[str], scenarios: list[str]) -> dict[str, Any]:
    """The planner settings of a sweep (checked once, BenchError naming the argument). A
    ``--resolution`` / ``--margin`` left out is the scale every scenario of the sweep shares
    (1 and 0.5 for unitless ones: the numbers earlier sweeps recorded), or None (each scenario's
    own, ``PlannerSettings.for_scenario``) when they differ."""
    import uavplan_env as ue
    from baselines.planners import PlannerSettings
    from baselines.planners.base import default_scale

    scales = {default_scale(ue.load_scenario(s)) for s in scenarios}
    shared = scales.pop() if len(scales) == 1 else (None, None)
    opts = {
        "time_limit": float(args.time_limit),
        "objective": args.objective,
        "resolution": shared[0] if args.resolution is None else float(args.resolution),
        "margin": shared[1] if args.margin is None else float(args.margin),
    }
    try:
        PlannerSettings(**opts, seed=0)
    except ValueError as exc:
        raise BenchError(f"--{option_name(exc)}: {exc}") from None
    if any(n.split("+")[0] == "prmstar" for n in planner_names) and args.objective != "length":
        from baselines.planners.sampling import PRM_OBJECTIVE_ERROR

        raise BenchError(f"--{PRM_OBJECTIVE_ERROR}")
    return opts


def check_astar_grid(scenario: str, resolution: float | None) -> None:
    """BenchError naming ``--resolution`` when astar's grid of ``scenario`` would be too large
    (``None``: the scenario's own resolution, ``default_scale``)."""
    import uavplan_env as ue
    from baselines.planners.base import default_scale
    from baselines.planners.grid import check_grid

    sc = ue.load_scenario(scenario)
    try:
        check_grid(sc.box, default_scale(sc)[0] if resolution is None else resolution)
    except ValueError as exc:
        raise BenchError(f"--resolution ({scenario}): {exc}") from None


def parse_scenarios(text: str | None, default: list[str]) -> tuple[list[str], dict[str, str]]:
    """(task labels, label -> absolute TOML path for file scenarios); BenchError on a bad entry."""
    keys = list(default) if text is None else [k.strip() for k in text.split(",") if k.strip()]
    if not keys:
        raise BenchError("--scenarios is empty")
    labels: list[str] = []
    paths: dict[str, str] = {}
    import uavplan_env as ue

    builtins = ue.list_scenarios()
    for k in keys:
        resolve_scenario(k)
        if k not in builtins:
            paths[k] = str(Path(k).resolve())
        if k not in labels:
            labels.append(k)
    return labels, paths


def plan(args: Any, name: str, module: str, default: list[str]) -> Plan:
    algs, planner_names = split_algorithms(args.algorithms)
    scenarios, paths = parse_scenarios(args.scenarios, default)
    params = parse_params(args.params, [a for a in algs if a not in planner_names])
    per_algorithm: dict[str, dict[str, Any]] = {a: {"params": p} for a, p in params.items()}
    popts = planner_options(args, planner_names, [paths.get(s, s) for s in scenarios]) if planner_names else {}
    for a in planner_names:
        per_algorithm[a] = {"planner": popts, **({"hybrid": True} if "+" in a else {})}
    from baselines.bench.flight import FLY_COLUMNS, fly_options

    fly = fly_options(args)
    specs = []
    for sc in scenarios:
        if "astar" in planner_names:
            check_astar_grid(paths.get(sc, sc), popts["resolution"])
        options = {
            "pop_size": args.pop_size,
            "iterations": args.iterations,
            "scenario": paths.get(sc, sc),
            "encoding": args.encoding,
            **({"fly": fly} if fly else {}),
        }
        specs += make_specs(module, name, args.seed, [sc], algs, args.runs, options, per_algorithm)
    fingerprint = {
        **common_fingerprint(args),
        "scenarios": scenarios,
        "algorithms": algs,
        "encoding": args.encoding,
        **({"params": params} if params else {}),
        **({"planner": popts} if planner_names else {}),
        **({"fly": fly} if fly else {}),  # only with --fly: other sweeps keep their fingerprints
    }
    return Plan(specs, fingerprint, EXTRA_COLUMNS + (FLY_COLUMNS if fly else []))


def outcome_extras(problem: Any, x: np.ndarray) -> dict[str, Any]:
    """The extra columns of the best vector ``x`` (dim,)."""
    res = problem.evaluate(np.asarray(x, dtype=float)[None])
    per = np.asarray(res.per_uav_total[0], dtype=float)
    extra: dict[str, Any] = {
        "n_uav": int(per.size),
        "feasible": bool(res.feasible[0]),
        "reason": str(res.reason[0]),
        "per_uav": ";".join(repr(float(v)) for v in per),
        "fleet_average": float(res.total[0]) / per.size,
    }
    for t in TERM_COLUMNS:
        extra[t] = float(res.terms[t][0]) if t in res.terms else ""
    extra["fit_total"], extra["fit_feasible"], extra["planner_seconds"] = "", "", ""
    return extra


def execute(spec: RunSpec) -> Any:
    """One run on one scenario (in a worker)."""
    problem = scenario_task(spec.options.get("scenario", spec.task), spec.options.get("encoding", DEFAULT_ENCODING))
    if spec.options.get("hybrid"):
        return execute_hybrid(spec, problem)
    if "planner" in spec.options:
        return execute_planner(spec, problem)
    opt = make_optimizer(spec, problem.lower, problem.upper)
    out = drive(opt, problem.objective)
    if out.x is None:
        raise BenchError(f"{spec.algorithm}: the run ended without a best vector")
    out.extra = outcome_extras(problem, out.x)
    if "fly" in spec.options:
        from baselines.bench.flight import fly_extras

        out.extra.update(fly_extras(problem.scenario, spec.options["fly"], waypoints=problem.decode(out.x)[0]))
    return out


def execute_planner(spec: RunSpec, problem: Any) -> Any:
    """One classical planner's run: scored on its polyline; ``x`` its waypoint fit (module docstring)."""
    from baselines import planners
    from baselines.bench.spec import RunOutcome

    o = spec.options["planner"]
    res = planners.plan(spec.algorithm, problem.scenario, seed=int(spec.seed % (2**31 - 1)), **o)
    x = problem.encode(res.waypoints)[0]
    fit = problem.evaluate(x[None])
    c = res.cost
    per = np.asarray(c.per_uav_total[0], dtype=float)
    extra: dict[str, Any] = {
        "n_uav": int(per.size),
        "feasible": bool(c.feasible[0]),
        "reason": str(c.reason[0]),
        "per_uav": ";".join(repr(float(v)) for v in per),
        "fleet_average": float(c.total[0]) / per.size,
        **{t: float(c.terms[t][0]) for t in TERM_COLUMNS},
        "fit_total": float(fit.total[0]),
        "fit_feasible": bool(fit.feasible[0]),
        "planner_seconds": res.seconds,
    }
    if "fly" in spec.options:  # the polyline, as it was scored
        from baselines.bench.flight import fly_extras

        extra.update(fly_extras(problem.scenario, spec.options["fly"], polylines=res.polylines))
    return RunOutcome(
        best=float(c.total[0]),
        evaluations=0,
        iterations=0,
        seconds=res.seconds,
        curve=np.array([float(c.total[0])]),
        x=x,
        extra=extra,
    )


def execute_hybrid(spec: RunSpec, problem: Any) -> Any:
    """One hybrid's run (:mod:`baselines.planners.hybrid`): the planner for ``--time-limit`` s per
    UAV, then the optimizer for the sweep's budget (``pop_size x iterations`` evaluations) from the
    planner's fit. ``evaluations`` are the optimizer's, ``planner_seconds`` the planner's wall time,
    ``seconds`` both; ``fit_total`` / ``fit_feasible`` are the start's."""
    from baselines.bench.spec import RunOutcome
    from baselines.planners.hybrid import RefineOptions, plan_hybrid

    o = spec.options
    budget = int(o["pop_size"]) * int(o["iterations"])
    r = plan_hybrid(
        spec.algorithm,
        problem,
        options=RefineOptions(seed=int(spec.seed % (2**31 - 1)), max_evals=budget, pop_size=int(o["pop_size"])),
        **o["planner"],
    )
    extra = outcome_extras(problem, r.x)
    start = problem.evaluate(r.start[None])
    extra.update(
        {
            "fit_total": float(start.total[0]),
            "fit_feasible": bool(start.feasible[0]),
            "planner_seconds": r.planner_seconds,
        }
    )
    if "fly" in o:  # the refined waypoints, as they were scored
        from baselines.bench.flight import fly_extras

        extra.update(fly_extras(problem.scenario, o["fly"], waypoints=r.waypoints))
    curve = np.asarray(r.refined.history, dtype=float)
    return RunOutcome(
        best=float(r.refined.fun),
        evaluations=r.evaluations,
        iterations=int(r.refined.nit),
        seconds=r.planner_seconds + r.optimizer_seconds,
        curve=curve if curve.size else np.array([float(r.refined.fun)]),
        x=r.x,
        extra=extra,
    )


@dataclass(frozen=True)
class PlanningBench:
    """One planning bench command (``uavplan bench single`` / ``multi``): its name, help line,
    default scenarios and report title; the methods are the module interface the bench CLI and
    runner call (``add_arguments``, ``plan``, ``execute``, ``report``). ``module`` is the dotted
    name of the module that exposes them (the runner re-imports it to execute a run)."""

    name: str
    help: str
    default_scenarios: tuple[str, ...]
    title: str
    module: str

    def add_arguments(self, p: Any) -> None:
        add_arguments(p, list(self.default_scenarios))

    def plan(self, args: Any) -> Plan:
        return plan(args, self.name, self.module, list(self.default_scenarios))

    def execute(self, spec: RunSpec) -> Any:
        return execute(spec)

    def report(self, out: Path, rows: list[dict[str, str]], meta: dict[str, Any]) -> str:
        from baselines.bench.summaries import planning_report

        return planning_report(out, rows, meta, title=self.title)
