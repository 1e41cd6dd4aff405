"""``uavplan bench bbob``: any registered algorithm on the BBOB suite (f1-f24) through IOHprofiler's ``ioh``.

The field's own benchmark: the 24 noiseless BBOB functions of ``ioh`` 0.3.22
(``ioh.get_problem(fid, instance, dim, ioh.ProblemClass.BBOB)``, the same functions and instances
as COCO's ``bbob`` suite), on their box ``[-5, 5]^d``, one task per (function, instance,
dimension), ``f01-i1-d5``. Each run gets exactly ``--budget-multiplier x dim`` evaluations
(``max_evals`` without ``max_iter``: every algorithm runs its schedule over the horizon that
budget allows and CMA-ES restarts IPOP until it is spent, :mod:`optimizers.base`).

Archives (under ``--out``), written while the run evaluates:

* ``ioh/<algorithm>/<task>-r<run>/``: the IOHprofiler format (``IOHprofiler_f*.json`` and
  ``data_f*/IOHprofiler_f*_DIM*.dat``, ``ioh.logger.Analyzer``), which IOHanalyzer loads (zip
  the ``ioh`` folder or one algorithm's folder);
* ``coco/<algorithm>/<task>-r<run>/``: COCO's ``bbob`` observer format (``.info``, ``.dat``,
  ``.tdat``...) for ``cocopp`` when ``cocoex`` is installed (``--no-coco`` skips it). The
  candidates are evaluated by cocoex too (one call per point: its C API takes one point);
  column ``coco_diff`` is the largest ``|cocoex - ioh| / max(|f - f_opt|, 1)`` of the run (rounding;
  on the step function f7 a point can fall on the other side of a step).

Measures (``summary.md``), with the 51 targets ``10^2 .. 10^-8`` log-spaced (precision
``f - f_opt``), on (function, instance, target) triples:

* the fraction of triples solved within the budget, and its ECDF against evaluations / dim
  (figure ``ecdf_d<dim>.png``, one line per algorithm);
* AOCC: the area under that ECDF with the evaluations on a linear axis, normalised to 1
  (``mean over triples of (budget - hit + 1) / budget``, 0 for a triple not hit): the mean
  fraction of targets reached over the run;
* ERT to a target (expected running time, Hansen et al.): evaluations summed over the runs (the
  hitting time when hit, the budget when not) divided by the number of hits; inf without hits;
* all of it per BBOB function group (separable f1-5, low/moderate conditioning f6-9, high
  conditioning f10-14, multimodal with adequate global structure f15-19, weak structure f20-24).

Extra CSV columns: ``function`` (id), ``instance``, ``dim``, ``budget``, ``f_opt``, ``error``
(best - f_opt) and ``hits`` (for each of the 51 targets the evaluation at which it was first
reached, 0 when never; space-separated). ``--runs`` (default 1) repeats each (function,
instance) with independent seeds, as BBOB's instances already do.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from baselines.bench.runner import Plan, common_fingerprint, make_specs, parse_names
from baselines.bench.spec import BenchError, RunOutcome, RunSpec
from baselines.cliargs import bounded_int

NAME = "bbob"
HELP = "BBOB f1-f24 through ioh (IOHprofiler and COCO archives, ECDF, AOCC, ERT)"
EXTRA_COLUMNS = ["function", "instance", "dim", "budget", "f_opt", "error", "hits", "coco_diff"]
TARGETS = 10.0 ** np.linspace(2, -8, 51)  # precision targets f - f_opt, 1e2 .. 1e-8
BOX = (-5.0, 5.0)
GROUPS: dict[str, range] = {
    "separable (f1-5)": range(1, 6),
    "low/moderate conditioning (f6-9)": range(6, 10),
    "high conditioning, unimodal (f10-14)": range(10, 15),
    "multimodal, adequate structure (f15-19)": range(15, 20),
    "multimodal, weak structure (f20-24)": range(20, 25),
}

__all__ = [
    "EXTRA_COLUMNS",
    "GROUPS",
    "HELP",
    "NAME",
    "TARGETS",
    "add_arguments",
    "aocc",
    "ecdf",
    "ert",
    "execute",
    "first_hits",
    "hits_of",
    "overview_block",
    "parse_range",
    "parse_task",
    "plan",
    "report",
    "task_label",
]


#: Help texts of common options (dest -> text) whose defaults differ here (the bench CLI applies them).
COMMON_HELP = {
    "runs": "runs per (function, instance, dimension) (default 1: the instances are the repetitions)",
    "iterations": "main-loop iterations (default: none, the budget multiplier x dim alone ends a run)",
    "pop_size": "population size (default: each algorithm's own, 30; CMA-ES 4 + floor(3 ln dim))",
    "algorithms": "comma list of algorithms (default sdscho,pso,cmaes; any of optimizers.available())",
}


def add_arguments(p: Any) -> None:
    p.add_argument("--functions", default="1-24", help="BBOB function ids, ranges and commas (default 1-24)")
    p.add_argument("--dims", default="5,10", help="dimensions, e.g. 2,3,5,10,20,40 (default 5,10)")
    p.add_argument("--instances", default="1-3", help="BBOB instance ids (default 1-3)")
    p.add_argument(
        "--budget-multiplier",
        type=bounded_int("budget_multiplier"),
        default=2000,
        help="evaluations per run = this x dim (default 2000)",
    )
    p.add_argument("--no-coco", action="store_true", help="do not write the COCO archive (cocoex)")
    p.add_argument("--no-archive", action="store_true", help="write neither archive (results.csv and summary only)")
    # one run per (function, instance): the instances are BBOB's repetitions; --pop-size None: each
    # algorithm's own default population (30; CMA-ES 4 + floor(3 ln d)); --iterations None: the budget rules
    p.set_defaults(runs=1, pop_size=None, iterations=None, algorithms=None)


#: the dimensions of cocoex's ``bbob`` suite (the COCO archive); ioh's BBOB takes any in 2..100
COCO_DIMS = (2, 3, 5, 10, 20, 40)


def parse_range(text: str, what: str, lo: int, hi: int) -> list[int]:
    """``"1-5,7,10-12"`` -> ``[1, 2, 3, 4, 5, 7, 10, 11, 12]`` within ``[lo, hi]`` (BenchError naming ``what``)."""
    out: list[int] = []
    for part in (p.strip() for p in str(text).split(",")):
        if not part:
            continue
        try:
            a, _, b = part.partition("-")
            first, last = int(a), int(b) if b else int(a)
        except ValueError:
            raise BenchError(f"--{what}: {part!r} is not an integer or a range a-b") from None
        if not (lo <= first <= last <= hi):
            raise BenchError(f"--{what}: {part!r} must lie within {lo}..{hi} (and a <= b)")
        out += [v for v in range(first, last + 1) if v not in out]
    if not out:
        raise BenchError(f"--{what} is empty")
    return out


def task_label(fid: int, instance: int, dim: int) -> str:
    return f"f{fid:02d}-i{instance}-d{dim}"


def parse_task(task: str) -> tuple[int, int, int]:
    f, i, d = task.split("-")
    return int(f[1:]), int(i[1:]), int(d[1:])


def plan(args: Any) -> Plan:
    import optimizers

    algs = parse_names(args.algorithms, optimizers.available(), "algorithm", ["sdscho", "pso", "cmaes"])
    funcs = parse_range(args.functions, "functions", 1, 24)
    dims = parse_range(args.dims, "dims", 2, 100)  # pycma needs dim >= 2; ioh's BBOB has no upper limit
    insts = parse_range(args.instances, "instances", 1, 1000)
    try:
        import ioh  # noqa: F401
    except ImportError:
        raise BenchError("bench bbob needs the optional library 'ioh': pip install 'uavplan[bbob]'") from None
    coco = not (args.no_coco or args.no_archive) and _have_cocoex()
    odd = [d for d in dims if d not in COCO_DIMS]
    if coco and odd:  # cocoex's bbob suite has these dimensions only (checked before anything is written)
        raise BenchError(
            f"--dims: {', '.join(map(str, odd))} not in the COCO archive's bbob suite; allowed with the archive: "
            f"{', '.join(map(str, COCO_DIMS))}; pass --no-coco to run other dimensions in 2..100 with ioh alone"
        )
    tasks = [task_label(f, i, d) for d in dims for f in funcs for i in insts]
    options = {
        "pop_size": args.pop_size,
        "iterations": args.iterations,
        "multiplier": args.budget_multiplier,
        "out": str(Path(args.out).resolve()),
        "archive": not args.no_archive,
        "coco": coco,
    }
    specs = make_specs(__name__, NAME, args.seed, tasks, algs, args.runs, options)
    fingerprint = {
        **common_fingerprint(args),
        "algorithms": algs,
        "functions": funcs,
        "dims": dims,
        "instances": insts,
        "budget_multiplier": args.budget_multiplier,
    }
    return Plan(specs, fingerprint, EXTRA_COLUMNS)


def _have_cocoex() -> bool:
    import importlib.util

    return importlib.util.find_spec("cocoex") is not None


def first_hits(best_so_far: np.ndarray, targets: np.ndarray = TARGETS) -> np.ndarray:
    """For each target the 1-based evaluation at which ``best_so_far <= target`` first holds (0: never).

    ``best_so_far`` (n,) is the running minimum of the precision ``f - f_opt`` per evaluation.
    """
    hit = best_so_far[None, :] <= targets[:, None]  # (targets, n)
    first = hit.argmax(axis=1) + 1
    return np.where(hit.any(axis=1), first, 0)


class _Tracker:
    """The objective seen by the optimizer: ioh (logged), cocoex (logged, checked), and the hitting times."""

    def __init__(self, problem: Any, coco_problem: Any | None) -> None:
        self.problem, self.coco = problem, coco_problem
        self.f_opt = float(problem.optimum.y)
        self.best = np.inf
        self.n = 0
        self.hits = np.zeros(TARGETS.size, dtype=np.int64)
        self.coco_diff = 0.0  # max |cocoex - ioh| / max(|f - f_opt|, 1) over the run's evaluations

    def __call__(self, X: np.ndarray) -> np.ndarray:
        y = np.asarray(self.problem(X), dtype=float)
        if self.coco is not None:
            yc = np.fromiter((self.coco(x) for x in X), dtype=float, count=len(X))
            # the same functions up to rounding (a step function, f7, can round a point to the other step)
            rel = np.abs(yc - y) / np.maximum(np.abs(y - self.f_opt), 1.0)
            self.coco_diff = max(self.coco_diff, float(rel.max(initial=0.0)))
        run = np.minimum.accumulate(np.concatenate(([self.best], y - self.f_opt)))[1:]
        open_ = self.hits == 0
        if open_.any():
            h = first_hits(run, TARGETS[open_])
            self.hits[open_] = np.where(h > 0, h + self.n, 0)
        self.best = float(run[-1])
        self.n += len(X)
        return y


def execute(spec: RunSpec) -> RunOutcome:
    """One run on one BBOB problem (in a worker): archives written as it evaluates."""
    import ioh

    import optimizers

    fid, inst, dim = parse_task(spec.task)
    o = spec.options
    budget = int(o["multiplier"]) * dim
    problem = ioh.get_problem(fid, inst, dim, ioh.ProblemClass.BBOB)
    out = Path(o["out"])
    name = f"{spec.task}-r{spec.run}"
    logger = coco_problem = observer = suite = None
    if o.get("archive", True):
        folder = out / "ioh" / spec.algorithm / name
        shutil.rmtree(folder, ignore_errors=True)  # a resumed run starts its archive afresh
        logger = ioh.logger.Analyzer(
            root=str(folder.parent),
            folder_name=name,
            algorithm_name=spec.algorithm,
            algorithm_info=f"uavplan bench bbob, seed {spec.seed}",
            store_positions=False,
        )
        problem.attach_logger(logger)
    if o.get("coco"):
        suite, coco_problem, observer, coco_tmp = _coco_problem(spec, fid, inst, dim)
    track = _Tracker(problem, coco_problem)
    opt = optimizers.create(
        spec.algorithm,
        *BOX,
        dim=dim,
        pop_size=o.get("pop_size"),
        max_iter=None if o.get("iterations") is None else int(o["iterations"]),
        seed=spec.seed,
        max_evals=budget,
    )
    from baselines.bench.tasks import drive

    res = drive(opt, track)
    problem.reset()
    if logger is not None:
        logger.close()
    if coco_problem is not None and suite is not None:  # the suite outlives its problem (the .info names it)
        coco_problem.free()
        del observer  # (cocoex 2.8.2's Observer.free() raises AttributeError; deleting it finalises it)
        suite.free()
        dest = out / "coco" / spec.algorithm / name
        shutil.rmtree(dest, ignore_errors=True)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(coco_tmp), str(dest))
        with contextlib.suppress(OSError):
            coco_tmp.parent.rmdir()  # ./exdata, when no other run is writing there
    res.extra = {
        "function": fid,
        "instance": inst,
        "dim": dim,
        "budget": budget,
        "f_opt": track.f_opt,
        "error": res.best - track.f_opt,
        "hits": " ".join(str(int(h)) for h in track.hits),
        "coco_diff": track.coco_diff if coco_problem is not None else "",
    }
    return res


def _coco_problem(spec: RunSpec, fid: int, inst: int, dim: int) -> tuple[Any, Any, Any, Path]:
    """cocoex's suite, problem and observer; cocoex writes under ``./exdata/<folder>``, moved afterwards.
    The suite must stay alive while the problem is (freed first, it would leave the .info file's
    suite name dangling)."""
    import cocoex

    cocoex.log_level("error")
    tmp = f"uavplan-bbob-{os.getpid()}-{spec.key}"
    suite = cocoex.Suite("bbob", "", f"dimensions:{dim} instance_indices:{inst} function_indices:{fid}")
    observer = cocoex.Observer("bbob", f"result_folder: {tmp} algorithm_name: {spec.algorithm}")
    problem = next(iter(suite))
    problem.observe_with(observer)
    return suite, problem, observer, Path("exdata") / tmp


# --------------------------------------------------------------------------- measures
def hits_of(rows: list[dict[str, str]]) -> np.ndarray:
    """``(runs, 51)`` first-hit evaluations of ``rows`` (0 = not reached)."""
    return np.array([[int(v) for v in r["hits"].split()] for r in rows], dtype=np.int64).reshape(len(rows), -1)


def ecdf(hits: np.ndarray, evals: np.ndarray) -> np.ndarray:
    """Fraction of (run, target) pairs reached within each of ``evals`` evaluations."""
    h = hits.reshape(-1)
    reached = np.sort(h[h > 0])
    return np.searchsorted(reached, evals, side="right") / max(h.size, 1)


def aocc(hits: np.ndarray, budgets: np.ndarray) -> float:
    """Area under the ECDF over evaluations 1..budget (linear axis, normalised): mean of
    ``(budget - hit + 1) / budget`` over (run, target) pairs, 0 for a target not reached."""
    b = np.asarray(budgets, dtype=float).reshape(-1, 1)
    area = np.where(hits > 0, (b - hits + 1) / b, 0.0)
    return float(area.mean()) if area.size else float("nan")


def ert(hits: np.ndarray, budgets: np.ndarray) -> np.ndarray:
    """Expected running time to each target: (sum of hitting times or budgets) / number of hits (inf if none)."""
    b = np.asarray(budgets, dtype=float).reshape(-1, 1)
    spent = np.where(hits > 0, hits, b).sum(axis=0)
    n = (hits > 0).sum(axis=0)
    with np.errstate(divide="ignore"):
        return np.where(n > 0, spent / np.maximum(n, 1), np.inf)


def report(out: Path, rows: list[dict[str, str]], meta: dict[str, Any]) -> str:
    from baselines.bench.report import fmt, group, md_table, ordered
    from baselines.bench.summaries import header

    fp = meta["fingerprint"]
    algs = ordered((r["algorithm"] for r in rows), list(fp.get("algorithms", [])))
    dims = sorted({int(r["dim"]) for r in rows})
    by = group(rows, "algorithm", "dim")
    text = [header("bench bbob", meta, rows)]
    text.append(
        f"Targets: 51 precisions f - f_opt log-spaced 1e2..1e-8; budget {fp.get('budget_multiplier')} x dim "
        "evaluations per run. *solved*: fraction of (function, instance, target) triples reached; "
        "*AOCC*: area under the ECDF over evaluations (linear, normalised); *ERT*: expected running time "
        "/ dim to the target (inf: never reached). Archives: `ioh/` (IOHanalyzer), `coco/` (cocopp).\n"
    )
    diffs = [float(r["coco_diff"]) for r in rows if r.get("coco_diff")]
    if diffs:
        text.append(
            f"\nioh and cocoex values: largest relative difference {fmt(max(diffs), 3)} over {len(diffs)} runs "
            f"({sum(d > 1e-9 for d in diffs)} runs above 1e-9).\n"
        )
    for d in dims:
        text.append(f"\n## d = {d}\n")
        body = []
        for a in algs:
            rs = by.get((a, str(d)), [])
            if not rs:
                continue
            h, b = hits_of(rs), np.array([int(r["budget"]) for r in rs])
            e = ert(h, b)
            secs = np.mean([float(r["seconds"]) for r in rs])
            body.append(
                [
                    f"`{a}`",
                    len(rs),
                    fmt((h > 0).mean(), 3),
                    fmt(aocc(h, b), 3),
                    fmt(e[20] / d, 3),
                    fmt(e[30] / d, 3),
                    fmt(e[50] / d, 3),
                    fmt(secs, 3),
                ]
            )
        text.append(
            md_table(["algorithm", "runs", "solved", "AOCC", "ERT/d 1e-2", "ERT/d 1e-4", "ERT/d 1e-8", "s/run"], body)
        )
        text.append("\nSolved fraction per function group:\n\n")
        gbody = []
        for gname, fids in GROUPS.items():
            cells = []
            for a in algs:
                rs = [r for r in by.get((a, str(d)), []) if int(r["function"]) in fids]
                cells.append(fmt((hits_of(rs) > 0).mean(), 3) if rs else "")
            if any(cells):
                gbody.append([gname] + cells)
        text.append(md_table(["group"] + [f"`{a}`" for a in algs], gbody))
        text.append("\nMedian final error f - f_opt per function (over instances and runs):\n\n")
        fbody = []
        for fid in sorted({int(r["function"]) for r in rows}):
            cells = []
            for a in algs:
                errs = [float(r["error"]) for r in by.get((a, str(d)), []) if int(r["function"]) == fid]
                cells.append(fmt(np.median(errs), 3) if errs else "")
            fbody.append([f"f{fid}"] + cells)
        text.append(md_table(["function"] + [f"`{a}`" for a in algs], fbody))
        if meta.get("figures", True):
            _plot_ecdf(out / f"ecdf_d{d}.png", d, {a: by.get((a, str(d)), []) for a in algs})
            text.append(f"\n![ECDF d={d}](ecdf_d{d}.png)\n")
    return "".join(text)


def overview_block(rows: list[dict[str, str]], order: list[str] | None = None) -> str:
    """One table over every dimension in ``rows`` (e.g. several sweeps' rows together): per algorithm
    the solved fraction and the AOCC at each d, and the mean seconds per run at the largest d (wall time
    of the run in its worker, with the ioh/cocoex evaluations and logging; docs/results.md shows it)."""
    from baselines.bench.report import fmt, group, md_table, ordered

    algs = ordered((r["algorithm"] for r in rows), order or [])
    dims = sorted({int(r["dim"]) for r in rows})
    by = group(rows, "algorithm", "dim")
    head = ["algorithm"] + [f"{what} d={d}" for d in dims for what in ("solved", "AOCC")] + [f"s/run d={dims[-1]}"]
    body = []
    for a in algs:
        cells = [f"`{a}`"]
        for d in dims:
            rs = by.get((a, str(d)), [])
            if not rs:
                cells += ["", ""]
                continue
            h, b = hits_of(rs), np.array([int(r["budget"]) for r in rs])
            cells += [fmt((h > 0).mean(), 3), fmt(aocc(h, b), 3)]
        last = by.get((a, str(dims[-1])), [])
        cells.append(fmt(np.mean([float(r["seconds"]) for r in last]), 3) if last else "")
        body.append(cells)
    return md_table(head, body)


def _plot_ecdf(path: Path, dim: int, runs: dict[str, list[dict[str, str]]]) -> None:
    from baselines.bench.report import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for a, rs in runs.items():
        if not rs:
            continue
        h, b = hits_of(rs), max(int(r["budget"]) for r in rs)
        evals = np.unique(np.geomspace(1, b, 200).astype(np.int64))
        ax.step(np.log10(evals / dim), ecdf(h, evals), where="post", label=a)
    ax.set_xlabel("log10(evaluations / dim)")
    ax.set_ylabel("fraction of (function, instance, target) solved")
    ax.set_ylim(0, 1)
    ax.set_title(f"BBOB f1-f24, d = {dim}, 51 targets 1e2..1e-8")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
