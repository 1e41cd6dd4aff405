"""What a run optimises, and the one loop that drives an optimizer over it.

* :func:`function_task` - a benchmark function of :mod:`optimizers.functions` (paper ids F1..F10,
  classic ids C1..C23 or names), optionally a shifted copy whose shift derives from ``--seed`` and
  the function's name only (so every algorithm and run of a sweep sees the same instance).
* :func:`scenario_task` - a :class:`uavplan_env.PlanningProblem` on a scenario (built-in name or
  TOML path): one decision vector for the whole fleet.
* :func:`drive` - ask/tell until done, timing the loop; returns a :class:`RunOutcome`.

Tasks are cached per process (``functools.lru_cache``), so a worker builds a scenario's cost
model once, not once per run.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from baselines.bench.spec import BenchError, RunOutcome, RunSpec, stable_hash

__all__ = [
    "function_task",
    "resolve_function",
    "scenario_task",
    "resolve_scenario",
    "drive",
    "make_optimizer",
    "check_algorithms",
    "add_params_argument",
    "parse_params",
]


# --------------------------------------------------------------------------- algorithms
def check_algorithms(names: list[str]) -> None:
    """Fail fast when a registered algorithm's module cannot be imported (yet)."""
    import optimizers

    for name in names:
        try:
            optimizers.get(name)
        except ModuleNotFoundError as exc:
            raise BenchError(f"algorithm {name!r} is registered but cannot be imported ({exc})") from None


def add_params_argument(p: Any) -> None:
    """``--params [ALGO.]KEY=VALUE ...``: algorithm constants for every run of the sweep."""
    p.add_argument(
        "--params",
        nargs="+",
        metavar="[ALGO.]KEY=VALUE",
        default=None,
        help="algorithm constants (each algorithm's default_params), values in YAML, e.g. "
        "cmaes.restarts=4 pso.vmax=3; an unscoped KEY=VALUE applies to every selected algorithm",
    )


def parse_params(items: list[str] | None, algorithms: list[str]) -> dict[str, dict[str, Any]]:
    """``--params`` items -> ``{algorithm: {name: value}}`` (only the algorithms given any).

    Every name must be in that algorithm's ``default_params``, and each algorithm is built once
    with its values on a 2-D unit box, so a bad name or value is one BenchError before any run
    starts (``x0`` depends on the dimension and is checked by the runs).
    """
    import yaml

    import optimizers

    out: dict[str, dict[str, Any]] = {}
    for item in items or []:
        key, eq, raw = item.partition("=")
        scope, dot, name = key.strip().partition(".")
        if not eq or not scope or (dot and not name):
            raise BenchError(f"--params: {item!r} must look like [ALGO.]KEY=VALUE, e.g. cmaes.restarts=4")
        if dot and scope.lower() not in algorithms:
            raise BenchError(
                f"--params {item!r}: {scope!r} is not a selected algorithm; selected: {', '.join(algorithms)}"
            )
        targets, name = ([scope.lower()], name) if dot else (list(algorithms), scope)
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError:
            raise BenchError(f"--params {item!r}: the value {raw!r} is not YAML") from None
        for alg in targets:
            allowed = optimizers.get(alg).default_params
            if name not in allowed:
                raise BenchError(
                    f"--params {item!r}: {alg} has no parameter {name!r}; allowed: "
                    f"{', '.join(sorted(allowed)) or 'none'}"
                )
            out.setdefault(alg, {})[name] = value
    for alg, params in out.items():
        probe = {k: v for k, v in params.items() if k != "x0"}
        try:
            optimizers.create(alg, np.zeros(2), np.ones(2), pop_size=4, max_iter=1, seed=0, **probe)
        except (TypeError, ValueError) as exc:
            raise BenchError(f"--params for {alg}: {exc}") from None
    return out


def make_optimizer(spec: RunSpec, lower: np.ndarray, upper: np.ndarray) -> Any:
    """The spec's optimizer: ``options['algorithm']`` (default ``spec.algorithm``) with ``options['params']``."""
    import optimizers

    o = spec.options
    return optimizers.create(
        o.get("algorithm", spec.algorithm),
        lower,
        upper,
        pop_size=int(o["pop_size"]),
        max_iter=int(o["iterations"]),
        seed=spec.seed,
        max_evals=o.get("max_evals"),
        **dict(o.get("params", {})),
    )


def drive(opt: Any, objective: Callable[[np.ndarray], np.ndarray]) -> RunOutcome:
    """Run ``opt`` to completion on the batched ``objective``; curve = best-so-far per iteration."""
    t0 = time.perf_counter()
    while not opt.done:
        X = opt.ask()
        opt.tell(objective(X))
    seconds = time.perf_counter() - t0
    return RunOutcome(
        best=float(opt.best_f),
        evaluations=int(opt.nfev),
        iterations=int(opt.nit),
        seconds=seconds,
        curve=np.asarray(opt.history, dtype=float),
        x=None if opt.best_x is None else np.asarray(opt.best_x, dtype=float),
    )


# --------------------------------------------------------------------------- functions
def resolve_function(key: str) -> str:
    """Canonical task label of a function key (``F1``, ``C14``, ``sphere``); BenchError if unknown."""
    from optimizers import functions as fx

    try:
        fx.get(key)
    except ValueError as exc:
        raise BenchError(str(exc)) from None
    k = key.strip()
    return k.upper() if k[:1].lower() in "fc" and k[1:].isdigit() else k.lower()


SHIFT_SUFFIX = "-shifted"


@functools.lru_cache(maxsize=64)
def function_task(task: str, shift_seed: int | None = None) -> Any:
    """The :class:`optimizers.functions.BenchmarkFunction` of a task label (``F1`` or ``F1-shifted``).

    A shifted task's shift is drawn from ``SeedSequence([shift_seed, stable_hash('shift', name)])``.
    """
    from optimizers import functions as fx

    name = task[: -len(SHIFT_SUFFIX)] if task.endswith(SHIFT_SUFFIX) else task
    fn = fx.get(name)
    if task.endswith(SHIFT_SUFFIX):
        ss = np.random.SeedSequence([int(shift_seed or 0), stable_hash("shift", name.lower())])
        fn = fx.shifted(fn, np.random.default_rng(ss))
    return fn


# --------------------------------------------------------------------------- scenarios
def resolve_scenario(key: str) -> str:
    """Validate a scenario key (built-in name or TOML path) by loading it; BenchError if it fails."""
    import uavplan_env as ue

    try:
        ue.load_scenario(key)
    except (ValueError, KeyError, FileNotFoundError, OSError) as exc:
        raise BenchError(f"--scenarios: {exc}") from None
    return key.strip()


@functools.lru_cache(maxsize=16)
def scenario_task(key: str, encoding: str | None = None) -> Any:
    """The :class:`uavplan_env.PlanningProblem` of a scenario key in ``encoding`` (cached per process)."""
    import uavplan_env as ue

    return ue.PlanningProblem(ue.load_scenario(key), encoding=encoding or ue.cost.DEFAULT_ENCODING)
