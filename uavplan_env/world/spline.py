"""Clamped cubic B-spline smoothing of waypoint paths, batched as one matrix product.

A path's control points are ``[start, w_1, ..., w_n, goal]`` (n_control = n + 2). The curve is a
clamped (open-uniform knots) cubic B-spline, so it starts at ``start``, ends at ``goal`` and stays
inside the convex hull of its control points. It is sampled at ``n_samples`` parameter values
evenly spaced in [0, 1], endpoints included:

    samples (..., n_samples, 3) = B (n_samples, n_control) @ control (..., n_control, 3)

``B`` comes from ``scipy.interpolate.BSpline.design_matrix`` and is cached per
(n_control, n_samples), so building a cost model for a new scenario is cheap.

The cost model does not use these parameter-uniform samples directly: the spline's speed
``|dC/du|`` varies with the spacing of the control points (by 100x on optimised paths), so
parameter-uniform samples crowd where control points bunch. :func:`banded_basis` gives the
compact form of ``B`` (4 weights per row) for the dense evaluation behind arc-length sampling.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["DEGREE", "banded_basis", "basis_matrix", "design_matrix", "greville", "knots", "smooth"]

DEGREE = 3


def _degree(n_control: int) -> int:
    if n_control < DEGREE + 1:
        raise ValueError(f"n_control: a cubic B-spline needs at least {DEGREE + 1} control points, got {n_control}")
    return DEGREE


@lru_cache(maxsize=64)
def knots(n_control: int) -> np.ndarray:
    """Open-uniform (clamped) knot vector on [0, 1], length n_control + 4 (read-only)."""
    k = _degree(n_control)
    inner = np.linspace(0.0, 1.0, n_control - k + 1)
    t = np.concatenate([np.zeros(k), inner, np.ones(k)])
    t.setflags(write=False)
    return t


@lru_cache(maxsize=64)
def basis_matrix(n_control: int, n_samples: int) -> np.ndarray:
    """(n_samples, n_control) float64 basis matrix, read-only and cached; rows sum to 1."""
    if n_samples < 2:
        raise ValueError(f"n_samples: need at least 2 samples, got {n_samples}")
    from scipy.interpolate import BSpline  # scipy.interpolate costs ~0.4 s to import: only when needed

    t = knots(n_control)
    u = np.linspace(0.0, 1.0, n_samples)
    B = BSpline.design_matrix(u, t, _degree(n_control)).toarray()
    B = np.ascontiguousarray(B, dtype=np.float64)
    B.setflags(write=False)
    return B


def design_matrix(n_control: int, u: np.ndarray) -> np.ndarray:
    """(len(u), n_control) float64 basis of the clamped cubic B-spline at the parameters ``u`` in [0, 1]
    (``basis_matrix`` at arbitrary, not equally spaced, parameters); rows sum to 1."""
    from scipy.interpolate import BSpline

    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return np.ascontiguousarray(BSpline.design_matrix(u, knots(n_control), _degree(n_control)).toarray())


@lru_cache(maxsize=64)
def greville(n_control: int) -> np.ndarray:
    """Greville abscissae (n_control,) in [0, 1]: control points placed at
    ``start + g_i (goal - start)`` make the spline the straight segment traversed at constant
    parameter speed (linear precision)."""
    t = knots(n_control)
    k = _degree(n_control)
    g = np.array([t[i + 1 : i + k + 1].mean() for i in range(n_control)])
    g.setflags(write=False)
    return g


def smooth(control: np.ndarray, n_samples: int) -> np.ndarray:
    """Sample the clamped cubic B-spline of ``control`` (..., n_control, 3) -> (..., n_samples, 3)."""
    control = np.asarray(control, dtype=np.float64)
    B = basis_matrix(control.shape[-2], n_samples)
    return np.matmul(B, control)


@lru_cache(maxsize=64)
def banded_basis(n_control: int, n_samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``basis_matrix(n_control, n_samples)`` in banded form: ``first`` (n_samples,) int64 and
    ``weights`` (4, n_samples), with ``B[i, first[i] + k] = weights[k, i]`` and every other entry 0
    (a cubic has at most 4 non-zero basis functions at any parameter), and ``spans``
    (n_spans + 1,) int64: rows ``spans[b]:spans[b + 1]`` share one ``first`` (it never decreases),
    so a kernel loads their 4 control points once. Read-only, cached."""
    B = basis_matrix(n_control, n_samples)
    first = np.minimum(np.argmax(B > 0.0, axis=1), n_control - DEGREE - 1).astype(np.int64)
    weights = np.ascontiguousarray(np.take_along_axis(B, first[:, None] + np.arange(DEGREE + 1), axis=1).T)
    spans = np.flatnonzero(np.r_[True, np.diff(first) != 0, True]).astype(np.int64)
    for a in (first, weights, spans):
        a.setflags(write=False)
    return first, weights, spans
