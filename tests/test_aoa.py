"""AOA: statistical match with the literal AOA.m transcription (errata E13), both update orders."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference.ref_aoa import ref_aoa
from reference.ref_testfuncs import (
    BOX_HI,
    BOX_LO,
    Recorder,
    assert_matches_reference,
    check_box_and_budget,
    check_matches_reference,
    check_same_seed_in_box,
    fast_finals,
    ranksum_p,
    reference_finals,
    sphere,
)

import optimizers
from optimizers.aoa import MATLAB_EPS, arithmetic_candidates

ITERS = 100


def _ref(name):
    return reference_finals(ref_aoa, name, ITERS)


# Rosenbrock's 10-D literal loops (about 10 s, needed by no other default test) under -m slow; the
# sequential mode meets the reference on the sphere and Schwefel 2.26 here and on all three at 30-D there
@pytest.mark.parametrize("name", ["sphere", "schwefel_2_26", pytest.param("rosenbrock", marks=pytest.mark.slow)])
def test_sequential_mode_matches_literal_reference(name):
    assert_matches_reference(_ref(name), fast_finals("aoa", name, ITERS, sequential=True))


@pytest.mark.parametrize("name", ["schwefel_2_26", "griewank"])
def test_batched_default_matches_literal_reference(name):
    assert_matches_reference(_ref(name), fast_finals("aoa", name, ITERS))


def test_batched_default_is_less_exploitative_on_sphere_as_documented():
    fast = fast_finals("aoa", "sphere", ITERS)
    assert ranksum_p(_ref("sphere"), fast) < 0.01
    assert np.median(fast) > np.median(_ref("sphere"))


def test_library_default_mu_half_degenerates_and_test_detects_it():
    # errata E13: with mu = 0.5 on a symmetric box K = 0, so every candidate coordinate is either 0
    # (multiply/divide) or the best's own coordinate (add/subtract): nothing new is ever explored
    rec = Recorder(lambda X: np.sum((X - 17.5) ** 2, axis=1))
    optimizers.minimize(rec, -100.0, 100.0, dim=4, algorithm="aoa", pop_size=10, max_iter=30, seed=0, mu=0.5)
    init = rec.batches[0]
    for B in rec.batches[1:]:
        seen = (B[:, None, :] == init[None, :, :]).any(axis=1)
        assert np.all((B == 0.0) | seen)
    assert ranksum_p(_ref("sphere"), fast_finals("aoa", "sphere", ITERS, mu=0.5)) < 0.01


def test_arithmetic_operators_hand_computed():
    best = np.array([2.0, -4.0])
    K = np.array([-0.2, 3.0])
    mop = 0.5
    explore = np.array([[True, True], [False, False]])
    first = np.array([[True, False], [True, False]])
    got = arithmetic_candidates(best, K, mop, explore, first)
    want = np.array(
        [
            [2.0 / (0.5 + MATLAB_EPS) * -0.2, -4.0 * 0.5 * 3.0],  # division, multiplication
            [2.0 - 0.5 * -0.2, -4.0 + 0.5 * 3.0],  # subtraction, addition
        ]
    )
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)


@pytest.mark.parametrize("sequential", [False, True])
def test_same_seed_bounds_and_budget(sequential):
    a, rec = check_same_seed_in_box("aoa", 8, 25, seed=5, sequential=sequential)
    P = rec.all_points
    assert a.nfev == 8 + 8 * 25 == len(P) and a.nit == 25
    assert max(len(B) for B in rec.batches[1:]) == (1 if sequential else 8)
    res = optimizers.minimize(
        sphere, BOX_LO, BOX_HI, algorithm="aoa", pop_size=8, max_iter=25, seed=5, sequential=sequential, max_evals=50
    )
    assert res.nfev == 50


@settings(max_examples=25, deadline=None)
@given(data=st.data(), sequential=st.booleans())
def test_property_box_budget_and_non_finite_values(data, sequential):
    check_box_and_budget("aoa", data, sequential=sequential)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sphere", "schwefel_2_26", "rosenbrock"])
def test_matches_literal_reference_30d_slow(name):
    # the paper's scale: 30-D, population 30; 300 iterations keep the literal loops to minutes
    check_matches_reference(ref_aoa, "aoa", name, 300, dim=30, pop=30, sequential=True)


@pytest.mark.parametrize("algorithm", ["aoa", "saoa", "maoa"])
@pytest.mark.parametrize(("param", "value"), [("alpha", 0.0), ("mu", float("nan")), ("sequential", "yes")])
def test_bad_constants_are_rejected_at_construction(algorithm, param, value):
    with pytest.raises(ValueError, match=param):
        optimizers.create(algorithm, -1.0, 1.0, dim=2, **{param: value})
