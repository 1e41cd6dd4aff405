"""Budgets drive the schedule: ``max_evals`` without ``max_iter`` is spent whole, by every algorithm.

Also: ``history_nfev`` counts evaluations per iteration, ``stop`` names the limit that ended a run,
the closed-form run counts of :mod:`optimizers.budget` equal counted runs, an explicit
``max_iter`` behaves as before, and a run where nothing is finite still returns a point.
"""

from __future__ import annotations

import numpy as np
import pytest

import optimizers
from optimizers import budget as ob
from optimizers.registry import OPTIONAL

PAPER = ["sdscho", "scho", "mscho", "pso", "woa", "aoa", "saoa", "maoa"]
# NGOpt's low-dimensional portfolios cost ~100 s per 20,000 evaluations in 10-D and ~50 s per 777 in
# 7-D, pycma ~20 s per 20,000 in 10-D: those run under -m slow
ALL_FAST = PAPER + ["cmaes", "pycma", pytest.param("ngopt", marks=pytest.mark.slow)]
ALL_10D = PAPER + ["cmaes", "pycma", "ngopt"]
_SLOW_10D = {("pycma", 20_000), ("ngopt", 20_000), ("ngopt", 777)}


def _need(name: str) -> None:
    if name in OPTIONAL:
        pytest.importorskip(OPTIONAL[name][1])


def _sphere_off_centre(X: np.ndarray) -> np.ndarray:
    return ((X - 1.3) ** 2).sum(axis=1)


class Counter:
    """The objective, counting rows and recording each call's size."""

    def __init__(self) -> None:
        self.calls: list[int] = []

    def __call__(self, X: np.ndarray) -> np.ndarray:
        self.calls.append(len(X))
        return _sphere_off_centre(X)


def _check_history_nfev(res, calls: list[int]) -> None:
    cum = np.cumsum(calls)
    assert len(res.history_nfev) == len(res.history) == res.nit
    assert res.history_nfev.dtype.kind == "i"
    assert np.all(np.diff(res.history_nfev) > 0) and res.history_nfev[-1] <= res.nfev
    assert set(res.history_nfev.tolist()) <= set(cum.tolist())  # every iteration ends after some batch
    if res.stop == "max_evals":  # the history ends at the final nfev (sdscho's stopped at 750 of 777)
        assert res.history_nfev[-1] == res.nfev


@pytest.mark.parametrize(
    "name, budget",
    [
        pytest.param(n, b, marks=pytest.mark.slow) if (n, b) in _SLOW_10D else (n, b)
        for n in ALL_10D
        for b in (20_000, 777)
    ],
)
def test_max_evals_alone_is_spent_whole_in_10d(name, budget):
    _need(name)
    f = Counter()
    res = optimizers.minimize(f, -5.0, 5.0, dim=10, algorithm=name, max_evals=budget, seed=3)
    assert res.nfev == sum(f.calls) == budget
    assert res.stop == "max_evals" and res.message == "evaluation budget spent"
    _check_history_nfev(res, f.calls)


@pytest.mark.parametrize("name", ALL_FAST)
def test_max_evals_alone_small_budget_every_algorithm(name):
    _need(name)
    f = Counter()
    res = optimizers.minimize(f, -5.0, 5.0, dim=7, algorithm=name, max_evals=777, seed=0)
    assert res.nfev == sum(f.calls) == 777 and res.stop == "max_evals"
    _check_history_nfev(res, f.calls)


@pytest.mark.parametrize("name", PAPER)
@pytest.mark.parametrize("pop", [1, 7, 30])
def test_closed_form_run_counts_equal_counted_runs(name, pop):
    """``run_evaluations`` (what the horizon is computed from) is what a complete run spends."""
    for t in (1, 2, 5, 13):
        f = Counter()
        res = optimizers.minimize(f, -1.0, 1.0, dim=3, algorithm=name, pop_size=pop, max_iter=t, seed=1)
        assert res.nit == t and res.stop == "max_iter"
        assert ob.run_evaluations(name, t, pop) == res.nfev == sum(f.calls)
        assert res.history_nfev[-1] == res.nfev


def test_sdscho_schedule_uses_its_extra_evaluations():
    # N + 3N(T - 1) >= B: B = 20,000, N = 30 -> T = 223 (30 + 3*30*222 = 20,010); strategies off: N T
    assert ob.budget_max_iter("sdscho", 20_000, 30) == 223
    assert ob.run_evaluations("sdscho", 223, 30) == 20_010 and ob.run_evaluations("sdscho", 222, 30) == 19_920
    assert ob.budget_max_iter("sdscho", 20_000, 30, segment_guidance=False) == 1 + 333  # 30 + 60 * 333 = 20,010
    assert ob.budget_max_iter("scho", 20_000, 30) == 667 and ob.budget_max_iter("pso", 777, 30) == 26
    assert ob.budget_max_iter("aoa", 20_000, 30) == 666  # 30 (1 + 666) = 20,010
    assert ob.budget_max_iter("maoa", 20_000, 30) == 333  # 30 (1 + 2 * 333) = 20,010
    assert ob.budget_max_iter("cmaes", 20_000, 30) is None and ob.matched_max_iter("cmaes", 500, 10) == 500
    opt = optimizers.create("sdscho", -5.0, 5.0, dim=10, max_evals=20_000, seed=0)
    assert opt.max_iter == 223 and not opt.max_iter_given and opt.budget_driven


def test_schedule_reaches_its_end_with_the_budget():
    """PSO's inertia and SCHO's phases follow the derived horizon: the same run as max_iter = T."""
    for name in ("pso", "scho", "sdscho", "woa", "aoa"):
        t = ob.budget_max_iter(name, 1500, 30)
        a = optimizers.minimize(_sphere_off_centre, -5.0, 5.0, dim=4, algorithm=name, max_evals=1500, seed=9)
        b = optimizers.minimize(
            _sphere_off_centre, -5.0, 5.0, dim=4, algorithm=name, max_evals=1500, max_iter=t, seed=9
        )
        assert a.fun == b.fun and np.array_equal(a.history, b.history) and a.nfev == 1500


def test_matched_and_budget_horizons_bracket_the_budget():
    for name in PAPER:
        for b in (29, 30, 31, 3000, 20_000):
            lo, hi = ob.matched_max_iter(name, b, 30), ob.budget_max_iter(name, b, 30)
            assert ob.run_evaluations(name, hi, 30) >= b
            assert hi == 1 or ob.run_evaluations(name, hi - 1, 30) < b
            assert lo == 1 or ob.run_evaluations(name, lo, 30) <= b < ob.run_evaluations(name, lo + 1, 30)
    with pytest.raises(ValueError, match="budget must be an integer >= 1"):
        ob.budget_max_iter("pso", 0, 30)
    with pytest.raises(TypeError, match="unknown parameter"):
        ob.budget_max_iter("pso", 10, 30, bogus=1)


@pytest.mark.parametrize("name, budget", [("cmaes", 20_000), ("pycma", 6_000)])
def test_cma_restarts_until_the_budget_is_spent(name, budget):
    """IPOP without a max_iter: restarts (doubling the population) until max_evals, unless told otherwise."""
    _need(name)
    opt = optimizers.create(name, -5.12, 5.12, dim=3, max_evals=budget, seed=2)
    f = Counter()
    while not opt.done:
        opt.tell(f(opt.ask()))
    assert opt.nfev == budget and opt.stop == "max_evals" and len(opt.restart_log) >= 3
    sizes = [r["pop_size"] for r in opt.restart_log]
    assert sizes == [7 * 2**k for k in range(len(sizes))]
    assert sum(r["evaluations"] for r in opt.restart_log) == budget
    # told otherwise: restarts=1 ends on the criterion after one restart, below the budget
    told = optimizers.minimize(f, -5.12, 5.12, dim=3, algorithm=name, max_evals=budget, seed=2, restarts=1)
    assert told.stop == "criterion" and told.nfev < budget and "after 1 restart(s)" in told.message
    # with an explicit max_iter the old behaviour: no restarts
    old = optimizers.create(name, -5.12, 5.12, dim=3, max_iter=10**6, max_evals=budget, seed=2)
    while not old.done:
        old.tell(f(old.ask()))
    assert len(old.restart_log) == 1 and old.stop == "criterion"


def test_stop_names_the_limit():
    r = optimizers.minimize(_sphere_off_centre, -1.0, 1.0, dim=2, algorithm="pso", max_iter=5, seed=0)
    assert r.stop == "max_iter" and r.message == "iteration limit reached" and r.nfev == 150
    r = optimizers.minimize(_sphere_off_centre, -1.0, 1.0, dim=2, algorithm="pso", seed=0)
    assert r.stop == "max_iter" and r.nit == 500 and "default max_iter=500" in r.message
    r = optimizers.minimize(_sphere_off_centre, -1.0, 1.0, dim=2, algorithm="pso", max_iter=50, max_evals=100)
    assert r.stop == "max_evals" and r.nfev == 100
    r = optimizers.minimize(
        _sphere_off_centre, -1.0, 1.0, dim=2, algorithm="pso", max_evals=900, callback=lambda o: o.nit == 3
    )
    assert r.stop == "callback" and r.nit == 3


@pytest.mark.parametrize("name", ALL_FAST)
def test_nothing_finite_returns_the_first_candidate(name):
    _need(name)
    first: list[np.ndarray] = []

    def nan(X: np.ndarray) -> np.ndarray:
        if not first:
            first.append(X[0].copy())
        return np.full(len(X), np.nan)

    res = optimizers.minimize(nan, -2.0, 3.0, dim=4, algorithm=name, max_evals=60, seed=0)
    assert res.x is not None and np.array_equal(res.x, first[0])
    assert res.fun == np.inf and not res.success and res.nfev == 60
    assert "no finite objective value in 60 evaluations" in res.message
    # one finite value later replaces it
    calls = [0]

    def late(X: np.ndarray) -> np.ndarray:
        calls[0] += 1
        f = np.full(len(X), np.inf)
        if calls[0] == 2:
            f[-1] = 5.0
        return f

    res = optimizers.minimize(late, -2.0, 3.0, dim=4, algorithm=name, max_evals=60, seed=0)
    assert res.fun == 5.0 and res.success and "no finite" not in res.message
