"""Whale optimization algorithm (Mirjalili & Lewis, Adv. Eng. Softw. 95 (2016) 51-67).

Reference MATLAB: Mirjalili's ``WOA.m`` (copy read: ``Diptiranjan1/PSO-vs-WOA : WOA.m``)::

    X ~ U(lb, ub); leader_f = +inf
    for t = 0..T-1:
        clip X to the box; evaluate; leader = best-ever                      (no greedy selection)
        a = 2 - 2t/T ; a2 = -1 - t/T
        per whale i:  A = 2a*r1 - a ; C = 2*r2 ; l = (a2 - 1)*rand + 1 ; p = rand ; b = 1
          p <  0.5, |A| >= 1:  X[i,j] = Xr[j] - A*|C*Xr[j] - X[i,j]|    Xr = random whale, drawn per j
          p <  0.5, |A| <  1:  X[i,j] = L[j]  - A*|C*L[j]  - X[i,j]|    (encircling the leader L)
          p >= 0.5:            X[i,j] = |L[j] - X[i,j]| * exp(b*l) * cos(2*pi*l) + L[j]   (spiral)

A, C, l and p are drawn once per whale (``(N, 1)`` arrays here); the random whale index once per
(whale, dimension) (an ``(N, D)`` integer array). Constants: ``b=1`` (``default_params``);
``a`` and ``a2`` follow the schedules above.

Vectorisation: the reference updates whales in place, one after another, so a random whale
``Xr`` drawn for whale i may already hold its new position (rows before i) or be partly updated
(i itself). Here every whale reads the population as it was evaluated (a synchronous update);
the leader is the same in both. The statistical match against a literal transcription is pinned
in ``tests/test_woa.py``.

Evaluations: ``pop_size * max_iter``; the update after the last evaluation is not evaluated.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, ClassVar

import numpy as np

from optimizers.base import Optimizer

__all__ = ["WOA"]


class WOA(Optimizer):
    """Whale optimization algorithm; population ``(pop_size, dim)``, no greedy selection."""

    name: ClassVar[str] = "woa"
    default_params: ClassVar[dict[str, Any]] = {"b": 1.0}

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        b = float(self.params["b"])
        n, d, t_max = self.pop_size, self.dim, self.max_iter
        lo, hi = self.lower, self.upper
        cols = np.arange(d)

        X = self._start(self._uniform(n))
        leader: np.ndarray | None = None
        leader_f = np.inf
        for t in range(t_max):
            np.minimum(np.maximum(X, lo, out=X), hi, out=X)
            f = yield X
            k = int(np.argmin(f))
            if leader is None or f[k] < leader_f:
                leader_f = float(f[k])
                leader = X[k].copy()

            a = 2.0 - t * (2.0 / t_max)
            a2 = -1.0 + t * (-1.0 / t_max)
            r = self.rng.random((4, n, 1))  # per whale: r1, r2, l, p
            A = 2.0 * a * r[0] - a
            C = 2.0 * r[1]
            l = (a2 - 1.0) * r[2] + 1.0
            shrinking = r[3] < 0.5
            # All three moves share one form, new = base + coef * |m * base - X|:
            #   exploration  base = Xr (random whale per j), m = C, coef = -A   (p < 0.5, |A| >= 1)
            #   encircling   base = L (leader),              m = C, coef = -A   (p < 0.5, |A| <  1)
            #   spiral       base = L,                       m = 1, coef = exp(b*l)*cos(2*pi*l)
            coef = np.where(shrinking, -A, np.exp(b * l) * np.cos(2.0 * np.pi * l))
            m = np.where(shrinking, C, 1.0)
            explore = shrinking & (np.abs(A) >= 1.0)
            if explore.any():  # impossible once a < 1, i.e. in the second half of the run
                Xr = X[(self.rng.random((n, d)) * n).astype(np.intp), cols]  # floor(N*rand) per (i, j)
                base = np.where(explore, Xr, leader)
            else:
                base = leader
            X = base + coef * np.abs(m * base - X)
            self._end_iteration()
