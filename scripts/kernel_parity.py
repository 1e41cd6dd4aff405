"""The numba cost kernel of this tree against the one of a git revision: the same bits, and how fast.

For each ``--scenarios`` entry (built-in names, or ``dem-city``: the 10 km city of
``scripts/bench_cost.py --only buildings``), ``--pop`` random paths (``--pop`` / n_uav fleets; the
layout of ``scripts/bench_cost.py``) are scored by both kernels (``_kernels.raw_numba``, the
revision's ``uavplan_env`` imported under another name, as ``bench_cost.py --against`` does). It
prints whether every raw output (lengths, heights, turns, verdicts, depths, pairs, largest climb
and turn, the samples) and every total is the same to the bit, else each differing field's largest
relative change and, for the verdicts, how many flipped; then (unless ``--no-time``) the CPU
microseconds per path of both kernels, one thread and all threads, the best of ``--rounds`` calls
alternating (which of the two goes first alternates too).

Read the ratio against this tree's own: ``--against HEAD`` times two copies of the same code, and on
this machine such a run has measured 1.06x-1.08x, not 1.00x (the second copy's code sits elsewhere
in memory), so a change is a gain only beyond that. Usage::

    .venv/bin/python scripts/kernel_parity.py --against REV [--scenarios paper-single,paper-three]
"""

from __future__ import annotations

import argparse
import os
import tempfile
from typing import Any

import numba
import numpy as np
from bench_cost import alternating, city_on_dem, load_revision

import uavplan_env as ue
from uavplan_env import _kernels as K

FIELDS = ("length", "height", "curve", "viol", "depth", "pair_viol", "pair_depth", "max_climb", "max_turn")


def differences(new: Any, old: Any, s_new: np.ndarray, s_old: np.ndarray) -> list[str]:
    """Each raw field that differs in any bit: its largest relative change (and verdict flips)."""
    out = []
    for f in FIELDS:
        a, b = np.asarray(getattr(new, f)), np.asarray(getattr(old, f))
        if np.array_equal(a, b, equal_nan=True):
            continue
        if a.dtype == bool:
            out.append(f"{f} ({int(np.sum(a != b))} flipped)")
            continue
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.nanmax(np.abs(a - b) / np.maximum(np.abs(b), 1e-300))
        out.append(f"{f} ({rel:.1e})")
    if not np.array_equal(s_new, s_old):
        out.append(f"samples (largest move {np.nanmax(np.abs(s_new - s_old)):.1e})")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", required=True, help="git revision of the kernel to compare with")
    ap.add_argument("--scenarios", default="paper-single,paper-three,dense-threats,crossing-fleet,city-fleet")
    ap.add_argument("--pop", type=int, default=1024, help="paths per call (fleets = pop / n_uav)")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--no-time", action="store_true", help="the parity check only")
    a = ap.parse_args()
    tmp = tempfile.TemporaryDirectory()
    old = load_revision(a.against, tmp.name)
    import uavplan_against._kernels as OK  # noqa: PLC0415  # the revision's kernel, loaded just above

    threads = numba.get_num_threads()
    print(f"this tree against {a.against}; load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    for name in a.scenarios.split(","):
        if name == "dem-city":
            sc, sc_old = city_on_dem(), city_on_dem(package=old)
        else:
            sc, sc_old = ue.load_scenario(name), old.load_scenario(name)
        prob = ue.PlanningProblem(sc, encoding="free")
        X = np.random.default_rng(0).uniform(prob.lower, prob.upper, (max(a.pop // sc.n_uav, 1), prob.dim))
        W = prob.decode(X)
        cost, cost_old = ue.PathCost(sc), old.PathCost(sc_old)
        C = np.ascontiguousarray(cost.control_points(W))
        new_raw, s_new = K.raw_numba(cost.compiled, C)
        old_raw, s_old = OK.raw_numba(cost_old.compiled, C)
        diff = differences(new_raw, old_raw, s_new, s_old)
        t_new, t_old = cost(W).total, cost_old(W).total
        if not np.array_equal(t_new, t_old, equal_nan=True):
            with np.errstate(invalid="ignore", divide="ignore"):
                diff.append(f"total ({np.nanmax(np.abs(t_new - t_old) / np.abs(t_old)):.1e})")
        paths = C.shape[0] * C.shape[1]
        print(f"{name:<18} {paths} paths: " + ("the same bits" if not diff else "differ: " + ", ".join(diff)))
        if a.no_time:
            continue
        for k in sorted({1, threads}):
            numba.set_num_threads(k)
            this, that = alternating(
                lambda: K.raw_numba(cost.compiled, C, samples=False),
                lambda: OK.raw_numba(cost_old.compiled, C, samples=False),
                a.rounds,
            )
            print(
                f"  {k} thread{'s' if k > 1 else ' '}: this {this / paths * 1e6:6.2f} us/path, "
                f"{a.against} {that / paths * 1e6:6.2f}, ratio {that / this:.3f}x"
            )
        numba.set_num_threads(threads)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
