"""The fleet kernel's clock and separation stages give the bits of their plain algorithm.

``_kernels.clock_positions`` finds each tick's interval by the merge over the running sum of the
interval lengths and writes one 1-D array per axis; ``_kernels.separation_terms`` scans a pair's
tick intervals with the prefilter as masks for the span it does not skip, then tests that span
exactly, with the largest coordinate from the bits. Both must equal, to the bit, the algorithm
written plainly here in Python (one interval at a time, the prefilter as a branch, the reference's
order of every sum), on random fleets built to hit the degenerate cases: zero-length intervals,
UAVs standing still, UAVs that arrive at once, coincident UAVs, inactive UAVs, ties between the
ticks' arc lengths and the running sums, one or two samples per path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("numba")
from uavplan_env import _kernels as K  # noqa: E402


def _clock_plain(S: np.ndarray, L: np.ndarray, seg: np.ndarray, sync: bool, ratio: np.ndarray, act: np.ndarray):
    """Positions (U, n, 3) of the active UAVs (NaN elsewhere): the merge, one tick at a time."""
    U, n = S.shape[:2]
    pos = np.full((U, n, 3), np.nan)
    Lmax = 0.0
    for u in range(U):
        if act[u]:
            Lmax = max(Lmax, L[u] / ratio[u])
    for u in range(U):
        if not act[u]:
            continue
        Lr = Lmax * ratio[u]
        k, c0 = 0, 0.0
        for j in range(n):
            tau = j / (n - 1)
            s = tau * L[u] if sync else min(tau * Lr, L[u])
            while k < n - 2 and c0 + seg[u, k] <= s:
                c0 += seg[u, k]
                k += 1
            f = (s - c0) / seg[u, k] if seg[u, k] > 0.0 else 0.0
            f = min(max(f, 0.0), 1.0)
            for a in range(3):
                pos[u, j, a] = S[u, k, a] + f * (S[u, k + 1, a] - S[u, k, a])
    return pos


def _separation_plain(pos: np.ndarray, safe: float, act: np.ndarray, prefilter: bool):
    """(verdicts, depths) (U, U): every tick interval in order, the prefilter as a branch."""
    U, n = pos.shape[:2]
    pv, pd = np.zeros((U, U), dtype=bool), np.zeros((U, U))
    big = max([abs(float(v)) for u in range(U) if act[u] for v in pos[u].ravel()] + [0.0])
    lim = safe * (1.0 + 1e-9) + 1e-10 * big if prefilter else math.inf
    for i in range(U):
        for jj in range(i + 1, U):
            if not (act[i] and act[jj]):
                continue
            bad, dsum = False, 0.0
            for j in range(n - 1):
                r0 = [float(pos[i, j, a] - pos[jj, j, a]) for a in range(3)]
                r1 = [float(pos[i, j + 1, a] - pos[jj, j + 1, a]) for a in range(3)]
                if any((p > lim and q > lim) or (p < -lim and q < -lim) for p, q in zip(r0, r1, strict=True)):
                    continue
                d = [q - p for p, q in zip(r0, r1, strict=True)]
                dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
                w = [-p for p in r0]
                t = (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / dd if dd > 0.0 else 0.0
                t = min(max(t, 0.0), 1.0)
                q = [w[a] - t * d[a] for a in range(3)]
                d2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2]
                if d2 < safe * safe:
                    bad = True
                    dsum += safe - math.sqrt(d2)
            pv[i, jj] = bad
            pd[i, jj] = dsum / (n - 1)
    return pv, pd


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


@st.composite
def fleets(draw: st.DrawFn):
    """Samples (U, n, 3) on a coarse grid (so that intervals repeat, vanish and tie), the kernel's
    interval lengths and lengths, speed ratios, timing, active flags and the safe separation."""
    U = draw(st.integers(2, 5))
    n = draw(st.integers(2, 14))
    steps = draw(
        st.lists(st.sampled_from([0.0, 0.0, 0.5, 1.0, -1.0, 2.0, 3.0]), min_size=U * n * 3, max_size=U * n * 3)
    )
    S = np.cumsum(np.array(steps).reshape(U, n, 3), axis=1) + draw(st.sampled_from([0.0, 0.25, 1e3]))
    S *= draw(st.sampled_from([1.0, 0.1, 1 / 3, 7.3]))  # inexact scales: the interpolation rounds
    for u in range(1, U):
        kind = draw(st.sampled_from(["own", "own", "copy", "still", "reverse"]))
        if kind == "copy":  # coincident UAVs
            S[u] = S[u - 1]
        elif kind == "still":  # a UAV that never moves: every interval zero
            S[u] = S[u, :1]
        elif kind == "reverse":  # head-on along another's path
            S[u] = S[u - 1, ::-1]
    seg = np.empty((U, n - 1))
    L = np.empty(U)
    for u in range(U):
        c = 0.0
        for k in range(n - 1):
            dx, dy, dz = (float(S[u, k + 1, a] - S[u, k, a]) for a in range(3))
            seg[u, k] = math.sqrt(dx * dx + dy * dy + dz * dz)  # segment_terms' rounding
            c += seg[u, k]
        L[u] = c
    ratio = np.array(draw(st.lists(st.sampled_from([1.0, 1.0, 0.5, 0.75, 1 / 3]), min_size=U, max_size=U)))
    ratio[draw(st.integers(0, U - 1))] = 1.0
    act = np.array(draw(st.lists(st.booleans(), min_size=U, max_size=U)))
    act[: draw(st.integers(0, U))] = True
    return S, seg, L, ratio, act, draw(st.booleans()), draw(st.sampled_from([0.5, 1.0, 2.0, 5.0]))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fleets())
def test_clock_and_separation_are_the_plain_algorithm_to_the_bit(fleet) -> None:  # noqa: ANN001
    S, seg, L, ratio, act, sync, safe = fleet
    U, n = S.shape[:2]
    want = _clock_plain(S, L, seg, sync, ratio, act)
    pos = np.full(3 * U * n, np.nan)  # one block per axis: (3, U, n) flattened
    K.clock_positions(S, L, seg, sync, ratio, act, np.arange(n) / (n - 1), pos)
    assert _same_bits(np.moveaxis(pos.reshape(3, U, n), 0, -1), want)
    for prefilter in (True, False):
        pv_want, pd_want = _separation_plain(want, safe, act, prefilter)
        pv, pd = np.zeros((U, U), dtype=bool), np.zeros((U, U))
        K.separation_terms(pos, safe, act, pv, pd, np.empty(n, dtype=np.int64), prefilter)
        assert np.array_equal(pv, pv_want) and _same_bits(pd, pd_want)


def test_a_nan_coordinate_turns_the_prefilter_off() -> None:
    # the bound of the coordinates is a maximum over their bits: a NaN makes it (and the limit) NaN,
    # so that every interval gets the exact test, which a NaN offset fails: the pair stays clear
    # where it is apart, and is violated where the two UAVs meet elsewhere on the clock
    n = 5
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 0.0, 1.0, 2.0, 3.0, 40.0, 100.0, 100.0, 100.0, 100.0, np.nan])
    pos = np.concatenate([x, np.zeros(3 * n), np.zeros(3 * n)])  # x, y, z blocks of 3 UAVs
    act = np.ones(3, dtype=bool)
    for prefilter in (True, False):
        pv, pd = np.zeros((3, 3), dtype=bool), np.zeros((3, 3))
        K.separation_terms(pos, 1.0, act, pv, pd, np.empty(n, dtype=np.int64), prefilter)
        assert pv[0, 1] and not pv[0, 2] and not pv[1, 2]
        assert pd[0, 1] == 1.0  # UAVs 0 and 1 meet at the start of each of the four intervals: depth 1 each
