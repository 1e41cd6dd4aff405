"""B-spline smoothing: the cached basis, end-point interpolation, convex hull, linear precision."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.interpolate import BSpline

from uavplan_env.world import spline


def test_basis_shape_partition_of_unity_and_cache():
    B = spline.basis_matrix(12, 100)
    assert B.shape == (100, 12)
    assert np.all(B >= 0)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-14)
    assert spline.basis_matrix(12, 100) is B  # cached per (n_control, n_samples)
    assert not B.flags.writeable
    # banded: a cubic has at most 4 non-zero basis functions at any parameter
    assert np.max((B > 0).sum(axis=1)) <= 4


@settings(max_examples=40, deadline=None)
@given(st.integers(4, 20), st.integers(2, 150), st.integers(0, 2**31 - 1))
def test_matches_scipy_bspline_and_interpolates_ends(n_control, n_samples, seed):
    rng = np.random.default_rng(seed)
    C = rng.uniform(-50, 50, (3, n_control, 3))
    S = spline.smooth(C, n_samples)
    u = np.linspace(0, 1, n_samples)
    for i in range(3):
        ref = BSpline(spline.knots(n_control), C[i], 3)(u)
        np.testing.assert_allclose(S[i], ref, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(S[:, 0], C[:, 0], atol=1e-12)
    np.testing.assert_allclose(S[:, -1], C[:, -1], atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(4, 14), st.just(3)), elements=st.floats(-100, 100, allow_nan=False)))
def test_convex_hull_containment(C):
    S = spline.smooth(C, 60)
    # every sample is a convex combination of the control points (weights = a basis row) ...
    B = spline.basis_matrix(C.shape[0], 60)
    np.testing.assert_allclose(B @ C, S)
    # ... so it lies in their bounding box, and on the hull side of any direction
    assert np.all(S >= C.min(axis=0) - 1e-9) and np.all(S <= C.max(axis=0) + 1e-9)
    d = np.array([0.3, -0.5, 0.81])
    assert np.max(S @ d) <= np.max(C @ d) + 1e-9


def test_greville_gives_the_straight_segment_at_constant_speed():
    a, b = np.array([0.0, 0.0, 10.0]), np.array([100.0, 100.0, 70.0])
    g = spline.greville(12)
    assert g[0] == 0.0 and g[-1] == 1.0 and np.all(np.diff(g) > 0)
    C = a + g[:, None] * (b - a)
    S = spline.smooth(C, 100)
    u = np.linspace(0, 1, 100)[:, None]
    np.testing.assert_allclose(S, a + u * (b - a), atol=1e-10)
