"""CMA-ES (``cmaes``) and the library adapters (``pycma``, ``ngopt``).

Fidelity: a Wilcoxon rank-sum test over 20 seeds does not separate ``cmaes`` from pycma's
``CMAEvolutionStrategy`` (same population, budget, initial mean and step size, through the
``pycma`` adapter) on a 6-D rotated ellipsoid (10-D, Rosenbrock, Rastrigin, the shifted sphere and
30-D under ``-m slow``); the same test separates ``active=False`` (positive weights only,
``purecma.py``'s default) from pycma on the rotated ellipsoid (negative control). Hand-computed
first generations, the bound transform against pycma's, exact budgets with a truncated last
generation, IPOP restarts, the box, seeds and errors.
"""

from __future__ import annotations

import functools
import math
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference.ref_testfuncs import (
    BOX_HI,
    BOX_LO,
    Recorder,
    check_box_and_budget,
    check_same_seed_in_box,
    far_corner,
    ranksum_p,
)

import optimizers
from optimizers import registry
from optimizers.cmaes import CMAParameters, linquad_transform

SEEDS = 20
N = 10
_Q = np.linalg.qr(np.random.default_rng(42).standard_normal((N, N)))[0]


def shifted_sphere(X):
    return np.sum((X - 1.0) ** 2, axis=1)


@functools.cache
def _rotation(n):
    return _Q if n == N else np.linalg.qr(np.random.default_rng(42).standard_normal((n, n)))[0]


def rotated_ellipsoid(X):
    """Ellipsoid with condition 1e6 in a random rotation (non-separable), optimum at x = 1."""
    n = X.shape[1]
    Y = (X - 1.0) @ _rotation(n).T
    return np.sum(Y**2 * 1e6 ** (np.arange(n) / (n - 1)), axis=1)


def rosenbrock(X):
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (X[:, :-1] - 1.0) ** 2, axis=1)


def rastrigin(X):
    return np.sum(X**2 - 10.0 * np.cos(2.0 * np.pi * X) + 10.0, axis=1)


def finals(algorithm, f, half, dim, budget, seed0=0, **params):
    return np.array(
        [
            optimizers.minimize(
                f, -half, half, dim=dim, algorithm=algorithm, max_iter=10**6, max_evals=budget, seed=seed0 + s, **params
            ).fun
            for s in range(SEEDS)
        ]
    )


@functools.cache
def pycma_finals(f, half, dim, budget):
    """pycma's final values (seeds 1000..1019), shared by the tests that compare with them."""
    pytest.importorskip("cma")
    return finals("pycma", f, half, dim, budget, seed0=1000)


# ----------------------------------------------------------------------------- parameters
def test_default_parameters_are_the_tutorials():
    p = CMAParameters.default(10, 10)
    assert p.mu == 5
    raw = math.log(5.5) - np.log(np.arange(1, 11))
    np.testing.assert_allclose(p.weights[:5], raw[:5] / raw[:5].sum())
    assert p.weights[:5].sum() == pytest.approx(1.0)
    assert p.mueff == pytest.approx(3.1672992814107)
    # hand-computed from the tutorial's Table 1 with mu_eff = 3.16730
    assert p.cs == pytest.approx(5.16730 / 18.16730, rel=1e-5)
    assert p.cc == pytest.approx((4 + 0.316730) / (14 + 0.633460), rel=1e-5)
    assert p.c1 == pytest.approx(2 / (11.3**2 + 3.16730), rel=1e-5)
    assert p.cmu == pytest.approx(2 * (3.16730 - 2 + 1 / 3.16730) / (144 + 3.16730), rel=1e-5)
    assert p.damps == pytest.approx(1 + p.cs)  # sqrt((mu_eff - 1)/(n + 1)) < 1
    neg = p.weights[5:]
    assert np.all(neg < 0) and np.all(np.diff(neg) < 0)
    alpha = min(
        1 + p.c1 / p.cmu,
        1 + 2 * (raw[5:].sum() ** 2 / (raw[5:] ** 2).sum()) / (p.mueff + 2),
        (1 - p.c1 - p.cmu) / (10 * p.cmu),
    )
    assert -neg.sum() == pytest.approx(alpha)
    assert np.all(CMAParameters.default(10, 10, active=False).weights[5:] == 0)
    assert optimizers.create("cmaes", -1, 1, dim=10).pop_size == 10 == 4 + math.floor(3 * math.log(10))


def test_parameters_shared_with_pycma_agree():
    cma = pytest.importorskip("cma")
    for n in (2, 10, 90):
        es = cma.CMAEvolutionStrategy(n * [0.5], 0.3, {"verbose": -9, "bounds": [0, 1], "seed": 1})
        p = CMAParameters.default(n, es.popsize)
        assert es.popsize == optimizers.get("cmaes").default_pop_size(n) == p.lam
        assert es.sp.weights.mu == p.mu
        np.testing.assert_allclose(es.sp.weights.positive_weights, p.weights[: p.mu])
        assert es.sp.weights.mueff == pytest.approx(p.mueff)
        assert es.sp.c1 == pytest.approx(p.c1) and es.sp.cc == pytest.approx(p.cc)


def test_bound_transform_is_pycmas():
    tr = pytest.importorskip("cma.transformations")
    rng = np.random.default_rng(0)
    for lb, ub in ((0.0, 1.0), (-5.0, 10.0), (-100.0, 100.0), (3.0, 3.5), (-1e-3, 1e-3)):
        tf = tr.BoxConstraintsLinQuadTransformation([[lb, ub]] * 6)
        G = lb + (ub - lb) * rng.standard_normal((300, 6)) * rng.choice([0.1, 1.0, 10.0, 1e4], (300, 6))
        ref = np.array([tf(g.copy()) for g in G])
        ours = linquad_transform(G, lb, ub)
        np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-12 * (ub - lb))
        assert np.all(ours >= lb) and np.all(ours <= ub)
    inner = np.linspace(0.05, 0.95, 11)[None]
    np.testing.assert_array_equal(linquad_transform(inner), inner)  # identity inside the margins


def test_unit_box_with_box_margins_is_pycmas_transform_on_the_callers_box():
    """margins="box": the unit-box transform with :func:`box_margins` is pycma's BoundTransform of
    the original box, rescaled (pycma's margins are not scale invariant: 2.5 % of [-5, 5], 5 % of [0, 1])."""
    tr = pytest.importorskip("cma.transformations")
    from optimizers.cmaes import box_margins

    assert box_margins(np.full(3, -5.0), np.full(3, 5.0)) == (0.025, 0.025)
    assert box_margins(np.zeros(2), np.ones(2)) == (0.05, 0.05)
    rng = np.random.default_rng(1)
    lo, hi = np.array([-5.0, 0.0, 10.0]), np.array([5.0, 1.0, 200.0])
    tf = tr.BoxConstraintsLinQuadTransformation([[a, b] for a, b in zip(lo, hi, strict=True)])
    U = rng.standard_normal((400, 3)) * rng.choice([0.1, 0.5, 3.0], (400, 3)) + 0.5
    ref = np.array([tf(lo + u * (hi - lo)) for u in U])
    ours = lo + linquad_transform(U, margins=box_margins(lo, hi)) * (hi - lo)
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-9)


def test_blas_pin_restores_the_thread_count():
    threadpoolctl = pytest.importorskip("threadpoolctl")
    from optimizers.cmaes import BlasPin

    def counts():
        return [i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]

    before = counts()
    pin = BlasPin()
    pin.pin()
    assert all(n == 1 for n in counts())
    pin.unpin()
    assert counts() == before
    opt = optimizers.create("cmaes", -1.0, 1.0, dim=4, max_evals=300, seed=0)
    seen = []
    while not opt.done:  # the objective runs with the caller's threads, not the pinned one
        seen.append(counts())
        opt.tell(np.sum(opt.ask() ** 2, axis=1))
    assert all(c == before for c in seen) and counts() == before


def test_margins_option_is_checked_and_unit_is_the_old_handling():
    for name in ("cmaes", "pycma"):
        if name == "pycma":
            pytest.importorskip("cma")
        with pytest.raises(ValueError, match="margins must be 'box'"):
            optimizers.create(name, -5.0, 5.0, dim=3, margins="wide")
    # on the unit box both settings are the same run
    a = optimizers.minimize(rosenbrock, 0.0, 1.0, dim=4, algorithm="cmaes", max_evals=600, seed=3)
    b = optimizers.minimize(rosenbrock, 0.0, 1.0, dim=4, algorithm="cmaes", max_evals=600, seed=3, margins="unit")
    assert a.fun == b.fun and np.array_equal(a.history, b.history)
    c = optimizers.minimize(rosenbrock, -5.0, 5.0, dim=4, algorithm="cmaes", max_evals=600, seed=3, margins="unit")
    d = optimizers.minimize(rosenbrock, -5.0, 5.0, dim=4, algorithm="cmaes", max_evals=600, seed=3)
    assert c.fun != d.fun


def test_first_two_generations_by_hand():
    """With a small sigma0 every candidate stays in the transform's identity region, so the
    candidates show the tutorial's update: m1 = m0 + sigma0 y_w, sigma1 from CSA, BD = I (the
    lazy eigendecomposition waits more than one generation at n = 5)."""
    lo, hi = np.array([-2.0, 0.0, 1.0, -1.0, 10.0]), np.array([2.0, 1.0, 5.0, 3.0, 20.0])
    n, seed, s0 = 5, 11, 0.01
    opt = optimizers.create("cmaes", lo, hi, seed=seed, max_iter=5, sigma0=s0)
    p = CMAParameters.default(n, opt.pop_size)
    assert p.lam == 8 and p.lazy_gap_evals > 8
    rng = np.random.default_rng(seed)
    Z1 = rng.standard_normal((8, n))
    X1 = opt.ask()
    np.testing.assert_allclose(X1, lo + (0.5 + s0 * Z1) * (hi - lo), rtol=1e-13)
    f = far_corner(X1)
    opt.tell(f)
    order = np.argsort(f)
    z_w = p.weights[: p.mu] @ Z1[order[: p.mu]]
    m1 = 0.5 + s0 * z_w
    ps = math.sqrt(p.cs * (2 - p.cs) * p.mueff) * z_w
    s1 = s0 * math.exp(min(1.0, p.cs / p.damps * (np.linalg.norm(ps) / p.chi_n - 1)))
    Z2 = rng.standard_normal((8, n))
    np.testing.assert_allclose(opt.ask(), lo + (m1 + s1 * Z2) * (hi - lo), rtol=1e-12)


def test_eigendecomposition_is_lazy(monkeypatch):
    calls = []
    eigh = np.linalg.eigh
    monkeypatch.setattr(np.linalg, "eigh", lambda A: calls.append(1) or eigh(A))
    opt = optimizers.create("cmaes", -5.0, 5.0, dim=40, max_iter=200, seed=0)
    while not opt.done:
        opt.tell(rotated_ellipsoid(opt.ask()))
    p = CMAParameters.default(40, opt.pop_size)
    gap_generations = p.lazy_gap_evals / p.lam  # about 3.4 at n = 40
    assert 200 / (gap_generations + 1) - 2 <= len(calls) <= 200 / gap_generations + 1


# ----------------------------------------------------------------------------- fidelity
# The default suite's check is the 6-D rotated ellipsoid at 1,000 evaluations (about half the time of the
# 10-D one, pycma's per-generation Python being most of it): p = 0.69 against pycma there, and the negative
# control is separated at p = 9e-5 (at 10-D: 0.71 and 0.002). The 10-D runs are under -m slow.
ELLIPSOID_FAST = (rotated_ellipsoid, 5.0, 6, 1000)


@pytest.mark.parametrize(
    "f, half, dim, budget",
    [
        ELLIPSOID_FAST,
        # 30-40 s each on 2 cores: under -m slow, with the 30-D runs
        pytest.param(rotated_ellipsoid, 5.0, N, 2500, marks=pytest.mark.slow),
        pytest.param(rosenbrock, 5.0, N, 2500, marks=pytest.mark.slow),
        pytest.param(rastrigin, 5.12, N, 3000, marks=pytest.mark.slow),
    ],
    ids=["rotated_ellipsoid-6", "rotated_ellipsoid", "rosenbrock", "rastrigin"],
)
def test_rank_sum_does_not_separate_cmaes_from_pycma(f, half, dim, budget):
    ref = pycma_finals(f, half, dim, budget)
    ours = finals("cmaes", f, half, dim, budget)
    assert ranksum_p(ours, ref) > 0.01, (np.median(ours), np.median(ref))


@pytest.mark.parametrize(
    "f, half, dim, budget",
    [ELLIPSOID_FAST, pytest.param(rotated_ellipsoid, 5.0, N, 2500, marks=pytest.mark.slow)],
    ids=["rotated_ellipsoid-6", "rotated_ellipsoid"],
)
def test_negative_control_positive_weights_only_is_separated(f, half, dim, budget):
    """``active=False`` (no negative weights) learns the rotated ellipsoid's covariance more
    slowly: the same test tells it from pycma (whose default is active CMA)."""
    ref = pycma_finals(f, half, dim, budget)
    ours = finals("cmaes", f, half, dim, budget, active=False)
    assert ranksum_p(ours, ref) < 0.01 and np.median(ours) > np.median(ref)


@pytest.mark.slow
def test_sphere_shows_no_difference_from_pycmas_retuned_step_size_constants(monkeypatch):
    """pycma 4.x retuned CSA (``c_s = (mu_eff + 2)/(n + mu_eff + 3)`` and its own damping) against
    the tutorial's ``(n + mu_eff + 5)`` and ``d_s``. Since ``cmaes`` took pycma's bound margins that
    no longer shows on the shifted 10-D sphere at 600 evaluations (scripts/cmaes_sphere_csa.py, the
    20-seed row here): medians 0.0102 (cmaes) vs 0.0049 (pycma), p = 0.094, and 0.0071 vs 0.0063
    (p = 0.43) over 100 seeds; pycma with the tutorial's two constants (0.0085) is not separated
    from either. The rank-sum test separates none of the three (p > 0.01)."""
    sa = pytest.importorskip("cma.sigma_adaptation")
    ours = finals("cmaes", shifted_sphere, 5.0, N, 600)
    ref = finals("pycma", shifted_sphere, 5.0, N, 600, seed0=1000)
    assert ranksum_p(ours, ref) > 0.01, (np.median(ours), np.median(ref))
    p = CMAParameters.default(N, 10)
    monkeypatch.setattr(sa, "_CSA_cs", p.cs)
    monkeypatch.setattr(sa, "_CSA_damps", p.damps)
    tutorial_ref = finals("pycma", shifted_sphere, 5.0, N, 600, seed0=1000)
    assert ranksum_p(ours, tutorial_ref) > 0.01 and ranksum_p(ref, tutorial_ref) > 0.01


@pytest.mark.slow
@pytest.mark.parametrize(
    "f, half, dim, budget",
    [(rotated_ellipsoid, 5.0, 30, 15000), (rosenbrock, 5.0, 30, 15000), (rastrigin, 5.12, 30, 15000)],
    ids=["rotated_ellipsoid-30", "rosenbrock-30", "rastrigin-30"],
)
def test_rank_sum_does_not_separate_cmaes_from_pycma_slow(f, half, dim, budget):
    pytest.importorskip("cma")
    ref = pycma_finals(f, half, dim, budget)
    ours = finals("cmaes", f, half, dim, budget)
    assert ranksum_p(ours, ref) > 0.01, (np.median(ours), np.median(ref))


# ----------------------------------------------------------------------------- budgets, restarts
CMA_NAMES = ["cmaes", "pycma", "ngopt"]


def _need(name):
    if name in registry.OPTIONAL:
        pytest.importorskip(registry.OPTIONAL[name][1])


@pytest.mark.parametrize("name", CMA_NAMES)
def test_every_row_is_tallied_and_the_last_generation_truncated(name):
    _need(name)
    rec = Recorder(rosenbrock)
    res = optimizers.minimize(rec, -5.0, 5.0, dim=6, algorithm=name, pop_size=10, max_iter=10**6, max_evals=137, seed=4)
    sizes = [len(b) for b in rec.batches]
    assert sizes == [10] * 13 + [7]
    assert res.nfev == sum(sizes) == 137 and res.message == "evaluation budget spent"
    assert res.fun == pytest.approx(float(np.min(rosenbrock(rec.all_points))))
    assert res.nit == len(res.history) == 14


@pytest.mark.parametrize("name", ["cmaes", "pycma"])
def test_ipop_restarts_double_the_population_and_keep_the_budget(name):
    _need(name)
    rec = Recorder(rastrigin)
    opt = optimizers.create(name, -5.12, 5.12, dim=3, max_iter=10**6, max_evals=20000, seed=2, restarts=3)
    while not opt.done:
        X = opt.ask()
        opt.tell(rec(X))
    log = opt.restart_log
    assert [r["pop_size"] for r in log] == [7, 14, 28, 56]
    assert all(r["reason"] for r in log), log  # every run ended on a criterion, not the budget
    assert opt.nfev == sum(r["evaluations"] for r in log) == len(rec.all_points) <= 20000
    assert "after 3 restart(s)" in opt.stop_reason
    # the first run is the run without restarts (same stream), so restarts can only improve
    single = optimizers.minimize(rastrigin, -5.12, 5.12, dim=3, algorithm=name, max_iter=10**6, max_evals=20000, seed=2)
    assert single.nfev == log[0]["evaluations"] and opt.best_f <= single.fun


@pytest.mark.parametrize("name", ["cmaes", "pycma"])
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_box_budget_and_best_for_random_boxes_sizes_and_nan_regions(name, data):
    _need(name)
    restarts = data.draw(st.integers(0, 2), label="restarts")
    check_box_and_budget(name, data, min_pop=2, min_dim=2 if name == "pycma" else 1, restarts=restarts)


def test_restart_budget_binds_mid_run():
    rec = Recorder(rastrigin)
    res = optimizers.minimize(
        rec, -5.12, 5.12, dim=3, algorithm="cmaes", max_iter=10**6, max_evals=1500, seed=2, restarts=9
    )
    assert res.nfev == len(rec.all_points) == 1500 and res.message == "evaluation budget spent"


@pytest.mark.parametrize("name", CMA_NAMES)
def test_same_seed_same_numbers_and_inside_the_box(name):
    _need(name)
    res, rec = check_same_seed_in_box(name, 8, 10 if name == "ngopt" else 40, 5)  # ngopt: surrogate fits
    assert len(rec.all_points) == res.nfev
    other = optimizers.minimize(far_corner, BOX_LO, BOX_HI, algorithm=name, pop_size=8, max_iter=res.nit, seed=6)
    assert other.fun != res.fun


def test_restarts_same_seed_same_numbers_and_box():
    res, _ = check_same_seed_in_box("cmaes", None, 400, 3, restarts=2, x0="random")
    assert res.nit <= 400


def test_x0_and_sigma0_set_the_first_generation():
    x0 = np.array([-4.0, 0.2, 2.5, 9.0])
    opt = optimizers.create("cmaes", BOX_LO, BOX_HI, seed=1, x0=x0, sigma0=1e-3)
    X = opt.ask()
    np.testing.assert_allclose(X.mean(axis=0), x0, atol=0.01 * np.max(BOX_HI - BOX_LO))
    pytest.importorskip("cma")
    X = optimizers.create("pycma", BOX_LO, BOX_HI, seed=1, x0=x0, sigma0=1e-3).ask()
    np.testing.assert_allclose(X.mean(axis=0), x0, atol=0.01 * np.max(BOX_HI - BOX_LO))


def test_pycma_leaves_numpy_global_state_alone():
    pytest.importorskip("cma")
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    optimizers.minimize(rosenbrock, -5.0, 5.0, dim=4, algorithm="pycma", max_iter=20, seed=0)
    assert np.array_equal(np.random.get_state()[1], before)


def test_ngopt_runs_cma_on_a_planning_sized_problem():
    pytest.importorskip("nevergrad")
    opt = optimizers.create("ngopt", 0.0, 1.0, dim=90, pop_size=30, max_iter=500, seed=0)
    assert opt.budget == 15000 and opt.ask().shape == (30, 90)
    assert opt.selected == "CMA"


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize("name", ["cmaes", "pycma"])
def test_bad_options_raise_one_clear_error(name):
    _need(name)
    with pytest.raises(TypeError, match=rf"{name}: unknown parameter\(s\) \['popsize'\]; allowed: .*sigma0"):
        optimizers.create(name, -1.0, 1.0, dim=3, popsize=10)
    for key, bad in (
        ("sigma0", 0.0),
        ("sigma0", -1.0),
        ("sigma0", np.inf),
        ("sigma0", "big"),
        ("restarts", -1),
        ("restarts", 1.5),
        ("incpopsize", 1.0),
        ("x0", [0.0, 0.0]),
        ("x0", [5.0, 0.0, 0.0]),
        ("x0", "centre"),
    ):
        with pytest.raises(ValueError, match=rf"{name}: {key} must be"):
            optimizers.create(name, -1.0, 1.0, dim=3, **{key: bad})
    with pytest.raises(ValueError, match=rf"{name}: pop_size must be >= 2"):
        optimizers.create(name, -1.0, 1.0, dim=3, pop_size=1)
    if name == "pycma":
        with pytest.raises(ValueError, match=r"pycma: dim must be >= 2"):
            optimizers.create(name, -1.0, 1.0, dim=1)
    else:
        assert optimizers.minimize(shifted_sphere, -2.0, 2.0, dim=1, algorithm=name, max_iter=50).fun < 1e-6


def test_ngopt_takes_no_options():
    pytest.importorskip("nevergrad")
    with pytest.raises(TypeError, match=r"ngopt: unknown parameter\(s\) \['sigma0'\]; allowed: none"):
        optimizers.create("ngopt", -1.0, 1.0, dim=3, sigma0=0.3)


@pytest.mark.parametrize("name, library, extra", [("pycma", "cma", "cma"), ("ngopt", "nevergrad", "nevergrad")])
def test_missing_library_gives_one_error_naming_the_extra(name, library, extra, monkeypatch):
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda mod, *a: None if mod == library else find_spec(mod, *a))
    assert name not in optimizers.available() and "cmaes" in optimizers.available()
    message = rf"algorithm '{name}' needs the optional library '{library}', .*pip install 'uavplan\[{extra}\]'"
    with pytest.raises(optimizers.MissingLibraryError, match=message):
        optimizers.create(name, -1.0, 1.0, dim=2)
    with pytest.raises(ImportError, match=message):
        optimizers.minimize(rosenbrock, -1.0, 1.0, dim=2, algorithm=name)
    # the library vanishing after the listing (a broken install) gives the same error at construction
    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    monkeypatch.setitem(sys.modules, library, None)
    with pytest.raises(optimizers.MissingLibraryError, match=message):
        optimizers.create(name, -1.0, 1.0, dim=2)
