"""The kernel's own transcendental functions against libm and the exact value.

They are branch-free polynomials so that the loops calling them vectorise (tests/test_cost_pinned.py
says what their rounding changes):

* ``exp_neg(e)`` = exp(-e) for the peaks of the analytic terrain (0 <= e <= PEAK_CUTOFF = 36):
  within 1 ulp of libm's ``math.exp(-e)`` everywhere on the range, within 1 ulp of the exact value
  (``fractions``-exact reference on a sample), exact at 0, and the peak term is 0 at and beyond the
  cutoff;
* ``sincos(x)`` for the analytic baseline (|x| < SINCOS_MAX): within 1 ulp of libm's ``sin`` and
  ``cos``, also next to the multiples of pi/2 where the reduction cancels, exact at 0;
* ``atan_pos(t)`` for the climb depths (t >= 0): within 1 ulp of libm's ``atan`` (at the edges of
  its five intervals too, and pi/2 at inf), and ``atan_pos(a / b)`` within 1 ulp of ``atan2(a, b)``;
* the analytic baseline from them within a few ulps of its libm twin, and a sample beyond
  ``sincos``'s range scored by libm's (the kernel's terrain stage against the numpy reference).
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


@numba.njit(cache=False)
def _sincos_all(x: np.ndarray, s: np.ndarray, c: np.ndarray) -> None:
    for i in range(x.shape[0]):
        s[i], c[i] = K.sincos(x[i])


def test_sincos_is_within_one_ulp_of_libm() -> None:
    rng = np.random.default_rng(28)
    k = np.arange(-2000, 2001) * (math.pi / 2)  # where the quadrant changes and the reduction cancels
    near = (k[:, None] + np.arange(-8, 9)[None, :] * np.spacing(np.abs(k) + 1.0)[:, None]).ravel()
    x = np.concatenate(
        [
            rng.uniform(-300.0, 300.0, 300_000),
            rng.uniform(-1.0, 1.0, 50_000),
            rng.uniform(-K.SINCOS_MAX, K.SINCOS_MAX, 100_000),
            near,
            [0.0, -0.0, 5e-324, 1e-300, math.pi / 4, -math.pi / 4],
        ]
    )
    x = x[np.abs(x) < K.SINCOS_MAX]
    s, c = np.empty_like(x), np.empty_like(x)
    _sincos_all(x, s, c)
    for got, want in ((s, np.sin(x)), (c, np.cos(x))):
        tiny = np.abs(want) < 1e-300  # a zero crossing: compare absolutely
        assert _ulps(got[~tiny], want[~tiny]).max() <= 1.0
        assert np.abs(got[tiny] - want[tiny]).max(initial=0.0) <= 1e-300
        assert np.mean(got == want) > 0.9
    s0, c0 = np.empty(1), np.empty(1)
    _sincos_all(np.zeros(1), s0, c0)
    assert s0[0] == 0.0 and c0[0] == 1.0


@numba.njit(cache=False)
def _atan_all(t: np.ndarray, out: np.ndarray) -> None:
    for i in range(t.shape[0]):
        out[i] = K.atan_pos(t[i])


def test_atan_pos_is_within_one_ulp_of_libm() -> None:
    rng = np.random.default_rng(29)
    edges = np.array([0.4375, 0.6875, 1.1875, 2.4375, 2.0**-27, 2.0**66])  # where the reduction changes
    near = np.concatenate([np.nextafter(edges, 0.0), edges, np.nextafter(edges, np.inf)])
    t = np.concatenate(
        [rng.uniform(0.0, 3.0, 300_000), np.exp(rng.uniform(-60.0, 60.0, 200_000)), near, [0.0, 5e-324, 1e300]]
    )
    got = np.empty_like(t)
    _atan_all(t, got)
    want = np.arctan(t)
    assert _ulps(got[t > 0], want[t > 0]).max() <= 1.0
    assert np.mean(got == want) > 0.9
    assert got[t == 0.0].tolist() == [0.0]
    one = np.empty(1)
    _atan_all(np.array([np.inf]), one)
    assert one[0] == math.pi / 2


def test_atan_pos_of_the_ratio_is_within_one_ulp_of_atan2() -> None:
    rng = np.random.default_rng(30)
    a = np.abs(rng.normal(size=300_000)) * np.exp(rng.uniform(-8.0, 8.0, 300_000))
    b = np.abs(rng.normal(size=300_000))
    b[:10] = 0.0  # a vertical climb: pi/2
    got = np.empty_like(a)
    with np.errstate(divide="ignore"):
        _atan_all(a / b, got)  # a / 0 = inf, as the kernel's climb stage writes it
    assert _ulps(got, np.arctan2(a, b)).max() <= 1.0


@numba.njit(cache=False)
def _baselines(x: np.ndarray, y: np.ndarray, consts: np.ndarray, fast: np.ndarray, libm: np.ndarray) -> None:
    for i in range(x.shape[0]):
        fast[i] = K.terrain_analytic_sincos(x[i], y[i], consts)
        libm[i] = K.terrain_analytic(x[i], y[i], consts)


def test_the_analytic_baseline_by_sincos_is_within_a_few_ulps_of_libm() -> None:
    import uavplan_env as ue

    cs = ue.PathCost(ue.load_scenario("paper-single")).compiled
    consts = K.terrain_tables(cs)[0]
    rng = np.random.default_rng(31)
    x, y = rng.uniform(-50.0, 150.0, (2, 200_000))
    fast, libm = np.empty_like(x), np.empty_like(x)
    _baselines(x, y, consts, fast, libm)
    scale = 1.0 + np.abs(consts[1:7]).sum()  # the size of the terms summed: the rounding's scale
    assert np.abs(fast - libm).max() <= 8 * np.spacing(scale)
    assert np.mean(fast == libm) > 0.5


def test_a_sample_beyond_sincos_range_is_scored_by_libm() -> None:
    import uavplan_env as ue
    from uavplan_env.cost.path_cost import sample_terms as reference_sample_terms

    cost = ue.PathCost(ue.load_scenario("paper-single"))
    cs = cost.compiled
    n = cs.n_samples
    rng = np.random.default_rng(32)
    S = np.empty((1, 1, n, 3))
    S[0, 0, :, 0] = rng.uniform(0.0, 100.0, n)
    S[0, 0, :, 1] = rng.uniform(0.0, 100.0, n)
    S[0, 0, :, 2] = rng.uniform(-5.0, 5.0, n)  # low: every sample's height is computed
    S[0, 0, ::7, 0] = 1e9  # far outside the map and beyond sincos's range (its reduction fails there)
    consts, pinv = K.terrain_tables(cs)
    nb, bf = np.full((1, 1), np.inf), np.array([0.0, 0.0, 1.0, 1.0])  # no bound table: every height
    scratch = (np.empty(n, np.int64), *(np.empty(n + 3) for _ in range(4)))
    got = K.sample_terms(S[0, 0], *K.terrain_args(cs), consts, pinv, nb, bf, *scratch)
    height, terrain, box = reference_sample_terms(cs, S)
    want = (height, *terrain, *box)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(g, w[0, 0], rtol=1e-12)
    assert got[1] and got[3]  # the terrain and the map box violated
