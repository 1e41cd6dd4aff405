"""Shared body of ``uavplan bench single`` and ``uavplan bench multi`` (Tables 3 and 4).

A task is a scenario (built-in name such as ``paper-single``, ``paper-three``, ``dense-threats``,
``crossing-fleet``, or a TOML path). Each run minimises ``PlanningProblem(sc).objective``: ONE
decision vector for the whole fleet (the paper plans the three UAVs jointly), whose total cost is
the sum of the per-UAV costs, in the waypoint encoding ``--encoding`` (``free``: x, y, z per
waypoint; ``corridor``: lateral offset and altitude at fixed stations of each start-goal axis; see
:mod:`uavplan_env.problem`). The best vector is re-evaluated once for its terms and feasibility.

Extra columns: ``n_uav``, ``feasible`` (0/1), ``reason`` (violated categories, "" if feasible),
``per_uav`` (the per-UAV costs, ``;``-separated), ``fleet_average`` (total / n_uav, the paper's
"Average Cost" of Table 4) and the unweighted cost terms ``path``, ``height``, ``curve``,
``threat``, ``collision``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from baselines.bench.runner import Plan, common_fingerprint, make_specs
from baselines.bench.spec import BenchError, RunSpec
from baselines.bench.tasks import (add_params_argument, drive, make_optimizer, parse_params, resolve_scenario,
                                   scenario_task)

from uavplan_env.problem import DEFAULT_ENCODING, ENCODINGS
from uavplan_env.terms import TERMS

TERM_COLUMNS = list(TERMS)
EXTRA_COLUMNS = ["n_uav", "feasible", "reason", "per_uav", "fleet_average"] + TERM_COLUMNS

__all__ = ["EXTRA_COLUMNS", "add_arguments", "parse_scenarios", "plan", "execute", "outcome_extras"]


def add_arguments(p: Any, default: list[str]) -> None:
    p.add_argument("--scenarios", default=None,
                   help=f"comma list of built-in scenario names or TOML paths (default {','.join(default)})")
    p.add_argument("--encoding", choices=ENCODINGS, default=DEFAULT_ENCODING,
                   help=f"waypoint encoding of the decision vector (default {DEFAULT_ENCODING})")
    add_params_argument(p)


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
    from baselines.bench.functions import parse_algorithms

    algs = parse_algorithms(args.algorithms)
    scenarios, paths = parse_scenarios(args.scenarios, default)
    params = parse_params(args.params, algs)
    per_algorithm = {a: {"params": p} for a, p in params.items()}
    specs = []
    for sc in scenarios:
        options = {"pop_size": args.pop_size, "iterations": args.iterations, "scenario": paths.get(sc, sc),
                   "encoding": args.encoding}
        specs += make_specs(module, name, args.seed, [sc], algs, args.runs, options, per_algorithm)
    fingerprint = {**common_fingerprint(args), "scenarios": scenarios, "algorithms": algs, "encoding": args.encoding,
                   **({"params": params} if params else {})}
    return Plan(specs, fingerprint, EXTRA_COLUMNS)


def outcome_extras(problem: Any, x: np.ndarray) -> dict[str, Any]:
    """The extra columns of the best vector ``x`` (dim,)."""
    res = problem.evaluate(np.asarray(x, dtype=float)[None])
    per = np.asarray(res.per_uav_total[0], dtype=float)
    extra: dict[str, Any] = {
        "n_uav": int(per.size), "feasible": bool(res.feasible[0]), "reason": str(res.reason[0]),
        "per_uav": ";".join(repr(float(v)) for v in per), "fleet_average": float(res.total[0]) / per.size,
    }
    for t in TERM_COLUMNS:
        extra[t] = float(res.terms[t][0]) if t in res.terms else ""
    return extra


def execute(spec: RunSpec) -> Any:
    """One run on one scenario (in a worker)."""
    problem = scenario_task(spec.options.get("scenario", spec.task), spec.options.get("encoding", DEFAULT_ENCODING))
    opt = make_optimizer(spec, problem.lower, problem.upper)
    out = drive(opt, problem.objective)
    out.extra = outcome_extras(problem, out.x)
    return out
