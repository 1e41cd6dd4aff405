"""Fronts and their quality indicators (moocore), on objectives scaled by the reference point.

Every indicator here reads objective vectors divided by the scenario's reference point ``r``
(:attr:`uavplan_env.PlanningProblem.reference_point`), so each objective counts in units of its
reference and the reference point becomes ``(1, ..., 1)``:

* :func:`hypervolume` -- the fraction of the box ``[0, r]`` that the front dominates (in [0, 1]);
* :func:`igd_plus` -- IGD+ of a front against a reference front (the union front of all runs),
  in units of ``r``;
* :func:`nondominated` -- the mask of the non-dominated rows (duplicates kept once);
* :func:`in_box` -- the rows strictly better than ``r`` in every objective (the points the
  hypervolume counts).

Bad input is one :class:`~baselines.errors.IndicatorError`: a non-finite objective, a reference
point that is not finite and positive or does not bound the front (:func:`hypervolume` takes only
points inside the box: filter with :func:`in_box` first), an empty reference front.
"""

from __future__ import annotations

import numpy as np

from baselines.errors import IndicatorError

__all__ = ["check_front", "hypervolume", "igd_plus", "in_box", "nondominated"]


def check_front(F: object, k: int | None = None, what: str = "front") -> np.ndarray:
    """``F`` as a (n, k) float64 array of finite values; IndicatorError otherwise."""
    A = np.asarray(F, dtype=np.float64)
    if A.ndim != 2 or (k is not None and A.shape[1] != k):
        raise IndicatorError(f"{what}: expected shape (n, {k if k is not None else 'k'}), got {A.shape}")
    if not np.all(np.isfinite(A)):
        i, j = np.argwhere(~np.isfinite(A))[0]
        raise IndicatorError(f"{what}: objective {j} of point {i} is {A[i, j]}; allowed: finite objective values")
    return A


def _check_ref(ref: object, k: int) -> np.ndarray:
    r = np.asarray(ref, dtype=np.float64)
    if r.shape != (k,) or not np.all(np.isfinite(r)) or not np.all(r > 0):
        raise IndicatorError(f"reference point: expected {k} finite numbers > 0, got {np.asarray(ref).tolist()}")
    return r


def nondominated(F: object) -> np.ndarray:
    """(n,) bool: the rows of F (n, k) that no other row dominates (of equal rows, the first)."""
    import moocore

    A = check_front(F)
    if A.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    return np.asarray(moocore.is_nondominated(A, keep_weakly=False), dtype=bool)


def in_box(F: object, ref: object) -> np.ndarray:
    """(n,) bool: rows strictly below the reference point in every objective."""
    A = check_front(F)
    return np.all(A < _check_ref(ref, A.shape[1]), axis=1)


def hypervolume(F: object, ref: object) -> float:
    """Hypervolume of F (n, k) / ref against (1, ..., 1): the dominated fraction of ``[0, ref]``.
    0 for an empty front; IndicatorError if a point is not strictly inside the reference box."""
    import moocore

    A = check_front(F)
    r = _check_ref(ref, A.shape[1])
    outside = ~np.all(A < r, axis=1)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        raise IndicatorError(
            f"reference point {r.tolist()} does not bound the front: point {i} is {A[i].tolist()}; "
            "allowed: points strictly below it in every objective (filter with in_box)"
        )
    if A.shape[0] == 0:
        return 0.0
    return float(moocore.hypervolume(A / r, ref=np.ones(A.shape[1])))


def igd_plus(F: object, reference_front: object, ref: object) -> float:
    """IGD+ of F (n, k) against ``reference_front`` (m, k), both scaled by ``ref`` (lower is
    better; inf for an empty F)."""
    import moocore

    A = check_front(F)
    Z = check_front(reference_front, A.shape[1], "reference front")
    if Z.shape[0] == 0:
        raise IndicatorError("reference front: empty; allowed: at least one point")
    r = _check_ref(ref, A.shape[1])
    if A.shape[0] == 0:
        return float("inf")
    return float(moocore.igd_plus(A / r, ref=Z / r))
