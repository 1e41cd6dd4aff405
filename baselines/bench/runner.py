"""The sweep driver shared by every benchmark: plan -> refuse/resume -> execute -> append -> report.

``run_benchmark(args)`` is the ``func`` of every ``uavplan bench NAME`` parser. It asks the
benchmark module for its :class:`Plan` (validating every argument before anything is written),
checks ``--out`` against the command fingerprint, starts the backend (a Ray address is probed
first), reopens or creates the store, runs what is not finished yet with a progress bar, appends
each finished run at once and finally renders ``summary.md`` and the figures.
"""

from __future__ import annotations

import importlib
import json
import signal
import sys
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from baselines.bench.backends import WorkerDiedError, open_backend
from baselines.bench.spec import BenchError, RunSpec, code_version, derive_seed, machine_state
from baselines.bench.store import COMMON_COLUMNS, META, Store, read_results

__all__ = ["Plan", "run_benchmark", "run_report", "parse_names", "make_specs", "common_fingerprint", "render"]


@dataclass
class Plan:
    """A validated sweep: its runs, its fingerprint (JSON-able) and its extra CSV columns."""

    specs: list[RunSpec]
    fingerprint: dict[str, Any]
    extra_columns: list[str] = field(default_factory=list)


def _optional_hint(name: str) -> str:
    """For an optimizer adapter whose library is missing (``pycma``, ``ngopt``): the extra that installs it."""
    from optimizers.registry import OPTIONAL

    if name.lower() not in OPTIONAL:
        return ""
    _, lib, extra = OPTIONAL[name.lower()]
    return f" ({name.lower()} needs the {extra!r} extra: pip install 'uavplan[{extra}]')"


def parse_names(
    text: str | None, allowed: list[str], what: str, default: list[str], canonical: Any = None
) -> list[str]:
    """Split a comma list and validate every entry against ``allowed`` (case-insensitive).

    ``canonical(name) -> str | None`` may map aliases to an allowed name. Duplicates are dropped,
    order is kept. Raises :class:`BenchError` naming the argument and the valid names.
    """
    if text is None:
        return list(default)
    lookup = {a.lower(): a for a in allowed}
    names: list[str] = []
    for raw in (p.strip() for p in str(text).split(",")):
        if not raw:
            continue
        name = lookup.get(raw.lower())
        if name is None and canonical is not None:
            name = canonical(raw)
        if name is None:
            raise BenchError(f"unknown {what} {raw!r}; valid: {', '.join(allowed)}{_optional_hint(raw)}")
        if name not in names:
            names.append(name)
    if not names:
        raise BenchError(f"--{what}s is empty; valid: {', '.join(allowed)}")
    return names


def common_fingerprint(args: Any) -> dict[str, Any]:
    """The common arguments that change results (not --workers/--backend/--out/--resume)."""
    return {"runs": args.runs, "seed": args.seed, "iterations": args.iterations, "pop_size": args.pop_size}


def make_specs(
    module: str,
    benchmark: str,
    seed: int,
    tasks: list[str],
    algorithms: list[str],
    runs: int,
    options: dict[str, Any] | None = None,
    per_algorithm: dict[str, dict[str, Any]] | None = None,
) -> list[RunSpec]:
    """The full grid tasks x algorithms x runs, with derived seeds; task-major order."""
    specs = []
    for task in tasks:
        for alg in algorithms:
            opts = {**(options or {}), **((per_algorithm or {}).get(alg, {}))}
            for r in range(runs):
                specs.append(RunSpec(module, benchmark, task, alg, r, derive_seed(seed, benchmark, task, alg, r), opts))
    return specs


def _error(benchmark: str, exc: Exception) -> int:
    print(f"uavplan bench {benchmark}: error: {exc}", file=sys.stderr)
    return 2


#: Options that say where and how a sweep runs, not what it computes: they never name a default --out.
EXECUTION_OPTIONS = frozenset(
    {
        "out",
        "resume",
        "quiet",
        "no_figures",
        "workers",
        "backend",
        "address",
        "func",
        "command",
        "bench_command",
        "bench_name",
        "bench_module",
        "bench_parser",
    }
)


def default_out(args: Any) -> str:
    """``out/bench/NAME`` for a command with every result-changing option at its default; otherwise
    ``out/bench/NAME-KEY=VALUE-...`` naming each changed option (a hash of them if that name would be
    long), so the same command finds its directory again and two different commands never share one."""
    import re

    from baselines.bench.spec import stable_hash

    parser = args.bench_parser
    changed = sorted((k, v) for k, v in vars(args).items() if k not in EXECUTION_OPTIONS and v != parser.get_default(k))
    base = f"out/bench/{args.bench_name}"
    if not changed:
        return base
    words = [k.replace("_", "-") if v is True else f"{k.replace('_', '-')}={v}" for k, v in changed]
    suffix = re.sub(r"[^A-Za-z0-9_.,=+-]+", "_", "-".join(words))
    if len(suffix) > 80:
        suffix = f"{suffix[:60]}-{stable_hash(*words) & 0xFFFFFFFF:08x}"
    return f"{base}-{suffix}"


def scenario_frames(specs: list[RunSpec]) -> dict[str, dict[str, Any]]:
    """task -> ``{"units": ..., "georef": ...}`` of every run's scenario (``options["scenario"]``)."""
    import uavplan_env as ue
    from uavplan_env.scenario import scenario_frame

    frames: dict[str, dict[str, Any]] = {}
    for s in specs:
        where = s.options.get("scenario")
        if isinstance(where, str) and s.task not in frames:
            frames[s.task] = scenario_frame(ue.load_scenario(where))
    return frames


def run_benchmark(args: Any) -> int:
    """Execute ``uavplan bench NAME`` (see the module docstring); returns the exit status."""
    name = args.bench_name
    if args.out is None:
        args.out = default_out(args)
    mod = importlib.import_module(args.bench_module)
    try:
        plan = mod.plan(args)
        fingerprint = json.loads(json.dumps({"benchmark": name, **plan.fingerprint}))
        meta = {
            "benchmark": name,
            "module": args.bench_module,
            "fingerprint": fingerprint,
            "argv": list(sys.argv),
            "code": code_version(),
            "machine": machine_state(),
        }
        frames = scenario_frames(plan.specs)
        if frames:  # the units (and georeference) of each scenario the sweep plans on
            meta["scenarios"] = frames
        out = Path(args.out)
        Store.check(out, meta, args.resume)  # before the lock creates --out: a refused --out stays untouched
        columns = COMMON_COLUMNS + [c for c in plan.extra_columns if c not in COMMON_COLUMNS]
        with open_backend(args.backend, args.workers, args.address) as backend:  # a bad address: nothing written
            with Store.lock(out):  # one process per --out, for the whole run and its report
                Store.check(out, meta, args.resume)  # again: another run may have written before we held the lock
                with Store.open(out, meta, columns, args.resume) as store:
                    pending = [s for s in plan.specs if s.key not in store.finished]
                    status = _sweep(name, backend, store, plan.specs, pending, quiet=args.quiet)
                if status:
                    return status
                render(out, figures=not getattr(args, "no_figures", False))
    except BenchError as exc:
        return _error(name, exc)
    if not args.quiet:
        print(f"{len(plan.specs)} runs in {out / 'results.csv'}; summary in {out / 'summary.md'}", file=sys.stderr)
    return 0


def _sweep(name: str, backend: Any, store: Store, specs: list[RunSpec], pending: list[RunSpec], quiet: bool) -> int:
    from baselines.progress import progress_bar

    total, done0 = len(specs), len(specs) - len(pending)
    # live on a terminal, a few plain lines in a pipe or a log, nothing with --quiet
    bar = progress_bar(total, f"bench {name}", unit="run", enabled=not quiet, initial=done0)
    t0 = time.perf_counter()
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main else None
    try:
        for spec, outcome in backend.map(pending):
            store.append(spec, outcome)
            bar.update(1)
    except KeyboardInterrupt:
        bar.close()
        backend.abort()
        print(
            f"\ninterrupted: {len(store.finished)} of {total} runs saved in {store.out}; "
            f"rerun the same command with --resume to finish",
            file=sys.stderr,
        )
        return 130
    except BenchError:
        raise
    except (BrokenProcessPool, WorkerDiedError) as exc:  # a worker was killed (SIGKILL, out of memory): not a run's bug
        bar.close()
        backend.abort()
        where = f" ({exc})" if isinstance(exc, WorkerDiedError) else ""
        print(
            f"uavplan bench {name}: a worker process died{where} (killed by a signal, or out of memory); "
            f"{len(store.finished)} of {total} runs saved in {store.out}; rerun the same command with --resume to finish",
            file=sys.stderr,
        )
        return 1
    except Exception as exc:
        bar.close()
        print(
            f"uavplan bench {name}: a run failed ({type(exc).__name__}: {exc}); {len(store.finished)} of "
            f"{total} runs saved in {store.out}; rerun with --resume after fixing it",
            file=sys.stderr,
        )
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    bar.close()
    if not quiet and pending:
        print(
            f"{len(pending)} runs in {time.perf_counter() - t0:.1f} s on {backend.workers} worker(s)", file=sys.stderr
        )
    return 0


def _terminate(signum: int, frame: Any) -> None:
    """SIGTERM during a sweep: stop like Ctrl-C (finished runs are already on disk)."""
    raise KeyboardInterrupt


def render(out: str | Path, figures: bool = True) -> Path:
    """Re-render ``OUT/summary.md`` (and, with ``figures``, the PNGs) from ``OUT/results.csv`` and the
    run files. The report sees ``meta["figures"]``."""
    out = Path(out)
    try:
        meta = json.loads((out / META).read_text())
    except (OSError, ValueError):
        raise BenchError(f"{out / META} is missing or unreadable: not a bench output directory") from None
    mod = importlib.import_module(meta["module"])
    rows = read_results(out)
    text = mod.report(out, rows, {**meta, "figures": figures})
    path = out / "summary.md"
    path.write_text(text)
    return path


def run_report(args: Any) -> int:
    """``uavplan bench report --out DIR [--pack]``."""
    try:
        if not Path(args.out).is_dir():
            raise BenchError(f"--out {args.out} is not a bench output directory")
        with Store.lock(args.out):  # not while a sweep is writing into it
            if args.pack:
                from baselines.bench.report import pack_runs

                pack_runs(Path(args.out), every=args.pack_every)
            path = render(args.out, figures=not args.no_figures)
    except BenchError as exc:
        return _error("report", exc)
    print(f"wrote {path}", file=sys.stderr)
    return 0
