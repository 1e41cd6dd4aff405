"""Arithmetic optimization algorithm (Abualigah, Diabat, Mirjalili, Abd Elaziz & Gandomi,
Comput. Methods Appl. Mech. Eng. 376 (2021) 113609).

Reference MATLAB: ``bowler9/Metaheuristics_original_version : AOA/AOA.m`` (the authors' code)::

    X ~ U(lb, ub); evaluate; best = best-ever
    for C = 1..T:
        MOP = 1 - C**(1/alpha) / T**(1/alpha)          # math optimizer probability, 1 -> 0
        MOA = moa_min + C * (moa_max - moa_min) / T     # math optimizer accelerated, 0.2 -> 1
        K[j] = (ub[j] - lb[j]) * mu + lb[j]
        per (i, j), fresh r1, r2 (or r3) ~ U(0, 1):
          r1 < MOA:  Xn[i,j] = best[j] / (MOP + eps) * K[j]   if r2 > 0.5   (division)
                               best[j] * MOP * K[j]           otherwise     (multiplication)
          else:      Xn[i,j] = best[j] - MOP * K[j]           if r3 > 0.5   (subtraction)
                               best[j] + MOP * K[j]           otherwise     (addition)
        clip Xn to the box; evaluate; keep Xn[i] only if strictly better (greedy); update best

Constants (``default_params``): ``alpha=5``, ``mu=0.499``, ``moa_min=0.2``, ``moa_max=1``;
``eps`` is MATLAB's ``eps`` (2.22e-16). errata E13: the reference takes the multiply/divide branch
when ``r1 < MOA`` and uses ``mu = 0.499``; mealpy's ``OriginalAOA`` uses ``r1 > MOA`` and
``mu = 0.5``, which on a symmetric box makes ``K = 0`` and collapses every candidate onto
``best``. We follow the reference.

Note that a candidate depends only on ``best`` and the random draws, not on ``X[i]``.

Vectorisation and the sequential update (errata E13). The reference updates the best position
"at once", after each individual, so later individuals of the same iteration already build on an
improvement found earlier in it: N chained steps per iteration. By default (``sequential=False``)
the whole population is drawn from the best of the previous iteration, evaluated in one batch,
and the best is updated after the batch (a synchronous update, N parallel steps). This is
measurably less exploitative on unimodal functions (10-D Sphere, N=20, T=100, 20 seeds: median
best 1e-58 against 1.3e-92 for the literal code, see docs/optimizers.md for the command; on
multimodal ones such as Schwefel 2.26 and Griewank the two do not differ). ``sequential=True`` reproduces the reference order exactly: one
individual per batch (N objective calls of one row per iteration), best updated after each; it
is the fidelity mode, slower in wall time. Both keep the greedy rule and the best-ever; both are
pinned against a literal transcription in ``tests/test_aoa.py``.

Evaluations: ``pop_size`` for the initial population plus ``pop_size`` per iteration.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, ClassVar

import numpy as np

from optimizers.base import Optimizer

__all__ = [
    "AOA",
    "MATLAB_EPS",
    "ArithmeticFamily",
    "arithmetic_candidates",
    "check_aoa_params",
    "clip_inplace",
    "improved_best",
    "keep_better",
    "row_blocks",
]

MATLAB_EPS = float(np.finfo(float).eps)

BlockStep = Generator[np.ndarray, np.ndarray, tuple[np.ndarray, float]]
"""An evaluation block's step: yields candidates, receives values, returns ``(best, best_f)``."""


def check_aoa_params(name: str, params: dict[str, Any]) -> None:
    """Raise ``ValueError`` naming the parameter when an AOA-family constant is out of range."""
    if not float(params["alpha"]) > 0:
        raise ValueError(f"{name}: alpha must be > 0, got {params['alpha']!r}")
    if not np.isfinite(float(params["mu"])):
        raise ValueError(f"{name}: mu must be a finite number, got {params['mu']!r}")
    if not isinstance(params["sequential"], (bool, np.bool_)):
        raise ValueError(f"{name}: sequential must be True or False, got {params['sequential']!r}")


def row_blocks(n: int, sequential: bool) -> list[slice]:
    """The population split into evaluation batches: one block of all ``n`` rows, or ``n`` rows
    one at a time (``sequential``, the reference's update order)."""
    return [slice(i, i + 1) for i in range(n)] if sequential else [slice(0, n)]


def arithmetic_candidates(
    best: np.ndarray, K: np.ndarray, mop: float, explore: np.ndarray, first: np.ndarray
) -> np.ndarray:
    """AOA's four arithmetic operators for a whole population.

    ``best`` and ``K`` are ``(dim,)``; ``explore`` and ``first`` are boolean ``(n, dim)`` masks.
    Where ``explore``: division ``best / (MOP + eps) * K`` if ``first`` else multiplication
    ``best * MOP * K``; elsewhere subtraction ``best - MOP * K`` if ``first`` else addition
    ``best + MOP * K``. Returns the ``(n, dim)`` candidates (not yet clipped).
    """
    mop_k = mop * K
    return np.where(
        explore,
        np.where(first, best / (mop + MATLAB_EPS) * K, best * mop_k),
        np.where(first, best - mop_k, best + mop_k),
    )


def clip_inplace(X: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Clip ``X`` to ``[lo, hi]`` in place and return it."""
    return np.minimum(np.maximum(X, lo, out=X), hi, out=X)


def keep_better(Xb: np.ndarray, Fb: np.ndarray, Xn: np.ndarray, fn: np.ndarray) -> None:
    """Greedy selection in place: row ``i`` of ``Xb``/``Fb`` takes ``Xn[i]``/``fn[i]`` if strictly better."""
    better = fn < Fb
    Xb[better] = Xn[better]
    Fb[better] = fn[better]


def improved_best(Xc: np.ndarray, fc: np.ndarray, best: np.ndarray, best_f: float) -> tuple[np.ndarray, float]:
    """``(best, best_f)``, replaced by the best row of ``Xc`` (a copy) if its value is strictly lower."""
    k = int(np.argmin(fc))
    if fc[k] < best_f:
        return Xc[k].copy(), float(fc[k])
    return best, best_f


class ArithmeticFamily(Optimizer):
    """The AOA family's shared skeleton (AOA, MAOA, SAOA).

    Checks the constants, draws and evaluates the initial population, runs ``max_iter``
    iterations with ``MOP = 1 - C**(1/alpha) / T**(1/alpha)`` and ``K = (ub - lb) * mu + lb``, and
    per iteration hands each evaluation block (:func:`row_blocks`) to :meth:`_block`, the
    variant's own step: a generator that yields candidates, updates ``X[rows]`` and ``F[rows]``
    in place and returns the new ``(best, best_f)``.
    """

    #: evaluation batches of N rows per iteration (MAOA: 2, its arithmetic and mutation steps)
    batches_per_iteration: ClassVar[int] = 1

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        check_aoa_params(self.name, self.params)

    @classmethod
    def run_evaluations(cls, max_iter: int, pop_size: int, params: Any) -> int:
        """``N`` for the initial population plus ``N`` per batch of each of the ``max_iter`` iterations."""
        return int(pop_size) * (1 + cls.batches_per_iteration * int(max_iter))

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        p = self.params
        alpha = float(p["alpha"])
        n, t_max = self.pop_size, self.max_iter
        lo, hi = self.lower, self.upper
        K = (hi - lo) * float(p["mu"]) + lo

        blocks = row_blocks(n, bool(p["sequential"]))

        X = self._start(self._uniform(n))
        F = (yield X).copy()
        k = int(np.argmin(F))
        best, best_f = X[k].copy(), float(F[k])
        for c in range(1, t_max + 1):
            mop = 1.0 - c ** (1.0 / alpha) / t_max ** (1.0 / alpha)
            for rows in blocks:
                best, best_f = yield from self._block(c, mop, K, X, F, rows, best, best_f)
            self._end_iteration()

    def _block(
        self,
        c: int,
        mop: float,
        K: np.ndarray,
        X: np.ndarray,
        F: np.ndarray,
        rows: slice,
        best: np.ndarray,
        best_f: float,
    ) -> BlockStep:  # pragma: no cover - abstract
        """One evaluation block of iteration ``c`` (``X[rows]``, ``F[rows]`` are views)."""
        raise NotImplementedError

    def _moa(self, c: int) -> float:
        """The linear math optimizer accelerated, ``moa_min + C (moa_max - moa_min) / T``."""
        moa_min, moa_max = float(self.params["moa_min"]), float(self.params["moa_max"])
        return moa_min + c * (moa_max - moa_min) / self.max_iter


class AOA(ArithmeticFamily):
    """Arithmetic optimization algorithm with greedy selection; population ``(pop_size, dim)``."""

    name: ClassVar[str] = "aoa"
    default_params: ClassVar[dict[str, Any]] = {
        "alpha": 5.0,
        "mu": 0.499,
        "moa_min": 0.2,
        "moa_max": 1.0,
        "sequential": False,
    }

    def _block(
        self,
        c: int,
        mop: float,
        K: np.ndarray,
        X: np.ndarray,
        F: np.ndarray,
        rows: slice,
        best: np.ndarray,
        best_f: float,
    ) -> BlockStep:
        r = self.rng.random((2, rows.stop - rows.start, self.dim))
        Xn = arithmetic_candidates(best, K, mop, r[0] < self._moa(c), r[1] > 0.5)
        fn = yield clip_inplace(Xn, self.lower, self.upper)
        keep_better(X[rows], F[rows], Xn, fn)
        # a greedy-kept value can only beat best_f if the new one does
        return improved_best(Xn, fn, best, best_f)
