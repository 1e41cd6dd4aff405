"""Canonical particle swarm optimisation (global-best PSO, linearly decreasing inertia).

Reference: Mirjalili's ``PSO.m`` from the Grey Wolf Optimizer package (Mirjalili, Mirjalili &
Lewis 2014; the same file ships with the SCA, WOA and ChOA comparison packages), i.e. Shi & Eberhart's inertia-weight PSO (1998) with a
velocity clamp::

    v0 = 0, X ~ U(lb, ub); pbest_f = +inf; gbest_f = +inf
    for l = 1..T:
        evaluate X; pbest/gbest updated on strict improvement
        w = w_max - l * (w_max - w_min) / T                  # 0.9 -> 0.2
        v = w*v + c1*r1*(pbest - X) + c2*r2*(gbest - X)      # r1, r2 ~ U(0,1) per (i, j)
        v = clip(v, -vmax, vmax)                             # vmax = 6
        X = X + v

Constants (``default_params``): ``w_max=0.9``, ``w_min=0.2``, ``c1=c2=2``, ``vmax=6``
(absolute, per coordinate, as in ``PSO.m``; a float or a ``(dim,)`` array; ``None`` switches the
clamp off). Shi & Eberhart's original schedule is ``w_min=0.4``.

Documented departures from the literal ``PSO.m``:

* ``PSO.m`` clips only the *last* particle to the box (its clipping line sits outside the particle
  loop and uses the leftover index ``i``); here every particle is clipped to ``[lower, upper]``
  before it is evaluated, as that line intends and as :meth:`Optimizer.ask` guarantees.
* The personal best starts at the initial position (value +inf) instead of the zero vector, so a
  particle whose first value is non-finite never pulls towards a point outside the box.

Evaluations: ``pop_size * max_iter`` (one batch per iteration); the velocity update after the last
evaluation is not evaluated, as in the reference.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, ClassVar

import numpy as np

from optimizers.base import Optimizer

__all__ = ["PSO"]


class PSO(Optimizer):
    """Global-best PSO with inertia ``w`` falling linearly from ``w_max`` to ``w_min``.

    Population arrays are ``(pop_size, dim)``; see :class:`optimizers.base.Optimizer` for the
    constructor arguments.
    """

    name: ClassVar[str] = "pso"
    default_params: ClassVar[dict[str, Any]] = {"w_max": 0.9, "w_min": 0.2, "c1": 2.0, "c2": 2.0, "vmax": 6.0}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._vmax_arr = self._vmax()  # validated here, so a bad value fails at construction
        for key in ("w_max", "w_min", "c1", "c2"):
            if not np.isfinite(float(self.params[key])):
                raise ValueError(f"pso: {key} must be a finite number, got {self.params[key]!r}")

    def _vmax(self) -> np.ndarray | None:
        vmax = self.params["vmax"]
        if vmax is None:
            return None
        v = np.asarray(vmax, dtype=float)
        if v.ndim > 1 or (v.ndim == 1 and v.size != self.dim) or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise ValueError(
                f"pso: vmax must be None, a positive float or a positive ({self.dim},) array, got {vmax!r}"
            )
        return np.broadcast_to(v, (self.dim,)).copy()

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        p = self.params
        w_max, w_min, c1, c2 = (float(p[k]) for k in ("w_max", "w_min", "c1", "c2"))
        vmax = self._vmax_arr
        n, d, t_max = self.pop_size, self.dim, self.max_iter
        lo, hi = self.lower, self.upper

        X = self._start(self._uniform(n))
        V = np.zeros((n, d))
        pbest = X.copy()
        pbest_f = np.full(n, np.inf)
        gbest = X[0].copy()
        gbest_f = np.inf
        for it in range(1, t_max + 1):
            np.minimum(np.maximum(X, lo, out=X), hi, out=X)
            f = yield X
            better = f < pbest_f
            pbest[better] = X[better]
            pbest_f[better] = f[better]
            k = int(np.argmin(f))
            if f[k] < gbest_f:
                gbest_f = float(f[k])
                gbest = X[k].copy()

            w = w_max - it * (w_max - w_min) / t_max
            r = self.rng.random((2, n, d))
            V *= w
            V += c1 * r[0] * (pbest - X)
            V += c2 * r[1] * (gbest - X)
            if vmax is not None:
                np.minimum(np.maximum(V, -vmax, out=V), vmax, out=V)
            X = X + V
            self._end_iteration()
