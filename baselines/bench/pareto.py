"""``uavplan bench pareto``: Pareto fronts of path plans, MOEAs beside weighted-sum sweeps (extra ``moo``).

A task is a scenario; each run solves :class:`uavplan_env.PlanningProblem` with ``--objectives``
(a set name or a comma list, :mod:`uavplan_env.cost.objectives`) as a constrained multi-objective
problem (violations are ``G <= 0`` constraints) at ``--budget`` objective evaluations, with one of
the agents of :mod:`baselines.moo`: pymoo's ``nsga2``, ``nsga3``, ``moead``, ``smsemoa``,
``agemoea``, or ``<optimizer>-ws`` (a weighted-sum sweep over ``--partitions``' weight grid,
the budget split between the weights). Each run's seed is the suite's rule
(:func:`baselines.bench.spec.derive_seed`).

Per run: ``runs/<key>.npz`` holds the run's non-dominated feasible set (``F`` (n, k) in the
``objectives`` order, ``X`` (n, dim), ``G`` (n, m)), ``curve`` (the hypervolume after each
generation or weight) and, for a sweep, ``ws_weights``, ``ws_best``, ``ws_feasible``. Columns:
``best`` = ``hv`` the hypervolume of the front's points inside the scenario's reference box (the
front divided by the reference point, against (1, ..., 1): the dominated fraction of
``[0, r]``, :mod:`baselines.moo.indicators`; higher is better), ``n_front``, ``outside`` (front
points beyond the reference point, not counted), ``objectives``, ``reference`` (the reference
point, ``;``-separated).

The summary (per task): hypervolume mean / std / median / min / max with the Wilcoxon rank-sum
p-value and verdict of every algorithm against the first; IGD+ against the union front of every
run of the task (``union-<task>.npz``); attainment pictures (the 50 % attainment surface of each
algorithm's runs and the union front, 2-D projections of length against each other objective,
``attainment-<task>.png``); and for the weighted-sum sweeps, how their ranking moves across the
weight grid (per weight: each optimizer's mean best weighted sum, and its rank).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from baselines.bench.runner import Plan, common_fingerprint, make_specs
from baselines.bench.spec import BenchError, RunOutcome, RunSpec

NAME = "pareto"
HELP = "Pareto fronts: pymoo's MOEAs and weighted-sum sweeps, hypervolume, IGD+, attainment (extra moo)"
EXTRA_COLUMNS = ["hv", "n_front", "outside", "objectives", "reference"]
DEFAULT_SCENARIOS = ["paper-single"]
COMMON_HELP = {
    "algorithms": "comma list of nsga2, nsga3, moead, smsemoa, agemoea and OPT-ws (sdscho-ws, pso-ws, cmaes-ws, ...); "
    "default nsga2,moead,sdscho-ws",
    "pop_size": "population size of every algorithm (MOEA/D and NSGA-III: the Das-Dennis directions that fit; "
    "default 40)",
    "iterations": "not used: --budget sets the run's length",
}

__all__ = ["NAME", "HELP", "EXTRA_COLUMNS", "add_arguments", "plan", "execute", "report"]


def add_arguments(p: Any) -> None:
    from uavplan_env.cost.objectives import OBJECTIVE_SETS, OBJECTIVES
    from uavplan_env.cost.problem import DEFAULT_ENCODING, ENCODINGS

    p.add_argument(
        "--scenarios", default=None, help=f"comma list of built-in names or TOML paths (default {DEFAULT_SCENARIOS[0]})"
    )
    from baselines.bench.cli import bounded_int

    p.add_argument(
        "--budget",
        type=bounded_int("budget"),
        default=6000,
        help="objective evaluations per run, every algorithm (default 6000)",
    )
    p.add_argument(
        "--objectives",
        default="default",
        help=f"a set ({', '.join(OBJECTIVE_SETS)}) or a comma list of {', '.join(OBJECTIVES)} (default: default)",
    )
    p.add_argument(
        "--partitions",
        type=int,
        default=2,
        help="weighted-sum sweeps: Das-Dennis partitions of the weight grid (default 2: 10 weights for 4 objectives)",
    )
    p.add_argument(
        "--band",
        type=float,
        default=None,
        help="exposure band, world units (default: 10 %% of each scenario's map span, 10 on the 100 x 100 built-ins)",
    )
    p.add_argument(
        "--encoding",
        choices=ENCODINGS,
        default=DEFAULT_ENCODING,
        help=f"waypoint encoding of the decision vector (default {DEFAULT_ENCODING})",
    )
    p.set_defaults(pop_size=40, runs=5)


def plan(args: Any) -> Plan:
    from baselines.bench.planning import parse_scenarios
    from baselines.extras import require

    require("uavplan bench pareto", "pymoo", "moocore")
    from baselines.moo import parse_mo_algorithms
    from uavplan_env.cost.objectives import resolve_objectives
    from uavplan_env.errors import ArgumentError

    algs = parse_mo_algorithms(args.algorithms)
    scenarios, paths = parse_scenarios(args.scenarios, DEFAULT_SCENARIOS)
    if args.partitions < 1:
        raise BenchError(f"--partitions must be >= 1, got {args.partitions}")
    if args.band is not None and not (np.isfinite(args.band) and args.band > 0):
        raise BenchError(f"--band must be a finite number > 0, got {args.band}")
    import uavplan_env as ue

    objectives: dict[str, list[str]] = {}
    for sc in scenarios:
        try:
            objectives[sc] = list(resolve_objectives(args.objectives, ue.load_scenario(paths.get(sc, sc)).n_uav))
        except ArgumentError as exc:
            raise BenchError(f"--objectives: {exc}") from None
    if any(a.endswith("-ws") for a in algs):
        from math import comb

        k = max(len(v) for v in objectives.values())
        n = comb(args.partitions + k - 1, k - 1)
        if args.budget < n * 2:
            raise BenchError(f"--budget {args.budget} is too small for {n} weights (--partitions {args.partitions})")
    specs = []
    for sc in scenarios:
        options = {
            "pop_size": args.pop_size,
            "budget": args.budget,
            "scenario": paths.get(sc, sc),
            "encoding": args.encoding,
            "objectives": objectives[sc],
            "band": None if args.band is None else float(args.band),
            "partitions": args.partitions,
        }
        specs += make_specs(__name__, NAME, args.seed, [sc], algs, args.runs, options)
    fingerprint = {
        **{k: v for k, v in common_fingerprint(args).items() if k != "iterations"},
        "scenarios": scenarios,
        "algorithms": algs,
        "budget": args.budget,
        "objectives": args.objectives,
        "partitions": args.partitions,
        "band": None if args.band is None else float(args.band),
        "encoding": args.encoding,
    }
    return Plan(specs, fingerprint, EXTRA_COLUMNS)


def _problem(options: dict[str, Any]) -> Any:
    import uavplan_env as ue

    return ue.PlanningProblem(
        ue.load_scenario(options["scenario"]),
        encoding=options["encoding"],
        objectives=tuple(options["objectives"]),
        band=options["band"],
    )


def execute(spec: RunSpec) -> RunOutcome:
    """One run (in a worker): the agent, its front, the front's hypervolume."""
    from baselines.moo import solve
    from baselines.moo.indicators import hypervolume, in_box

    o = spec.options
    problem = _problem(o)
    t0 = time.perf_counter()
    extra_opts = {"partitions": int(o["partitions"])} if spec.algorithm.endswith("-ws") else {}
    res = solve(spec.algorithm, problem, int(o["budget"]), int(o["pop_size"]), spec.seed, **extra_opts)
    seconds = time.perf_counter() - t0
    ref = problem.reference_point
    inside = in_box(res.F, ref) if len(res.F) else np.zeros(0, dtype=bool)
    hv = hypervolume(res.F[inside], ref) if inside.any() else 0.0
    return RunOutcome(
        best=hv,
        evaluations=res.nfev,
        iterations=len(res.curve),
        seconds=seconds,
        curve=np.asarray(res.curve, dtype=float),
        extra={
            "hv": hv,
            "n_front": int(len(res.F)),
            "outside": int((~inside).sum()),
            "objectives": ",".join(problem.objective_names),
            "reference": ";".join(repr(float(v)) for v in ref),
        },
        arrays={
            "F": res.F.reshape(len(res.F), len(problem.objective_names)),
            "X": res.X.reshape(len(res.X), problem.dim),
            "G": res.G.reshape(len(res.G), len(problem.constraint_names)),
            **res.arrays,
        },
    )


def report(out: Path, rows: list[dict[str, str]], meta: dict[str, Any]) -> str:
    from baselines.bench.pareto_report import pareto_report

    return pareto_report(out, rows, meta)
