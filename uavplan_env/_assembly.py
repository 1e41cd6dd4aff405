"""The compiled twin of :meth:`uavplan_env.cost.PathCost.assemble`'s numpy rules (numba backend).

``PathCost.assemble`` turns a population's raw per-UAV quantities (:class:`~uavplan_env.cost.RawTerms`)
into its :class:`~uavplan_env.cost.CostResult`. Its numpy form is about 40 array calls, about 300 us
per call at any population size (a fixed cost beside a 64-copy env step's whole kernel call);
:func:`assemble_numba` computes every numeric output in one pass over (pop, n_uav), and the reason
strings are taken by one fancy index into the table of reasons, as before.

Bit for bit the numpy rules. Elementwise expressions keep numpy's order of operations (numba does
not contract a product and a sum into one fused multiply-add without ``fastmath``), and every sum
is added in numpy's order: a reduction over an array's last (contiguous) axis is numpy's pairwise
summation (:func:`pairwise_sum`: eight running sums from 8 items on, halves above 128), one over
another axis adds the rows one after the other, both starting from 0.0
(tests/test_assembly.py checks every field against the numpy assembly, inf and nan included).

Compiled on the first numba-backed cost evaluation (cached on disk, a few seconds once per
machine; :func:`uavplan_env.warmup.warm_up` compiles it beside the cost kernel), never at import.
One signature: :meth:`PathCost.assemble` passes C-contiguous writable arrays of fixed dtypes only
(numba compiles a read-only or strided array as another type).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "FLEET_ROWS",
    "NON_FINITE_CODE",
    "UAV_ROWS",
    "assemble_numba",
    "block_sum",
    "halving_sum",
    "pairwise_sum",
    "row_sums",
]

#: Rows of the (len(UAV_ROWS), pop, n_uav) float output block, in this order.
UAV_ROWS = ("height", "curve", "threat", "collision", "total", "separation_depth", "max_climb_deg", "max_turn_deg")
#: Rows of the (len(FLEET_ROWS), pop) float output block: the five terms, the total, the plain
#: curve term and the plain threat and collision terms (zeros).
FLEET_ROWS = (
    "path",
    "height",
    "curve",
    "threat",
    "collision",
    "total",
    "plain_curve",
    "plain_threat",
    "plain_collision",
)
#: The reason code of a fleet (or UAV) with no violation whose cost is not finite: one past the
#: 2^len(CATEGORIES) violation bit patterns.
NON_FINITE_CODE = 256

# numpy's pairwise summation (numpy/_core/src/umath/loops_utils.h.src, PW_BLOCKSIZE)
_PW_BLOCK = 128
_RAD_TO_DEG = 180.0 / math.pi  # numpy's degrees: x * (180 / pi)


@njit(cache=True, inline="always")
def block_sum(a: np.ndarray, row: int, lo: int, n: int) -> float:
    """``a[row, lo:lo + n]`` (n <= 128) summed as numpy's pairwise summation sums it: in order below 8
    items, else in eight interleaved running sums combined as a tree, then the rest in order."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[row, i]
        return res
    r0, r1, r2, r3 = a[row, lo], a[row, lo + 1], a[row, lo + 2], a[row, lo + 3]
    r4, r5, r6, r7 = a[row, lo + 4], a[row, lo + 5], a[row, lo + 6], a[row, lo + 7]
    i = 8
    while i < n - n % 8:
        k = lo + i
        r0 += a[row, k]
        r1 += a[row, k + 1]
        r2 += a[row, k + 2]
        r3 += a[row, k + 3]
        r4 += a[row, k + 4]
        r5 += a[row, k + 5]
        r6 += a[row, k + 6]
        r7 += a[row, k + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[row, lo + i]
        i += 1
    return res


@njit(cache=True)
def pairwise_sum(a: np.ndarray, row: int, lo: int, n: int) -> float:
    """``a[row, lo:lo + n]`` (a 2-D float64 array: a row by index, no view, which would cost a
    reference count per call) summed as numpy's ``add.reduce`` sums a contiguous run: blocks of at
    most 128 by :func:`block_sum`, longer runs by :func:`halving_sum`."""
    if n <= _PW_BLOCK:
        return block_sum(a, row, lo, n)
    return halving_sum(a, row, lo, n)


@njit(cache=True)
def halving_sum(a: np.ndarray, row: int, lo: int, n: int) -> float:
    """numpy's pairwise sum of a run longer than 128: split in two halves (the first a multiple of
    8 long), each summed so, and the two added, down to :func:`block_sum`'s blocks. The halving
    tree is walked with an explicit stack (numba's disk cache does not keep a recursive function:
    it crashed when loaded)."""
    depth = 2 * 64 + 2  # a stack frame per halving: n < 2^63
    los = np.empty(depth, dtype=np.int64)
    ns = np.empty(depth, dtype=np.int64)
    state = np.zeros(depth, dtype=np.int64)  # 0: left half next, 1: right half next, 2: add them
    vals = np.empty(depth)
    top, nv = 0, 0
    los[0], ns[0] = lo, n
    while top >= 0:
        m = ns[top]
        if m <= _PW_BLOCK:
            vals[nv] = block_sum(a, row, los[top], m)
            nv += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if state[top] == 0:
            state[top] = 1
            top += 1
            los[top], ns[top], state[top] = los[top - 1], half, 0
        elif state[top] == 1:
            state[top] = 2
            top += 1
            los[top], ns[top], state[top] = los[top - 1] + half, m - half, 0
        else:
            vals[nv - 2] = vals[nv - 2] + vals[nv - 1]
            nv -= 1
            top -= 1
    return vals[0]


@njit(cache=True)
def row_sums(a: np.ndarray, rows: int, n: int, out: np.ndarray) -> None:
    """``out[r] = a[r, :n].sum()`` for the first ``rows`` rows of ``a``, as numpy's ``sum(axis=-1)``
    gives them: from 0.0, then :func:`pairwise_sum` (for runs of 8 or more items: shorter runs are
    summed in order inline by :func:`assemble_numba`, since a call costs two reference counts of
    ``a``, a third of the whole pass per single-UAV fleet)."""
    for r in range(rows):
        out[r] = 0.0 + pairwise_sum(a, r, 0, n)


@njit(cache=True, error_model="numpy")  # x / 0 is inf or nan as in numpy, not an exception
def assemble_numba(
    length: np.ndarray,
    height: np.ndarray,
    curve: np.ndarray,
    viol: np.ndarray,
    depth: np.ndarray,
    pair_viol: np.ndarray,
    pair_depth: np.ndarray,
    max_climb: np.ndarray,
    max_turn: np.ndarray,
    direct: np.ndarray,
    in_curve: np.ndarray,
    params: np.ndarray,
    fu: np.ndarray,
    fp: np.ndarray,
    flags: np.ndarray,
    per_feasible: np.ndarray,
    feasible: np.ndarray,
    codes: np.ndarray,
) -> None:
    """Fill the outputs of ``PathCost.assemble`` from the raw quantities (``RawTerms``' fields,
    (P, U), (P, U, n_path_categories) and (P, U, U)), ``direct`` (U,) each UAV's start-goal
    distance L0, ``in_curve`` (n_path_categories,) bool, True where the category's penalty goes
    into the curve term (else into threat), ``params`` = (w1, w2, w3, penalty, penalty_slope,
    1.0 if strict else 0.0).

    Outputs: ``fu`` (len(UAV_ROWS), P, U) and ``fp`` (len(FLEET_ROWS), P) float64 in the rows' order,
    ``flags`` (P, U, n_path_categories + 1) bool (the violated categories, separation last),
    ``per_feasible`` (P, U) and ``feasible`` (P,) bool, ``codes`` (P + P * U,) int64: the reason
    codes, fleets first, then the UAVs row by row (the violation bits, or NON_FINITE_CODE)."""
    P, U = length.shape
    nc = viol.shape[2]
    w1, w2, w3 = params[0], params[1], params[2]
    penalty, slope, strict = params[3], params[4], params[5] != 0.0
    few = U < 8  # numpy sums fewer than 8 items in order, else pairwise (row_sums)
    # one fleet's per-UAV values to be summed: length, height, curve, threat, collision, plain curve
    acc = np.empty((6, U))
    sums = np.empty(max(6, U))
    ppen = np.zeros((U, U))  # one fleet's pair penalties and depths (the violated upper triangle, else 0)
    pdep = np.zeros((U, U))
    pv = np.zeros((U, U), dtype=np.bool_)
    row_pen = np.zeros(U)  # their row sums (numpy's sum over the last axis)
    row_dep = np.zeros(U)
    for p in range(P):
        if U > 1:
            for i in range(U):
                for j in range(i + 1, U):
                    on = pair_viol[p, i, j]
                    pv[i, j] = on
                    ppen[i, j] = (math.inf if strict else penalty + slope * pair_depth[p, i, j]) if on else 0.0
                    pdep[i, j] = pair_depth[p, i, j] if on else 0.0
            if few:
                for i in range(U):
                    rp = 0.0
                    rd = 0.0
                    for j in range(U):
                        rp += ppen[i, j]
                        rd += pdep[i, j]
                    row_pen[i] = rp
                    row_dep[i] = rd
            else:
                row_sums(ppen, U, U, row_pen)
                row_sums(pdep, U, U, row_dep)
        fleet_bits = 0
        for u in range(U):
            threat = 0.0
            limits = 0.0
            bits = 0
            for c in range(nc):
                v = viol[p, u, c]
                flags[p, u, c] = v
                pen = (math.inf if strict else penalty + slope * depth[p, u, c]) if v else 0.0
                if v:
                    bits |= 1 << c
                if in_curve[c]:
                    limits += pen
                else:
                    threat += pen
            # collision: a pair's penalty split equally between its UAVs (row u: the pairs (u, j > u);
            # column u: the pairs (i < u, u), numpy's sum over a leading axis, in order); one UAV: 0
            col = 0.0
            sdep = 0.0
            sep = False
            if U > 1:
                cpen = 0.0
                cdep = 0.0
                for i in range(U):
                    cpen += ppen[i, u]
                    cdep += pdep[i, u]
                    sep |= pv[u, i] | pv[i, u]
                col = 0.5 * (row_pen[u] + cpen)
                sdep = row_dep[u] + cdep
            if sep:
                bits |= 1 << nc
            flags[p, u, nc] = sep
            cv = curve[p, u] + limits / w3
            hgt = height[p, u] * length[p, u] / direct[u]  # (1/L0) * integral (z - mean)^2 ds
            tot = w1 * length[p, u] + w2 * hgt + w3 * cv + threat + col
            fu[0, p, u] = hgt
            fu[1, p, u] = cv
            fu[2, p, u] = threat
            fu[3, p, u] = col
            fu[4, p, u] = tot
            fu[5, p, u] = sdep
            fu[6, p, u] = max_climb[p, u] * _RAD_TO_DEG
            fu[7, p, u] = max_turn[p, u] * _RAD_TO_DEG
            acc[0, u] = length[p, u]
            acc[1, u] = hgt
            acc[2, u] = cv
            acc[3, u] = threat
            acc[4, u] = col
            acc[5, u] = curve[p, u]
            ok = bits == 0 and math.isfinite(tot)
            per_feasible[p, u] = ok
            codes[P + p * U + u] = NON_FINITE_CODE if bits == 0 and not ok else bits
            fleet_bits |= bits
        if few:
            for r in range(6):
                t = 0.0
                for u in range(U):
                    t += acc[r, u]
                sums[r] = t
        else:
            row_sums(acc, 6, U, sums)
        total = w1 * sums[0] + w2 * sums[1] + w3 * sums[2] + sums[3] + sums[4]
        for r in range(5):
            fp[r, p] = sums[r]
        fp[5, p] = total
        fp[6, p] = sums[5]
        fp[7, p] = 0.0
        fp[8, p] = 0.0
        ok = fleet_bits == 0 and math.isfinite(total)
        feasible[p] = ok
        codes[p] = NON_FINITE_CODE if fleet_bits == 0 and not ok else fleet_bits
