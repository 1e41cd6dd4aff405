"""The Markdown summaries (and their figures) of function sweeps and planning sweeps.

Shared by ``functions``, ``single``, ``multi`` and ``ablation``: each reads ``results.csv`` rows
and run files only. Tables put algorithms in columns (functions, like the paper's Table 2) or rows
(planning, like Tables 3 and 4). The reference of the rank-sum tests is SDSCHO when present.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from baselines.bench import stats
from baselines.bench.report import column, curves_of, fmt, group, md_table, ordered, plot_box, plot_curves
from uavplan_env.cost.problem import DEFAULT_ENCODING
from uavplan_env.terms import TERMS

__all__ = ["function_report", "planning_report", "header", "budget_block", "file_slug"]


def file_slug(text: str) -> str:
    """``text`` with every run of characters outside ``[A-Za-z0-9_.+-]`` replaced by "_" (a file name)."""
    return re.sub(r"[^A-Za-z0-9_.+-]+", "_", text)


def header(title: str, meta: dict[str, Any], rows: list[dict[str, str]]) -> str:
    fp = meta["fingerprint"]
    secs = column(rows, "seconds") if rows else np.array([0.0])
    lines = [
        f"# {title}",
        "",
        "Rendered from `results.csv` by `uavplan bench report`. Command fingerprint:",
        "",
        "```",
        ", ".join(f"{k}={v}" for k, v in sorted(fp.items())),
        "```",
        "",
        _code_line(meta),
        _machine_line(meta),
        f"{len(rows)} runs; run time {fmt(secs.sum(), 4)} s summed over runs "
        f"(mean {fmt(secs.mean(), 3)} s per run, in the workers).",
        "",
    ]
    return "\n".join(lines) + "\n"


def _machine_line(meta: dict[str, Any]) -> str:
    """``Machine: 2 CPUs, load average 1.2, 0.8, 0.5 (1, 5, 15 min) at the start (UTC time)``, and at
    each resume; "" for a sweep written before bench.json recorded it."""
    states = [("start", meta.get("machine"))] + [("resume", r.get("machine")) for r in meta.get("resumes", [])]
    parts = []
    for when, m in states:
        if not m:
            continue
        load = m.get("load_average")
        shown = ", ".join(f"{v:.2f}" for v in load) + " (1, 5, 15 min)" if load else "not available"
        parts.append(f"load average {shown} at the {when} ({m.get('utc', '?')})")
    if not parts:
        return ""
    cpus = next((m.get("cpus") for _, m in states if m), None)
    return f"Machine: {cpus} CPUs; " + "; ".join(parts) + ".\n"


def _code_line(meta: dict[str, Any]) -> str:
    code = meta.get("code") or {}
    if not code:
        return ""
    text = f"Code: source hash `{code.get('source_hash')}`"
    if code.get("commit"):
        text += f", commit `{code['commit'][:12]}`" + (" + uncommitted changes" if code.get("dirty") else "")
    others = sorted(
        {
            str(r["code"].get("source_hash"))
            for r in meta.get("resumes", [])
            if r.get("code") and r.get("finished_before") and r["code"].get("source_hash") != code.get("source_hash")
        }
    )
    if others:
        text += f"; **resumed with other source versions: {', '.join(others)}**"
    return text + ".\n"


def _reference(algs: list[str]) -> str:
    return "sdscho" if "sdscho" in algs else algs[0]


def _sweep(
    rows: list[dict[str, str]], meta: dict[str, Any], order: list[str] | None
) -> tuple[list[str], list[str], str, dict[tuple[str, ...], list[dict[str, str]]]]:
    """(algorithms: ``order``, else the fingerprint's, first; tasks; the rank-sum reference; the rows
    by (task, algorithm))."""
    algs = ordered((r["algorithm"] for r in rows), order or list(meta["fingerprint"].get("algorithms", [])))
    return algs, ordered((r["task"] for r in rows), []), _reference(algs), group(rows, "task", "algorithm")


def _opening(title: str, meta: dict[str, Any], rows: list[dict[str, str]], head: bool) -> str:
    """The report's header, or only its title when it follows another report (``head=False``)."""
    return header(title, meta, rows) if head else f"\n# {title}\n\n"


# --------------------------------------------------------------------------- functions
def function_report(
    out: Path,
    rows: list[dict[str, str]],
    meta: dict[str, Any],
    title: str,
    shift_seed: int = 0,
    order: list[str] | None = None,
    figures: bool | None = None,
    head: bool = True,
    paper: bool = True,
) -> str:
    from baselines.bench.tasks import function_task

    fp = meta["fingerprint"]
    figures = meta.get("figures", True) if figures is None else figures
    algs, tasks, ref, by = _sweep(rows, meta, order)
    text = [_opening(title, meta, rows, head)]
    text.append(
        f"Metrics of the final best value over runs; `std` and `variance` use ddof = 1 (errata E15). "
        f"`mean evaluations`: objective calls per run (equal iterations do not mean equal evaluations). "
        f"`p` is the two-sided Wilcoxon rank-sum p-value against {ref} (tie-corrected Mann-Whitney U); "
        f"verdict `+`: {ref} significantly better at 0.05, `-`: significantly worse, `=`: no significant "
        f"difference.\n"
    )
    means = np.full((len(tasks), len(algs)), np.nan)
    wtl = {a: [0, 0, 0] for a in algs}
    for ti, task in enumerate(tasks):
        fn = function_task(task, shift_seed)
        lo, hi = fn.bounds()
        text.append(f"\n## {task}: {fn.title} (dim {fn.dim}, box [{fmt(lo[0])}, {fmt(hi[0])}], f* = {fmt(fn.f_opt)})\n")
        vals = {a: column(by.get((task, a), []), "best") for a in algs}
        desc = {a: stats.describe(v) for a, v in vals.items()}
        for ai, a in enumerate(algs):
            means[ti, ai] = desc[a]["mean"]
        body = [
            [m] + [fmt(desc[a][key]) for a in algs]
            for m, key in (
                ("best", "best"),
                ("mean", "mean"),
                ("worst", "worst"),
                ("median", "median"),
                ("std (ddof=1)", "std"),
                ("variance (ddof=1)", "var"),
            )
        ]
        prow, vrow = [f"p vs {ref}"], ["verdict"]
        for a in algs:
            if a == ref:
                prow.append("")
                vrow.append("")
                continue
            prow.append(fmt(stats.ranksum(vals[ref], vals[a]), 3))
            v = stats.verdict(vals[ref], vals[a])
            vrow.append(v)
            wtl[a]["+=-".index(v)] += 1
        body += [
            prow,
            vrow,
            ["runs"] + [str(desc[a]["n"]) for a in algs],
            ["mean evaluations"]
            + [
                fmt(column(by.get((task, a), []), "evaluations").mean() if by.get((task, a)) else float("nan"), 6)
                for a in algs
            ],
            ["mean s/run"]
            + [
                fmt(column(by.get((task, a), []), "seconds").mean() if by.get((task, a)) else float("nan"), 3)
                for a in algs
            ],
        ]
        text.append(md_table(["metric"] + algs, body))
        if figures:
            slug = file_slug(task)
            curves = {a: curves_of(out, by[(task, a)]) for a in algs if by.get((task, a))}
            plot_curves(
                out / f"curves_{slug}.png", f"{task} {fn.title}: median and quartiles over runs", curves, f_opt=fn.f_opt
            )
            plot_box(
                out / f"box_{slug}.png",
                f"{task} {fn.title}: final best over runs",
                {a: vals[a] for a in algs if vals[a].size},
            )
            text.append(f"\n![{task} convergence](curves_{slug}.png) ![{task} box plot](box_{slug}.png)\n")
    if len(tasks) >= 1 and len(algs) >= 2 and np.all(np.isfinite(means)):
        ranks, chi2, p = stats.friedman(means)
        text.append(
            f"\n## Friedman mean ranks over {len(tasks)} function(s)\n\n"
            "Rank 1 = lowest mean final value on a function (ties share the average rank).\n\n"
        )
        order_idx = np.argsort(ranks, kind="stable")
        text.append(
            md_table(
                ["algorithm", "mean rank", f"+ / = / - of {ref} vs it"],
                [
                    [algs[i], fmt(ranks[i], 4), "" if algs[i] == ref else "/".join(map(str, wtl[algs[i]]))]
                    for i in order_idx
                ],
            )
        )
        if np.isfinite(chi2):
            text.append(
                f"\nFriedman chi-square = {fmt(chi2, 4)}, p = {fmt(p, 3)} "
                f"({len(tasks)} functions x {len(algs)} algorithms).\n"
            )
    if paper and not fp.get("shifted"):
        from baselines.bench.paper import table2_block

        block = table2_block(rows)
        if block:
            text.append("\n## Next to the paper's Table 2\n\n" + block)
    return "".join(text)


# --------------------------------------------------------------------------- planning
def _split(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split(";") if v], dtype=float)


def _gap_block(task: str, algs: list[str], by: dict[Any, list[dict[str, str]]]) -> str:
    """The table of each algorithm's gap to the task's best-known cost (COCO's f - f_opt), or ""
    when the task has no best-known entry (:mod:`baselines.planners.best_known`)."""
    from baselines.planners.best_known import best_known

    f_best = best_known(task)
    if f_best is None:
        return ""
    body = []
    below = []
    for a in algs:
        rs = by.get((task, a), [])
        if rs:
            v = column(rs, "best")
            med = float(np.median(v))
            body.append([a, fmt(float(v.min()) - f_best), fmt(med - f_best), f"{100 * (med - f_best) / f_best:.1f}%"])
            if float(v.min()) < f_best:
                below.append(a)
    note = (
        f"\n\nBelow the record: {', '.join(below)} (a record is a feasible path; scripts/best_known.py "
        "re-scores and stores one).\n"
        if below
        else ""
    )
    return (
        f"\nGap to the best-known cost f_best = {fmt(f_best)} (docs/data/best-known/{task}.json, with its "
        "command): f - f_best of the best and the median run, and the median's gap relative to f_best.\n\n"
        + md_table(["algorithm", "best - f_best", "median - f_best", "median gap"], body)
        + note
    )


def planning_report(
    out: Path,
    rows: list[dict[str, str]],
    meta: dict[str, Any],
    title: str,
    order: list[str] | None = None,
    figures: bool | None = None,
    head: bool = True,
    paper: bool = True,
) -> str:
    figures = meta.get("figures", True) if figures is None else figures
    algs, tasks, ref, by = _sweep(rows, meta, order)
    text = [_opening(title, meta, rows, head)]
    text.append(
        "Path cost = the scenario's total cost (the fleet's sum for several UAVs) of each run's best "
        "decision vector. `std`/`variance` use ddof = 1. Feasible = the share of runs whose best path "
        f"breaks no hard constraint. `p`: Wilcoxon rank-sum (Mann-Whitney U) against {ref}. "
        "Evaluations = cost-function rows per run: at equal iterations the algorithms do not spend "
        "equal numbers of them.\n"
    )
    for task in tasks:
        n_uav = max(
            (len(_split(r.get("per_uav", ""))) for rs in by.values() for r in rs if r["task"] == task), default=1
        )
        text.append(f"\n## {task}\n")
        body = []
        path_rows = []
        for a in algs:
            rs = by.get((task, a), [])
            if not rs:
                continue
            v = column(rs, "best")
            d = stats.describe(v)
            feas = np.mean([r.get("feasible", "0") in ("1", "True", "true") for r in rs])
            p = "" if a == ref else fmt(stats.ranksum(column(by.get((task, ref), []), "best"), v), 3)
            body.append(
                [
                    a,
                    fmt(d["best"]),
                    fmt(d["mean"]),
                    fmt(d["worst"]),
                    fmt(d["std"]),
                    fmt(d["var"]),
                    f"{100 * feas:.0f}%",
                    p,
                    fmt(column(rs, "evaluations").mean(), 6),
                    fmt(column(rs, "seconds").mean(), 3),
                ]
            )
            if n_uav > 1:
                best_run = rs[int(np.argmin(v))]
                per = _split(best_run["per_uav"])
                mean_per = np.mean([_split(r["per_uav"]) for r in rs], axis=0)
                path_rows.append(
                    [a]
                    + [fmt(x) for x in per]
                    + [fmt(per.mean())]
                    + [fmt(x) for x in mean_per]
                    + [fmt(mean_per.mean())]
                )
        text.append(
            md_table(
                [
                    "algorithm",
                    "best",
                    "mean",
                    "worst",
                    "std",
                    "variance",
                    "feasible",
                    f"p vs {ref}",
                    "mean evaluations",
                    "mean s/run",
                ],
                body,
            )
        )
        if n_uav > 1:
            text.append(f"\nPer-path costs (best run; and mean over runs). Average = fleet cost / {n_uav}.\n\n")
            hdr = (
                ["algorithm"]
                + [f"path {i + 1} (best)" for i in range(n_uav)]
                + ["average (best)"]
                + [f"path {i + 1} (mean)" for i in range(n_uav)]
                + ["average (mean)"]
            )
            text.append(md_table(hdr, path_rows))
        text.append(_gap_block(task, algs, by))
        terms = [c for c in TERMS if rows and c in rows[0]]
        if terms:
            text.append("\nCost terms of the best run (before weights):\n\n")
            trows = []
            for a in algs:
                rs = by.get((task, a), [])
                if rs:
                    b = rs[int(np.argmin(column(rs, "best")))]
                    trows.append([a] + [fmt(b[t]) for t in terms] + [b.get("reason", "") or "feasible"])
            text.append(md_table(["algorithm"] + terms + ["verdict"], trows))
        if figures:
            slug = file_slug(Path(task).stem if task.endswith(".toml") else task)
            curves = {a: curves_of(out, by[(task, a)]) for a in algs if by.get((task, a))}
            plot_curves(
                out / f"curves_{slug}.png", f"{task}: median and quartiles over runs", curves, ylabel="best-so-far cost"
            )
            plot_box(
                out / f"box_{slug}.png",
                f"{task}: final cost over runs",
                {a: column(by[(task, a)], "best") for a in algs if by.get((task, a))},
                ylabel="final cost",
            )
            pics = _path_pictures(
                out,
                task,
                slug,
                {a: by[(task, a)] for a in algs if by.get((task, a))},
                meta.get("fingerprint", {}).get("encoding", DEFAULT_ENCODING),
            )
            text.append(f"\n![{task} convergence](curves_{slug}.png) ![{task} box plot](box_{slug}.png)\n")
            for pic in pics:
                text.append(f"\n![{task} best paths]({pic})\n")
        if paper and task in ("paper-single", "paper-three"):
            from baselines.bench.paper import table3_block, table4_block

            block = table3_block(rows, task) if task == "paper-single" else table4_block(rows, task)
            if block:
                text.append(f"\n### {task}: next to the paper's Table {3 if task == 'paper-single' else 4}\n\n" + block)
    from baselines.bench.flight import fly_section

    text.append(fly_section(rows, tasks, algs))  # empty for a sweep without --fly
    return "".join(text)


def _path_pictures(out: Path, task: str, slug: str, runs: dict[str, list[dict[str, str]]], encoding: str) -> list[str]:
    """3-D pictures of each algorithm's best path(s) via ``uavplan_env.render`` (empty when unavailable)."""
    from baselines.bench.paths import render_best_paths

    return render_best_paths(out, task, slug, runs, encoding)


# --------------------------------------------------------------------------- budgets
def budget_block(full: list[dict[str, str]], reduced: list[dict[str, str]], algorithm: str = "sdscho") -> str:
    """``algorithm`` at its full budget vs at a reduced one (fewer iterations, ~equal evaluations),
    next to the best other algorithm of the full sweep, task by task (mean final values).

    ``full`` holds every algorithm at the paper's protocol; ``reduced`` holds ``algorithm`` alone,
    rerun with fewer iterations so that its evaluations per run match the others'.
    """
    a, b = group(full, "task", "algorithm"), group(reduced, "task", "algorithm")
    tasks = [t for t in ordered((r["task"] for r in full), []) if (t, algorithm) in b and (t, algorithm) in a]
    body = []
    for t in tasks:
        mine_full, mine_red = column(a[(t, algorithm)], "best"), column(b[(t, algorithm)], "best")
        others = {alg: column(rs, "best") for (task, alg), rs in a.items() if task == t and alg != algorithm}
        best_alg = min(others, key=lambda k: (others[k].mean(), k))
        ev = {alg: column(rs, "evaluations").mean() for (task, alg), rs in a.items() if task == t}
        body.append(
            [
                t,
                f"{fmt(mine_full.mean(), 5)} ({fmt(column(a[(t, algorithm)], 'evaluations').mean(), 6)})",
                f"{fmt(mine_red.mean(), 5)} ({fmt(column(b[(t, algorithm)], 'evaluations').mean(), 6)})",
                f"{best_alg}: {fmt(others[best_alg].mean(), 5)} ({fmt(ev[best_alg], 6)})",
                stats.verdict(mine_red, others[best_alg]),
            ]
        )
    return md_table(
        [
            "task",
            f"{algorithm}, full budget: mean (evaluations)",
            f"{algorithm}, reduced budget: mean (evaluations)",
            "best other algorithm: mean (evaluations)",
            f"rank-sum: reduced {algorithm} vs it (+ better, - worse, = no difference)",
        ],
        body,
    )
