"""Warm starts: ``init`` (k, dim) in the ask/tell core and ``x0``/``init`` in ``minimize``, for every
algorithm (the paper's eight, ``cmaes`` and the installed adapters)."""

from __future__ import annotations

import numpy as np
import pytest

import optimizers
from optimizers.errors import ArgumentError, OptimizerError
from optimizers.registry import OPTIONAL

NAMES = ["sdscho", "scho", "mscho", "pso", "woa", "aoa", "saoa", "maoa", "cmaes", "pycma", "ngopt"]
# NGOpt's low-dimensional portfolios fit surrogates at every ask (seconds per run): its repeats run under -m slow
HEAVY = NAMES[:-1] + [pytest.param("ngopt", marks=pytest.mark.slow)]
LOWER = np.array([-5.0, 0.0, 10.0, -2.0])
UPPER = np.array([5.0, 1.0, 20.0, 2.0])
OPTIMUM = np.array([3.1, 0.77, 12.5, -1.3])  # off-centre, off every algorithm's symmetric points


def _need(name: str) -> None:
    if name in OPTIONAL:
        pytest.importorskip(OPTIONAL[name][1])


def _sphere(X):
    return (((X - OPTIMUM) / (UPPER - LOWER)) ** 2).sum(axis=1)


def _run(name, seed=3, **kw):
    return optimizers.minimize(_sphere, LOWER, UPPER, algorithm=name, pop_size=8, max_evals=240, seed=seed, **kw)


@pytest.mark.parametrize("name", NAMES)
def test_a_start_at_the_optimum_is_kept(name):
    _need(name)
    res = optimizers.minimize(_sphere, LOWER, UPPER, algorithm=name, pop_size=8, max_evals=48, seed=3, x0=OPTIMUM)
    assert res.fun == 0.0  # the start is evaluated, and nothing is better than the optimum
    np.testing.assert_array_equal(res.x, OPTIMUM)


@pytest.mark.parametrize("name", HEAVY)
def test_best_is_never_worse_than_the_start_and_the_start_is_the_first_candidate(name):
    _need(name)
    start = np.array([-4.0, 0.1, 19.0, 1.9])  # far from the optimum: the run must improve on it
    opt = optimizers.create(name, LOWER, UPPER, pop_size=8, max_evals=240, seed=5, init=start)
    X = opt.ask()
    np.testing.assert_array_equal(X[0], start)
    while not opt.done:
        opt.tell(_sphere(X))
        if opt.done:
            break
        X = opt.ask()
    assert opt.best_f <= _sphere(start[None])[0]


@pytest.mark.parametrize("name", HEAVY)
def test_same_seed_and_start_same_run(name):
    _need(name)
    init = np.array([[1.0, 0.5, 15.0, 0.0], [-1.0, 0.2, 11.0, 1.0]])
    a, b = _run(name, init=init), _run(name, init=init)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.nfev == b.nfev <= 240


@pytest.mark.parametrize("name", ["sdscho", "scho", "mscho", "pso", "woa", "aoa", "saoa", "maoa"])
def test_init_replaces_the_first_rows_of_the_algorithms_own_population(name):
    """The rest of the first population is the algorithm's own draw: the same numbers as a cold run."""
    init = np.array([[1.0, 0.5, 15.0, 0.0], [-1.0, 0.2, 11.0, 1.0]])
    cold = optimizers.create(name, LOWER, UPPER, pop_size=8, max_iter=5, seed=11).ask()
    warm = optimizers.create(name, LOWER, UPPER, pop_size=8, max_iter=5, seed=11, init=init).ask()
    np.testing.assert_array_equal(warm[:2], init)
    np.testing.assert_array_equal(warm[2:], cold[2:])


def test_cmaes_warm_start_mean_and_restart_rule():
    start = np.array([2.0, 0.6, 13.0, -1.0])
    opt = optimizers.create("cmaes", LOWER, UPPER, pop_size=6, max_evals=500, seed=2, init=start, sigma0=1e-3)
    first = opt.ask()
    np.testing.assert_array_equal(first, start[None])  # the start alone, evaluated before generation 1
    opt.tell(_sphere(first))
    assert opt.nit == 0 and opt.nfev == 1
    gen = opt.ask()  # generation 1 sampled around the start with the given sigma0
    assert gen.shape == (6, 4)
    np.testing.assert_allclose(gen.mean(axis=0), start, atol=0.01 * np.max(UPPER - LOWER))


def test_minimize_x0_and_init_stack_and_without_a_start_nothing_changes():
    cold = _run("pso")
    again = optimizers.minimize(_sphere, LOWER, UPPER, algorithm="pso", pop_size=8, max_evals=240, seed=3, init=None)
    np.testing.assert_array_equal(cold.history, again.history)
    rows = np.array([[1.0, 0.5, 15.0, 0.0]])
    opt = optimizers.create("pso", LOWER, UPPER, pop_size=8, seed=0, init=np.vstack([OPTIMUM, rows]))
    res = _run("pso", seed=0, x0=OPTIMUM, init=rows)
    assert res.fun == 0.0 and opt.ask()[1].tolist() == rows[0].tolist()


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"init": np.zeros((2, 3))}, r"init must be a \(4,\) point or a \(k, 4\) array"),
        ({"init": np.full((9, 4), 0.5) + [0, 0, 10, 0]}, r"init has 9 rows; allowed: at most pop_size = 8"),
        ({"init": [[np.nan, 0.5, 15.0, 0.0]]}, r"init must be finite; row 0, coordinate 0"),
        ({"init": [[0.0, 0.5, 25.0, 0.0]]}, r"init must lie inside \[lower, upper\].*coordinate 2 is 25.0"),
        ({"init": "start"}, r"init must be a \(4,\) point"),
        ({"x0": [[0.0, 0.5, 15.0, 0.0]]}, r"x0 must be a \(dim,\) point"),
        ({"x0": [0.0, 0.5, 15.0, 0.0], "init": np.zeros(3)}, r"init must be a \(k, 4\) array to follow x0"),
    ],
)
def test_bad_starts_raise_one_error_naming_the_argument(kw, match):
    with pytest.raises(ArgumentError, match=match) as info:
        _run("sdscho", **kw)
    assert isinstance(info.value, OptimizerError) and isinstance(info.value, ValueError)
