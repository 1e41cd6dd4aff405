"""The summary of ``uavplan bench pareto`` (:mod:`baselines.bench.pareto`): hypervolume and IGD+
tables with rank-sum tests, the union front, attainment pictures, the weight-grid rankings."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from baselines.bench.report import column, fmt, group, md_table, ordered, pyplot
from baselines.bench.stats import describe, ranksum
from baselines.bench.store import load_run
from baselines.bench.summaries import file_slug, header

__all__ = ["pareto_report", "union_front"]


def _ref(rows: list[dict[str, str]]) -> np.ndarray:
    return np.array([float(v) for v in rows[0]["reference"].split(";")])


def _front(out: Path, row: dict[str, str]) -> np.ndarray:
    run = load_run(out, row["key"])
    k = len(row["objectives"].split(","))
    return np.asarray(run.get("F", np.zeros((0, k))), dtype=float).reshape(-1, k)


def union_front(fronts: list[np.ndarray]) -> np.ndarray:
    """The non-dominated set of the union of ``fronts`` (each (n_i, k))."""
    from baselines.moo.indicators import nondominated

    U = np.concatenate(fronts) if fronts else np.zeros((0, 0))
    return U[nondominated(U)] if len(U) else U


def _verdict(a: np.ndarray, b: np.ndarray) -> str:
    """``+``: ``b`` significantly higher hypervolume than the reference ``a``, ``-`` lower, ``=`` neither."""
    p = ranksum(a, b)
    if not np.isfinite(p) or p >= 0.05:
        return "="
    return "+" if np.median(b) > np.median(a) else "-"


def pareto_report(out: Path, rows: list[dict[str, str]], meta: dict[str, Any]) -> str:
    from baselines.moo.indicators import igd_plus

    fp = meta["fingerprint"]
    algs = ordered((r["algorithm"] for r in rows), list(fp.get("algorithms", [])))
    tasks = ordered((r["task"] for r in rows), list(fp.get("scenarios", [])))
    by = group(rows, "task", "algorithm")
    text = header("bench pareto: Pareto fronts of path plans", meta, rows)
    text += (
        f"Budget {fp.get('budget')} objective evaluations per run, population {fp.get('pop_size')}, objectives "
        f"`{fp.get('objectives')}`, weighted-sum grid partitions {fp.get('partitions')}, band {fp.get('band') or '10 % of the map span'}. "
        "Hypervolume: of each run's non-dominated feasible set divided by the reference point, against "
        "(1, ..., 1) (the dominated fraction of the reference box; higher is better). IGD+: against the union "
        "front of every run of the task, in units of the reference point (lower is better), over the runs with a "
        "front (at least one feasible plan). Rank-sum: two-sided "
        "Wilcoxon on the hypervolumes against the first algorithm (`+` higher, `-` lower at p < 0.05).\n\n"
    )
    for task in tasks:
        trows = [r for a in algs for r in by.get((task, a), [])]
        if not trows:
            continue
        ref = _ref(trows)
        names = trows[0]["objectives"].split(",")
        fronts = {r["key"]: _front(out, r) for r in trows}
        U = union_front(list(fronts.values()))
        if meta.get("figures", True):  # files beside summary.md only when asked for (not when re-rendered in tests)
            np.savez(out / f"union-{file_slug(task)}.npz", F=U, reference=ref)
        text += f"## {task}\n\nObjectives {', '.join(names)}; reference point ({', '.join(fmt(v, 5) for v in ref)}); "
        text += f"union front: {len(U)} points (`union-{file_slug(task)}.npz`).\n\n"
        first = algs[0]
        hv0 = column(by.get((task, first), []), "hv")
        table = []
        for a in algs:
            rs = by.get((task, a), [])
            if not rs:
                continue
            hv = column(rs, "hv")
            d = describe(hv)
            with_front = [r for r in rs if len(fronts[r["key"]])]
            di = describe(np.array([igd_plus(fronts[r["key"]], U, ref) for r in with_front]))
            p = "" if a == first else fmt(ranksum(hv0, hv), 3)
            v = "" if a == first else _verdict(hv0, hv)
            table.append(
                [
                    a,
                    len(rs),
                    len(with_front),
                    fmt(d["mean"], 4),
                    fmt(d["std"], 3),
                    fmt(d["median"], 4),
                    fmt(hv.min(), 4),
                    fmt(hv.max(), 4),
                    fmt(di["mean"], 4),
                    fmt(di["std"], 3),
                    fmt(column(rs, "n_front").mean(), 3),
                    int(column(rs, "outside").sum()),
                    p,
                    v,
                ]
            )
        text += md_table(
            [
                "algorithm",
                "runs",
                "with a front",
                "HV mean",
                "HV std",
                "HV median",
                "HV min",
                "HV max",
                "IGD+ mean",
                "IGD+ std",
                "front size",
                "outside",
                f"p vs {first}",
                "verdict",
            ],
            table,
        )
        text += "\n"
        if meta.get("figures", True):
            pic = _attainment(out, task, names, algs, by, fronts, U, ref)
            if pic:
                text += f"![attainment {task}]({pic})\n\n"
        text += _weight_grid(out, task, algs, by)
    return text


def _attainment(
    out: Path,
    task: str,
    names: list[str],
    algs: list[str],
    by: dict[tuple[str, ...], list[dict[str, str]]],
    fronts: dict[str, np.ndarray],
    U: np.ndarray,
    ref: np.ndarray,
) -> str:
    """``attainment-<task>.png``: per 2-D projection (length against each other objective), each
    algorithm's 50 % attainment surface over its runs (moocore.eaf) and the union front's projection."""
    import moocore

    from baselines.moo.indicators import nondominated

    if len(names) < 2:
        return ""
    pairs = [(0, j) for j in range(1, len(names))]
    plt = pyplot()
    fig, axes = plt.subplots(1, len(pairs), figsize=(4.2 * len(pairs), 3.8), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (i, j) in zip(axes[0], pairs, strict=True):
        for c, a in enumerate(algs):
            pts, sets = [], []
            for s, r in enumerate(by.get((task, a), [])):
                P = fronts[r["key"]][:, [i, j]]
                P = P[np.all(P < ref[[i, j]], axis=1)]
                if len(P):
                    P = P[nondominated(P)]
                    pts.append(P)
                    sets += [s + 1] * len(P)
            if not pts:
                continue
            E = np.asarray(moocore.eaf(np.concatenate(pts), np.array(sets), percentiles=[50]))
            if len(E):
                E = E[np.argsort(E[:, 0])]
                ax.step(E[:, 0], E[:, 1], where="post", color=colors[c % len(colors)], label=f"{a} (50 %)")
        if len(U):
            P = U[:, [i, j]]
            P = P[np.all(P < ref[[i, j]], axis=1)]
            if len(P):
                P = P[nondominated(P)]
                ax.scatter(P[:, 0], P[:, 1], s=8, color="black", label="union front", zorder=3)
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j])
        ax.grid(alpha=0.3)
    if axes[0][0].get_legend_handles_labels()[0]:
        axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{task}: 50 % attainment surfaces (2-D projections)")
    fig.tight_layout()
    name = f"attainment-{file_slug(task)}.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name


def _weight_grid(out: Path, task: str, algs: list[str], by: dict[tuple[str, ...], list[dict[str, str]]]) -> str:
    """Per weight of the grid: each sweep's mean best weighted sum over runs and its rank among the sweeps
    (with at least two sweeps)."""
    sweeps = [a for a in algs if a.endswith("-ws") and by.get((task, a))]
    if len(sweeps) < 2:  # a ranking needs two
        return ""
    best: dict[str, np.ndarray] = {}
    feas: dict[str, np.ndarray] = {}
    W = None
    for a in sweeps:
        runs = [load_run(out, r["key"]) for r in by[(task, a)]]
        W = runs[0]["ws_weights"]
        best[a] = np.array([run["ws_best"] for run in runs])  # (runs, n_weights)
        feas[a] = np.array([run["ws_feasible"] for run in runs])
    assert W is not None
    means = np.array([best[a].mean(axis=0) for a in sweeps])  # (n_alg, n_weights)
    ranks = means.argsort(axis=0).argsort(axis=0) + 1
    rows = []
    for w in range(W.shape[0]):
        cells = [
            f"{fmt(means[i, w], 4)} ({ranks[i, w]}; {int(feas[a][:, w].sum())}/{feas[a].shape[0]})"
            for i, a in enumerate(sweeps)
        ]
        rows.append(["(" + ", ".join(f"{v:.2f}" for v in W[w]) + ")", *cells])
    firsts = {a: int((ranks[i] == 1).sum()) for i, a in enumerate(sweeps)}
    text = (
        f"### {task}: single-objective rankings across the weight grid\n\n"
        "Per weight vector (lambda over the objectives, each scaled by its reference value): mean best weighted "
        "sum over runs (rank among the sweeps; runs whose best plan is feasible).\n\n"
    )
    text += md_table(["lambda", *sweeps], rows)
    text += "\nFirst place over the grid: " + ", ".join(f"{a} {n}/{W.shape[0]}" for a, n in firsts.items()) + ".\n\n"
    return text
