"""``uavplan bench NAME ...``: the benchmark sub-commands, one per entry of :data:`BENCHMARKS`.

Adding a benchmark is one module plus one line in :data:`BENCHMARKS`; the plug-in interface is
documented in the package docstring (:mod:`baselines.bench`). Every benchmark gets the common
options below; heavy imports (ray, matplotlib, uavplan_env) happen inside ``run`` only.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Mapping
from typing import Any

from baselines.bench.backends import BACKENDS, default_workers
from baselines.cliargs import (  # re-exported: benchmark modules use them
    LIMITS,
    bounded_int,
    describe,
    nonnegative_int,
    positive_int,
)

# name -> module implementing the plug-in interface of baselines.bench
BENCHMARKS: dict[str, str] = {
    "functions": "baselines.bench.functions",
    "single": "baselines.bench.single",
    "multi": "baselines.bench.multi",
    "ablation": "baselines.bench.ablation",
    "versus": "baselines.bench.versus",
    "bbob": "baselines.bench.bbob",
    "pareto": "baselines.bench.pareto",
}

__all__ = ["BENCHMARKS", "add_common_arguments", "add_parser", "nonnegative_int", "positive_int"]


def add_common_arguments(p: argparse.ArgumentParser, name: str, helps: Mapping[str, str] | None = None) -> None:
    """The options every benchmark has. A module may change their defaults with ``p.set_defaults``
    and their help texts with a ``COMMON_HELP`` dict (dest -> text), passed here as ``helps``."""
    helps = helps or {}

    def add(group: Any, *flags: str, **kw: Any) -> None:
        dest = kw.get("dest") or flags[0].lstrip("-").replace("-", "_")
        if dest in helps:
            kw["help"] = helps[dest]
        group.add_argument(*flags, **kw)

    g = p.add_argument_group("sweep")
    add(
        g,
        "--runs",
        type=bounded_int("runs"),
        default=30,
        help=f"independent runs per (task, algorithm), at most {LIMITS['runs']} (default 30)",
    )
    add(
        g,
        "--seed",
        type=nonnegative_int,
        default=0,
        help="base seed; each run's seed derives from it and the run's identity (default 0)",
    )
    add(
        g,
        "--iterations",
        type=bounded_int("iterations"),
        default=500,
        help=f"main-loop iterations per run, at most {LIMITS['iterations']} (default 500)",
    )
    add(
        g,
        "--pop-size",
        type=bounded_int("pop_size"),
        default=30,
        help=f"population size, at most {LIMITS['pop_size']} (default 30)",
    )
    add(
        g,
        "--algorithms",
        default=None,
        help="comma list of algorithms (default: the paper's eight; also cmaes, pycma, ngopt)",
    )
    add(
        g,
        "--out",
        default=None,
        help=f"output directory (default out/bench/{name}, with a suffix naming every option that changes the "
        "results from its default, so two different commands never share a default --out)",
    )
    add(
        g,
        "--resume",
        action="store_true",
        help="continue the sweep already in --out (same command); finished runs are kept",
    )
    add(
        g,
        "--quiet",
        "--no-progress",
        dest="quiet",
        action="store_true",
        help="no progress bar or messages (--no-progress: the same, the name other commands use)",
    )
    add(g, "--no-figures", action="store_true", help="write summary.md without the PNG figures")
    e = p.add_argument_group("execution")
    add(e, "--workers", type=positive_int, default=default_workers(), help="parallel workers (default: all cores)")
    add(e, "--backend", choices=BACKENDS, default="process", help="where runs execute (default process)")
    add(
        e,
        "--address",
        default=None,
        help="Ray cluster address host:port / ray://host:port / auto (--backend ray; default: local Ray)",
    )


def add_parser(subparsers: Any) -> None:
    """Register ``uavplan bench`` and its sub-commands."""
    from baselines.bench.runner import run_benchmark, run_report

    bench = subparsers.add_parser(
        "bench", help="benchmark sweeps: functions, single, multi, ablation, ...", description=describe(__doc__)
    )
    sub = bench.add_subparsers(dest="bench_command", required=True, metavar="BENCHMARK")
    for name, module in BENCHMARKS.items():
        mod = importlib.import_module(module)
        p = sub.add_parser(name, help=mod.HELP, description=describe(mod.__doc__, mod.HELP))
        add_common_arguments(p, name, getattr(mod, "COMMON_HELP", None))
        mod.add_arguments(p)
        p.set_defaults(func=run_benchmark, bench_name=name, bench_module=module, bench_parser=p)
    report_help = "re-render summary.md and the figures of an --out from its results.csv"
    r = sub.add_parser(
        "report",
        help=report_help,
        description=f"uavplan bench report: {report_help}; with --pack also pack its runs for committing.",
    )
    r.add_argument("--out", required=True, help="a bench output directory")
    r.add_argument(
        "--pack", action="store_true", help="also pack runs/*.npz into one compressed runs.npz (for committing)"
    )
    r.add_argument(
        "--pack-every",
        type=positive_int,
        default=1,
        help="with --pack keep every k-th curve point (plus the last) to shrink the pack",
    )
    r.add_argument("--no-figures", action="store_true", help="write summary.md without the PNG figures")
    r.set_defaults(func=run_report)
