"""MAOA (AOA + Gaussian mutation): statistical match with the literal transcription, both orders."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference.ref_maoa import ref_gauss_aoa
from reference.ref_testfuncs import (
    BOX_HI,
    BOX_LO,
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

ITERS = 100


def _ref(name):
    return reference_finals(ref_gauss_aoa, name, ITERS)


# Rosenbrock's 10-D literal loops (about 10 s, needed by no other default test) under -m slow; the
# sequential mode meets the reference on the sphere and Schwefel 2.26 here and on all three at 30-D there
@pytest.mark.parametrize("name", ["sphere", "schwefel_2_26", pytest.param("rosenbrock", marks=pytest.mark.slow)])
def test_sequential_mode_matches_literal_reference(name):
    assert_matches_reference(_ref(name), fast_finals("maoa", name, ITERS, sequential=True))


@pytest.mark.parametrize("name", ["schwefel_2_26", "griewank"])
def test_batched_default_matches_literal_reference(name):
    assert_matches_reference(_ref(name), fast_finals("maoa", name, ITERS))


def test_mutation_matters_and_test_detects_it():
    # plain AOA with the same branch direction is MAOA minus its mutation step; it must differ
    ref = _ref("schwefel_2_26")
    aoa = fast_finals("aoa", "schwefel_2_26", ITERS, sequential=True)
    assert ranksum_p(ref, aoa) < 0.01


@pytest.mark.parametrize("sequential", [False, True])
def test_same_seed_bounds_and_budget(sequential):
    a, rec = check_same_seed_in_box("maoa", 8, 25, seed=5, sequential=sequential)
    P = rec.all_points
    assert a.nfev == 8 + 2 * 8 * 25 == len(P) and a.nit == 25  # two greedy batches per iteration
    res = optimizers.minimize(
        sphere, BOX_LO, BOX_HI, algorithm="maoa", pop_size=8, max_iter=25, seed=5, sequential=sequential, max_evals=51
    )
    assert res.nfev == 51


@settings(max_examples=25, deadline=None)
@given(data=st.data(), sequential=st.booleans())
def test_property_box_budget_and_non_finite_values(data, sequential):
    check_box_and_budget("maoa", data, sequential=sequential)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sphere", "schwefel_2_26", "rosenbrock"])
def test_matches_literal_reference_30d_slow(name):
    # the paper's scale: 30-D, population 30; 300 iterations keep the literal loops to minutes
    check_matches_reference(ref_gauss_aoa, "maoa", name, 300, dim=30, pop=30, sequential=True)
