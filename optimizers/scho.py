"""SCHO: the Sinh Cosh Optimizer (Bai et al., Knowledge-Based Systems 282 (2023) 111081).

Follows the official MATLAB code (``avl-am/optimization-algorithm : SCHO.m``; Julia port
``abcdvvvv/MetaheuristicsAlgorithms.jl : src/algo/SCHO.jl``), not the paper's garbled rewrite
(errata E7), vectorised over the population: every random number the reference draws per
(individual, dimension) is one ``(N, D)`` array here, branches are masks.

Loop (z = t / T_max, T = floor(T_max / ct), constants in ``default_params``)::

    iteration 1: X ~ U(lb, ub), evaluate                    (the reference's Convergence_curve(1))
    for t = 2 .. T_max:
        A = r1 * (p - q * z ** (cosh(z) / sinh(z)))          per (i, j)
        (r1 .. r5 are fresh uniforms per (i, j); see scho_phase_update for the 4-draw form)
        [t == BSi: bounded search, below]
        t <= T (phase 1), a1 = 3 * (m - 1.3 z):
            W = r2 a1 (cosh r3 + u sinh r3 - 1)   if A > 1   (exploration W1)
                r2 a1 (cosh r3 + u sinh r3)       otherwise  (exploitation W3)
            X = best + s r4 W X,  s = +1 if r5 <= 0.5 else -1
        t > T (phase 2), W2 = r2 * 2 (n - z):
            A < 1:  X = X + r5 tanh(r3) |W2 best - X|                     (exploitation)
            else:   X = X + s |eps W2 best - X|,  s = +1 if r4 <= 0.5     (exploration)
        repair: X > ub2 -> (ub2 + lb2) / 2,  X < lb2 -> lb2;  evaluate
        best = best-ever (no greedy selection of individuals)
        t == BS: BSi = BS + 1; BS += floor((T_max - BS) / alpha); remember the "second best"

So a run costs exactly ``pop_size * max_iter`` evaluations and ``history[0]`` is the best of the
initial population. With T_max = 500 the bounded search happens at t = 323, 361, 391, 414, ...

Bounded search (errata E8), ``bounded_search=``:

``"reference"`` (default) -- the literal behaviour of SCHO.m:
  * the "second best" is never filled in (``Position_sort`` stays zeros): it is the zero vector;
  * the interval is computed from dimension 1 only: ``best_1 +- (1 - z) |best_1 - second_1|``,
    cut to the box, and applied to every dimension (with a non-uniform box: the same interval
    relative to each dimension's box; identical to the literal code for a uniform box);
  * the population is re-drawn inside it once per row, so after the loop rows 1..N-1 are fresh
    uniform draws and only the last row received the formula update that iteration (here: all
    rows are drawn once and only the last row is updated -- the same distribution);
  * the narrowed bounds ``lb2, ub2`` stay in force for all later repairs.
``"corrected"``: the second best is the second-best member of the current population (sorted
  by fitness, as the Julia port does), the interval is per dimension
  ``best_j +- (1 - z) |best_j - second_j|`` cut to the box, the population is re-drawn once and
  then every row gets the formula update; narrowed bounds are kept for repairs, as in the
  reference design.

``backend=`` "auto" (default: numba when installed and ``UAVPLAN_NO_NUMBA`` is unset), "numba" or
"numpy". The numba kernels (:mod:`optimizers._scho_kernels`) fuse each stage into one pass; the
numpy functions of this module are the reference they are tested against. Both consume the same
random numbers, so results agree up to floating-point rounding.

Why "reference" is the default: SCHO is a *competitor* in the paper, and the SCHO numbers in any
comparison come from the published MATLAB code, quirks included; the corrected mode is offered
for the record. Note that the zero-vector "second best" biases the bounded search towards the
origin and towards symmetric optima (all coordinates alike, e.g. Generalized Schwefel's
420.97...), which the shifted functions of :mod:`optimizers.functions` expose.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import Any, ClassVar

import numpy as np

from optimizers._backend import select_backend
from optimizers.base import Optimizer

__all__ = [
    "SCHO",
    "corrected_interval",
    "next_bounded_search",
    "phase1_update",
    "phase2_exploit",
    "phase2_explore",
    "phase2_update",
    "reference_interval",
    "repair",
    "resolve_backend",
    "scho_phase_update",
    "scho_schedule",
    "scho_step",
    "switch_A",
]


def switch_A(z: float, r1: np.ndarray, prm: dict[str, Any]) -> np.ndarray:
    """The switch ``A = r1 * (p - q * z ** (cosh(z) / sinh(z)))`` (reference Eq. 17), elementwise."""
    return r1 * (prm["p"] - prm["q"] * z ** (math.cosh(z) / math.sinh(z)))


def phase1_update(
    X: np.ndarray, best: np.ndarray, z: float, A: np.ndarray, R: np.ndarray, prm: dict[str, Any]
) -> np.ndarray:
    """Phase 1 (t <= T): ``best + s r4 W X`` with W = W1 where A > 1 (exploration), W3 otherwise.

    ``s r4`` (a random sign times a uniform) is drawn as one ``U(-1, 1)`` number, ``2 R[3] - 1``.
    """
    _, r2, r3, r45 = R
    a1 = 3.0 * (prm["m"] - 1.3 * z)
    e = np.exp(r3)
    cosh_u_sinh = 0.5 * ((1.0 + prm["u"]) * e + (1.0 - prm["u"]) / e)  # cosh(r3) + u sinh(r3)
    W = r2 * a1 * (cosh_u_sinh - (A > 1.0))
    return best + (2.0 * r45 - 1.0) * W * X


def phase2_exploit(X: np.ndarray, best: np.ndarray, z: float, R: np.ndarray, prm: dict[str, Any]) -> np.ndarray:
    """Phase 2 exploitation (A < 1): ``X + r5 tanh(r3) |W2 best - X|``, W2 = r2 * 2 (n - z), r5 = R[3]."""
    _, r2, r3, r5 = R
    return X + r5 * np.tanh(r3) * np.abs(r2 * (2.0 * (prm["n"] - z)) * best - X)


def phase2_explore(X: np.ndarray, best: np.ndarray, z: float, R: np.ndarray, prm: dict[str, Any]) -> np.ndarray:
    """Phase 2 exploration (A >= 1): ``X +- |eps W2 best - X|``, plus where R[3] <= 0.5."""
    _, r2, _, r4 = R
    step = np.abs(r2 * (prm["eps"] * 2.0 * (prm["n"] - z)) * best - X)
    return X + np.where(r4 <= 0.5, step, -step)


def phase2_update(
    X: np.ndarray, best: np.ndarray, z: float, A: np.ndarray, R: np.ndarray, prm: dict[str, Any]
) -> np.ndarray:
    """Phase 2 (t > T): exploitation where A < 1, exploration elsewhere."""
    _, r2, r3, r45 = R
    W2b = r2 * (2.0 * (prm["n"] - z)) * best
    exploit = X + r45 * np.tanh(r3) * np.abs(W2b - X)
    step = np.abs(prm["eps"] * W2b - X)
    explore = X + np.where(r45 <= 0.5, step, -step)
    return np.where(A < 1.0, exploit, explore)


def scho_phase_update(
    X: np.ndarray, best: np.ndarray, t: int, T_max: int, T: float, R: np.ndarray, prm: dict[str, Any]
) -> np.ndarray:
    """One SCHO position update of the whole population (new array); phase 1 when ``t <= T``.

    ``X`` (N, D), ``best`` (D,), ``R`` (4, N, D) uniform draws: R[0] = r1 (switch A), R[1] = r2,
    R[2] = r3, R[3] = the remaining draw of each element. The reference draws r4 and r5 per (i, j)
    but each element only needs one more uniform: phase 1 uses ``s r4`` (sign from r5), i.e. one
    U(-1, 1) = 2 R[3] - 1; in phase 2 an element is either exploited (magnitude r5) or explored
    (sign from r4), never both. Same distributions, 4 draws per element instead of 5.
    """
    z = t / T_max
    A = switch_A(z, R[0], prm)
    if t <= T:
        return phase1_update(X, best, z, A, R, prm)
    return phase2_update(X, best, z, A, R, prm)


def repair(X: np.ndarray, lb2: np.ndarray, ub2: np.ndarray) -> np.ndarray:
    """The reference's repair: above ``ub2`` -> midpoint ``(ub2 + lb2)/2``, below ``lb2`` -> ``lb2``."""
    return np.maximum(np.where(X > ub2, 0.5 * (ub2 + lb2), X), lb2)


def resolve_backend(owner: str, backend: str) -> Any:
    """The kernel module for ``backend`` ("auto" | "numba" | "numpy"), or None for numpy, by the
    project's one selection rule (:func:`optimizers._backend.select_backend`)."""
    if select_backend(owner, backend) == "numpy":
        return None
    from optimizers import _scho_kernels  # compiled lazily on first call, cached on disk

    return _scho_kernels


def scho_step(
    K: Any,
    base: np.ndarray,
    G: np.ndarray,
    R: np.ndarray,
    z: float,
    phase1: bool,
    prm: dict[str, Any],
    lb2: np.ndarray,
    ub2: np.ndarray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """``repair(phase update of base)`` with guide ``G`` ((D,) best or (N, D)); numpy when ``K`` is None."""
    if K is None:
        A = switch_A(z, R[0], prm)
        Xn = phase1_update(base, G, z, A, R, prm) if phase1 else phase2_update(base, G, z, A, R, prm)
        X = repair(Xn, lb2, ub2)
        if out is None:
            return X
        out[...] = X
        return out
    cA = prm["p"] - prm["q"] * z ** (math.cosh(z) / math.sinh(z))
    if out is None:
        out = np.empty_like(base)
    G2 = G.reshape(1, -1) if G.ndim == 1 else G
    K.scho_step(
        base,
        G2,
        R,
        cA,
        z,
        bool(phase1),
        float(prm["u"]),
        float(prm["m"]),
        float(prm["n"]),
        float(prm["eps"]),
        lb2,
        ub2,
        out,
    )
    return out


def reference_interval(
    best: np.ndarray, second: np.ndarray, z: float, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Literal bounded-search interval: from dimension 1, applied to all dims (relative to each box)."""
    w0 = upper[0] - lower[0]
    r = (1.0 - z) * abs(best[0] - second[0])
    lo_rel = max((best[0] - r - lower[0]) / w0, 0.0)
    hi_rel = min((best[0] + r - lower[0]) / w0, 1.0)
    w = upper - lower
    return lower + lo_rel * w, lower + hi_rel * w


def corrected_interval(
    best: np.ndarray, second: np.ndarray, z: float, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per-dimension bounded-search interval ``best +- (1 - z)|best - second|`` cut to the box."""
    r = (1.0 - z) * np.abs(best - second)
    return np.maximum(best - r, lower), np.minimum(best + r, upper)


def scho_schedule(T_max: int, prm: dict[str, Any]) -> tuple[int, int]:
    """SCHO's phase switch ``T = floor(T_max / ct)`` and first bounded-search trigger ``BS = floor(T_max / beta)``."""
    return int(np.floor(T_max / prm["ct"])), int(np.floor(T_max / prm["beta"]))


def next_bounded_search(BS: int, T_max: int, prm: dict[str, Any]) -> tuple[int, int]:
    """At ``t == BS``: the re-draw iteration ``BSi = BS + 1`` and the next trigger ``BS + floor((T_max - BS) / alpha)``."""
    return BS + 1, BS + int(np.floor((T_max - BS) / prm["alpha"]))


class SCHO(Optimizer):
    """Sinh Cosh Optimizer; see the module docstring. ``bounded_search`` is "reference" or "corrected"."""

    name: ClassVar[str] = "scho"
    default_params: ClassVar[dict[str, Any]] = {
        "u": 0.388,
        "m": 0.45,
        "n": 0.5,
        "p": 10.0,
        "q": 9.0,
        "alpha": 4.6,
        "beta": 1.55,
        "ct": 3.6,
        "eps": 0.003,
        "bounded_search": "reference",
        "backend": "auto",
    }

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        mode = self.params["bounded_search"]
        if mode not in ("reference", "corrected"):
            raise ValueError(f"{self.name}: bounded_search must be 'reference' or 'corrected', got {mode!r}")
        self._kernels = resolve_backend(self.name, self.params["backend"])
        for key in ("alpha", "beta", "ct"):
            if not float(self.params[key]) > 0:
                raise ValueError(f"{self.name}: {key} must be > 0, got {self.params[key]!r}")

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        prm, N, D, T_max = self.params, self.pop_size, self.dim, self.max_iter
        rng, lower, upper = self.rng, self.lower, self.upper
        literal = prm["bounded_search"] == "reference"
        K = self._kernels
        T, BS = scho_schedule(T_max, prm)
        BSi = 0
        lb2, ub2 = lower.copy(), upper.copy()
        second = np.zeros(D)

        X = self._start(self._uniform(N))
        f = yield X
        k = int(np.argmin(f))
        best, best_f = X[k].copy(), f[k]
        self._end_iteration()

        for t in range(2, T_max + 1):
            z = t / T_max
            R = rng.random((4, N, D))
            if t == BSi:
                interval = reference_interval if literal else corrected_interval
                lb2, ub2 = interval(best, second, z, lower, upper)
                fresh = self._uniform(N, lb2, ub2)
                X = scho_step(K, fresh, best, R, z, t <= T, prm, lb2, ub2)
                if literal:  # only the last row's update survives the row-by-row re-draws
                    fresh[-1] = X[-1]  # (fresh rows lie inside [lb2, ub2]: the repair leaves them)
                    X = fresh
            else:
                X = scho_step(K, X, best, R, z, t <= T, prm, lb2, ub2)
            f = yield X
            k = int(np.argmin(f))
            if f[k] < best_f:
                best, best_f = X[k].copy(), f[k]
            if t == BS:
                BSi, BS = next_bounded_search(BS, T_max, prm)
                if not literal:
                    order = np.argsort(f, kind="stable")
                    second = X[order[min(1, N - 1)]].copy()
            self._end_iteration()
