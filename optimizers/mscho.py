"""MSCHO: the memorized Sinh Cosh Optimizer -- our closest documented reading of the paper's "MSCHO".

The SDSCHO paper compares against "MSCHO" without a citation (errata E12), and no public code or
paper under that exact name was found (searches of documentation, web pages and code for "MSCHO",
"modified/multi-strategy sinh cosh optimizer"). The closest documented SCHO variant whose name
fits is the *memorized* Sinh-Cosh optimizer of

    D. El-Nagar, I. Zeidan, M. Issa, "A memorized multi-objective Sinh-Cosh optimizer for solving
    multi-objective engineering design problems", Scientific Reports (2025/2026),
    doi:10.1038/s41598-025-33789-8  (MOSCHO),

whose abstract states the mechanism: "the memorized local optimum is integrated with the global
optimal solution to bound the search space and update positions of solutions". MSCHO here is the
single-objective form of that mechanism on top of the reference SCHO (:mod:`optimizers.scho`);
the exact MOSCHO equations were not available to us, so the two integrations below are OUR
reading of that sentence, stated plainly:

* **Memory.** Every individual keeps its memorized local optimum ``M_i`` (its personal best so
  far, replaced only by a strictly better own position) and its value.
* **Position update.** SCHO's update (both phases, all four stages, the switch A, the repair)
  with the global best replaced, per individual and dimension, by the integrated guide
  ``G_ij = g_j + r_ij (M_ij - g_j)``, ``r ~ U(0, 1)``: a random point between the global best
  ``g`` and the individual's own memory.
* **Bounded search.** At SCHO's schedule (t = BS + 1 ...), the "second best" is the best
  memorized local optimum other than the global best (the second entry of the memory sorted by
  value), the interval is per dimension, ``g_j +- (1 - t/T_max) |g_j - M_second,j|`` cut to the
  box, the population is re-drawn inside it and then updated; the narrowed box is kept for later
  repairs (SCHO's design; no zero-vector quirk).

Everything else (constants, T = floor(T_max/ct), evaluations N * T_max, history[0] = best of the
initial population, ``backend``) is SCHO's.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, ClassVar

import numpy as np

from optimizers.base import Optimizer
from optimizers.scho import (
    SCHO,
    corrected_interval,
    next_bounded_search,
    resolve_backend,
    scho_schedule,
    scho_step,
)

__all__ = ["MSCHO"]


class MSCHO(Optimizer):
    """Memorized SCHO (module docstring): SCHO guided by ``g + r (M_i - g)``, memory-based bounded search."""

    name: ClassVar[str] = "mscho"
    default_params: ClassVar[dict[str, Any]] = {k: v for k, v in SCHO.default_params.items() if k != "bounded_search"}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._kernels = resolve_backend(self.name, self.params["backend"])

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        prm, N, D, T_max = self.params, self.pop_size, self.dim, self.max_iter
        rng, lower, upper = self.rng, self.lower, self.upper
        K = self._kernels
        T, BS = scho_schedule(T_max, prm)
        BSi = 0
        lb2, ub2 = lower.copy(), upper.copy()
        second = np.zeros(D)

        X = self._start(self._uniform(N))
        f = yield X
        M, fM = X.copy(), f.copy()  # memorized local optima
        g = M[int(np.argmin(fM))].copy()
        self._end_iteration()

        for t in range(2, T_max + 1):
            z = t / T_max
            R = rng.random((5, N, D))  # SCHO's 4 draws + the memory-integration weight
            if t == BSi:
                lb2, ub2 = corrected_interval(g, second, z, lower, upper)
                base = self._uniform(N, lb2, ub2)
            else:
                base = X
            G = g + R[4] * (M - g)  # (N, D) integrated guide
            X = scho_step(K, base, G, R[:4], z, t <= T, prm, lb2, ub2)
            f = yield X
            better = f < fM
            M[better] = X[better]
            fM = np.where(better, f, fM)
            g = M[int(np.argmin(fM))].copy()
            if t == BS:
                BSi, BS = next_bounded_search(BS, T_max, prm)
                second = M[np.argsort(fM, kind="stable")[min(1, N - 1)]].copy()
            self._end_iteration()
