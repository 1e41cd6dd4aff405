"""The kernel's own transcendental function (``_kernels.exp_neg``) against libm and the exact value.

``exp_neg(e)`` = exp(-e) for the peaks of the analytic terrain (0 <= e <= PEAK_CUTOFF = 36) is a
branch-free polynomial so that the terrain loop vectorises (tests/test_cost_pinned.py says what
its rounding changes). Held here: within 1 ulp of libm's ``math.exp(-e)`` everywhere on the range,
within 1 ulp of the exact value (``fractions``-exact reference on a sample), exact at 0, and the
peak term is 0 at and beyond the cutoff.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

numba = pytest.importorskip("numba")

from uavplan_env import _kernels as K  # noqa: E402


@numba.njit(cache=False)
def _exp_neg_all(e: np.ndarray, out: np.ndarray) -> None:
    for i in range(e.shape[0]):
        out[i] = K.exp_neg(e[i])


def _ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b) / np.spacing(np.abs(b))


def _grid() -> np.ndarray:
    rng = np.random.default_rng(28)
    half = math.log(2.0) / 2
    edges = np.arange(0.0, K.PEAK_CUTOFF + half, half)  # where the reduction's k changes
    near = np.concatenate([np.nextafter(edges, -np.inf), edges, np.nextafter(edges, np.inf)])
    e = np.concatenate([rng.uniform(0.0, K.PEAK_CUTOFF, 200_000), np.linspace(0.0, K.PEAK_CUTOFF, 5_001), near])
    return np.clip(e, 0.0, K.PEAK_CUTOFF)


def test_exp_neg_is_within_one_ulp_of_libm() -> None:
    e = _grid()
    got = np.empty_like(e)
    _exp_neg_all(e, got)
    want = np.exp(-e)
    assert _ulps(got, want).max() <= 1.0
    assert np.mean(got == want) > 0.8  # mostly the same bits
    one = np.empty(1)
    _exp_neg_all(np.zeros(1), one)
    assert one[0] == 1.0


def _exact_exp_neg(e: float, terms: int = 60) -> float:
    """exp(-e) correctly rounded: exp(-e) = exp(-e/64)^64 in exact rational arithmetic (Taylor series
    of exp(-e/64), |e/64| <= 0.57, to 60 terms: remainder far below 1e-40)."""
    x = -Fraction(e) / 64
    s, t = Fraction(1), Fraction(1)
    for n in range(1, terms):
        t = t * x / n
        s += t
    return float(s**64)


def test_exp_neg_is_within_one_ulp_of_the_exact_value() -> None:
    e = np.random.default_rng(1).uniform(0.0, K.PEAK_CUTOFF, 100)
    got = np.empty_like(e)
    _exp_neg_all(e, got)
    exact = np.array([_exact_exp_neg(float(v)) for v in e])
    assert _ulps(got, exact).max() <= 1.0


@numba.njit(cache=False)
def _peak(x: float, y: float, peaks: np.ndarray) -> float:
    return K.peak_term(x, y, peaks, 0)


def test_peak_term_cuts_off_at_the_cutoff_and_matches_the_gaussian() -> None:
    peaks = np.array([[10.0, 20.0, 50.0, 1 / 4.0, 1 / 5.0]])  # x, y, h, 1/xs, 1/ys
    assert _peak(10.0, 20.0, peaks) == 50.0
    x = 10.0 + 4.0 * 3.0  # e = 9
    assert abs(_peak(x, 20.0, peaks) - 50.0 * math.exp(-9.0)) <= 2 * np.spacing(50.0 * math.exp(-9.0))
    assert _peak(10.0 + 4.0 * 6.0, 20.0, peaks) == 0.0  # e = 36: skipped (the kernel's one approximation)
    assert _peak(10.0 + 4.0 * 7.0, 20.0, peaks) == 0.0
