"""Where one path's cost goes: the fused kernel's stages timed one by one (one thread, CPU time).

For ``--scenario`` (default ``paper-single``; ``dem-city``: the 10 km city of 300 buildings of
``scripts/bench_cost.py --only buildings``) on ``--pop`` random decision vectors (the layout of
``scripts/bench_cost.py``), each stage of :mod:`uavplan_env._kernels` is run alone over the whole
population by a small compiled loop (on the samples the kernel itself produced), and timed as the
best of ``--rounds`` rounds of about ``--seconds`` of process CPU time:

* ``arc_length_samples``: the dense spline, its chord lengths and running sum, the inverse
  interpolation to the arc-length samples;
* ``sample_terms``: terrain and map box per sample (with the bound table, as the kernel runs;
  also without it: every sample's exact height);
* ``segment_terms``: interval lengths, climb, radar and no-fly segment tests;
* ``building_terms``: the buildings' grid walk and exact prism tests (scenarios with buildings);
* ``turn_terms``: the turning angles;
* ``clock_positions`` + ``separation_terms`` (fleets of two or more UAVs);

beside the whole kernel (``_kernels.raw_numba``), the ``PathCost`` call (control points, kernel,
assembly of terms and verdicts) and ``PathCost.assemble`` alone (the compiled assembly of the numba
backend, and the numpy assembly that defines it). Microseconds per path.

``--assembly`` prints only ``PathCost.assemble``'s time per call instead, compiled against numpy on
the same raw terms (the kernel's, of the random population), for paper-single and paper-three
(``--assembly-scenarios``) at 64 and 1,024 fleets (``--assembly-pops``): process CPU time, one
thread, the best of ``--rounds`` rounds of about ``--seconds`` each, the two alternating round by
round, and their ratio.

    .venv/bin/python scripts/profile_cost.py [--scenario paper-single] [--pop 1024] [--rounds 5]
    .venv/bin/python scripts/profile_cost.py --assembly [--rounds 7]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numba import njit

import uavplan_env as ue
from uavplan_env import _kernels as K


def cpu_once_us(fn: Callable[[], Any], seconds: float) -> float:
    """Per-call process CPU time of ``fn`` over one round of about ``seconds``, microseconds."""
    calls, t0 = 0, time.process_time()
    while True:
        fn()
        calls += 1
        dt = time.process_time() - t0
        if dt >= seconds:
            return dt / calls * 1e6


def cpu_us(fn: Callable[[], Any], rounds: int, seconds: float) -> float:
    """Best per-call process CPU time of ``fn`` over ``rounds`` rounds of about ``seconds``, microseconds."""
    fn()
    return min(cpu_once_us(fn, seconds) for _ in range(rounds))


def population(sc: Any, pop: int) -> np.ndarray:
    """``pop`` random fleets' waypoints (the layout of ``scripts/bench_cost.py``: uniform decision
    vectors of the free encoding, seed 0)."""
    prob = ue.PlanningProblem(sc, encoding="free")
    return prob.decode(np.random.default_rng(0).uniform(prob.lower, prob.upper, (pop, prob.dim)))


def assembly_table(scenarios: list[str], pops: list[int], rounds: int, seconds: float) -> None:
    """``PathCost.assemble`` per call, the compiled (numba backend) against the numpy assembly on
    the same raw terms, alternating round by round; best round of each."""
    print(f"{'scenario':<14} {'fleets':>6} {'UAVs':>4} {'numpy us':>9} {'compiled us':>11} {'ratio':>6}")
    for name in scenarios:
        sc = ue.load_scenario(name)
        fast, ref = ue.PathCost(sc, backend="numba"), ue.PathCost(sc, backend="numpy")
        for pop in pops:
            raw, _ = K.raw_numba(fast.compiled, np.ascontiguousarray(fast.control_points(population(sc, pop))))
            with np.errstate(all="ignore"):
                calls = {"numpy": lambda: ref.assemble(raw), "compiled": lambda: fast.assemble(raw)}
                for fn in calls.values():
                    fn()  # loaded or compiled before the clock
                best = dict.fromkeys(calls, float("inf"))
                for _ in range(rounds):
                    for k, fn in calls.items():
                        best[k] = min(best[k], cpu_once_us(fn, seconds))
            print(
                f"{name:<14} {pop:>6} {sc.n_uav:>4} {best['numpy']:>9.1f} {best['compiled']:>11.1f} "
                f"{best['numpy'] / best['compiled']:>5.2f}x"
            )


@njit(cache=False)
def _stages(C, cs, consts, pinv, bounds, frame, S, upto):  # noqa: ANN001, ANN201
    """The kernel's per-path stages in its order, stages 1..``upto`` only, every output summed
    (so that none is optimised away); the buildings as stage 4 (nothing without buildings, as in the
    kernel), fleets' clock and pairs as stage 6."""
    w0r, w1r, w2r, w3r, dxs, dys, dzs, cum, cpre, chord, tj = K.arc_work(cs.dense_weights, S.shape[2])
    P, U, n = S.shape[0], S.shape[1], S.shape[2]
    seg = np.empty((U, n - 1))
    pos = np.empty(3 * U * n)
    flags = np.empty(n, dtype=np.int64)
    act = np.ones(U, dtype=np.bool_)
    pv = np.zeros((U, U), dtype=np.bool_)
    pd = np.zeros((U, U))
    L = np.zeros(U)
    idx = np.empty(n, dtype=np.int64)
    hx = np.empty(n + 3)
    hy = np.empty(n + 3)
    hz = np.empty(n + 3)
    ht = np.empty(n + 3)
    x0s, y0s, z0s, exs, eys, ezs, dds, rs, ns, steep, cw, sharp, hhs, tas = K.seg_work(n)
    nb = cs.bldg_box.shape[0]
    ts = np.empty(cs.bldg_max_edges + 2)
    hid = np.empty(nb, dtype=np.int64)
    hfr = np.empty(nb)
    seen = np.empty(nb, dtype=np.int64)
    first, spans, radars, nofly = cs.dense_first, cs.dense_spans, cs.radars, cs.nofly
    box, min_clear, combine_max, use_grid, gz, gext = K.terrain_args(cs)
    bfr, bgn, bstart, bids, btop, bbox, bedges, bestart = K.building_args(cs)
    acc = 0.0
    for p in range(P):
        for u in range(U):
            Su = S[p, u]
            K.arc_length_samples(C[p, u], first, spans, w0r, w1r, w2r, w3r, dxs, dys, dzs, cum, cpre, chord, tj, Su)
            if upto >= 2:
                r = K.sample_terms(
                    Su, box, min_clear, combine_max, use_grid, gz, gext, consts, pinv, bounds, frame,
                    idx, hx, hy, hz, ht,
                )  # fmt: skip
                acc += r[0] + r[1] + r[2] + r[3] + r[4]
            if upto >= 3:
                q = K.segment_terms(
                    Su, radars, nofly, cs.tan_climb_max[u], cs.climb_max[u], cs.leg_eps, seg[u],
                    x0s, y0s, z0s, exs, eys, ezs, dds, rs, ns, steep, hhs, tas,
                )  # fmt: skip
                L[u] = q[0]
                acc += q[0] + q[1] + q[2] + q[3] + q[4] + q[5] + q[6] + q[7]
            if upto >= 4 and nb:
                b = K.building_terms(Su, bfr, bgn, bstart, bids, btop, bbox, bedges, bestart, ts, hid, hfr, seen)
                acc += b[0] + b[1]
            if upto >= 5:
                t = K.turn_terms(seg[u], cs.cos_theta_max[u], cs.theta_max[u], cs.leg_eps, exs, eys, ezs, cw, sharp)
                acc += t[0] + t[1] + t[2] + t[3]
        if upto >= 6 and U > 1:
            K.clock_positions(S[p], L, seg, cs.synchronous, cs.speed_ratio, act, tj, pos)
            K.separation_terms(pos, cs.safe_separation, act, pv, pd, flags, True)
            acc += pd.sum()
    return acc


STAGES = (
    "arc_length_samples",
    "sample_terms",
    "segment_terms",
    "building_terms",
    "turn_terms",
    "clock_positions + separation_terms",
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-single")
    ap.add_argument("--pop", type=int, default=1024)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=0.3)
    ap.add_argument("--assembly", action="store_true", help="only PathCost.assemble: compiled against numpy")
    ap.add_argument("--assembly-scenarios", default="paper-single,paper-three")
    ap.add_argument("--assembly-pops", default="64,1024")
    a = ap.parse_args()
    numba.set_num_threads(1)
    load = lambda: " ".join(f"{v:.2f}" for v in os.getloadavg())  # noqa: E731
    if a.assembly:
        print(f"PathCost.assemble per call, one thread, best of {a.rounds} alternating rounds; load before: {load()}")
        assembly_table(
            a.assembly_scenarios.split(","), [int(p) for p in a.assembly_pops.split(",")], a.rounds, a.seconds
        )
        print(f"load average after: {load()}")
        return
    print(f"{a.scenario}, pop {a.pop}, one thread; load average before: {load()}")
    if a.scenario == "dem-city":  # the issue-24 city of scripts/bench_cost.py (--only buildings)
        from bench_cost import city_on_dem

        sc = city_on_dem()
    else:
        sc = ue.load_scenario(a.scenario)
    W = population(sc, a.pop)
    cost = ue.PathCost(sc)
    cs = cost.compiled
    C = np.ascontiguousarray(cost.control_points(W))
    for _ in range(2):  # the bound table is built after the first calls
        raw, S = K.raw_numba(cs, C)
    consts, pinv, bounds, frame, _ = K.kernel_tables(cs)
    ref = ue.PathCost(sc, backend="numpy")  # the numpy assembly, for its row
    nob, nof = K.exact_tables(cs)[2:4]
    P, U = C.shape[:2]
    paths = P * U
    S2 = np.empty_like(S)
    upto = 6 if U > 1 else 5
    nb = cs.bldg_box.shape[0]
    cum = [0.0]
    for k in range(1, upto + 1):  # without buildings, stage 4 is stage 3 again
        stage = (lambda k=k: _stages(C, cs, consts, pinv, bounds, frame, S2, k)) if k != 4 or nb else None
        cum.append(cpu_us(stage, a.rounds, a.seconds) if stage else cum[-1])
    rows = [(STAGES[k - 1], cum[k] - cum[k - 1]) for k in range(1, upto + 1) if k != 4 or nb]
    rows += [
        ("stages 1-%d in one pass" % upto, cum[upto]),
        (
            "sample_terms without the bound table",
            cpu_us(lambda: _stages(C, cs, consts, pinv, nob, nof, S2, 2), a.rounds, a.seconds) - cum[1],
        ),
        ("whole kernel (raw_numba)", cpu_us(lambda: K.raw_numba(cs, C), a.rounds, a.seconds)),
        ("PathCost call", cpu_us(lambda: cost(W), a.rounds, a.seconds)),
        ("  control_points", cpu_us(lambda: cost.control_points(W), a.rounds, a.seconds)),
        ("  assemble", cpu_us(lambda: cost.assemble(raw), a.rounds, a.seconds)),
        ("  assemble by numpy", cpu_us(lambda: ref.assemble(raw), a.rounds, a.seconds)),
    ]
    clear = np.mean([K.terrain_clear(x, y, z - cs.min_clearance, bounds, frame) for x, y, z in S.reshape(-1, 3)])
    print(f"{'stage':<34} {'us/path':>8}")
    for name, us in rows:
        print(f"{name:<34} {us / paths:8.2f}")
    print(f"samples proven clear by the bound table: {clear:.1%}")
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
