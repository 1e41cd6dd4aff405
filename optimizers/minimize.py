"""``minimize``: the convenience loop over ask/tell, returning a scipy-style result."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult

from optimizers.base import Optimizer, real_array
from optimizers.errors import ArgumentError
from optimizers.registry import create

__all__ = ["minimize"]


def minimize(
    objective: Callable[[np.ndarray], Any],
    lower: Any,
    upper: Any,
    algorithm: str = "sdscho",
    pop_size: int | None = None,
    max_iter: int | None = None,
    seed: int | np.random.Generator | None = 0,
    max_evals: int | None = None,
    callback: Callable[[Optimizer], Any] | None = None,
    dim: int | None = None,
    x0: Any = None,
    init: Any = None,
    **params: Any,
) -> OptimizeResult:
    """Minimise a batched ``objective`` over the box ``[lower, upper]``.

    Parameters
    ----------
    objective : callable
        ``objective(X)`` with ``X`` a ``(n, dim)`` float64 array returns ``(n,)`` values. Non-finite
        values are treated as the worst possible (+inf).
    lower, upper : float or (dim,) array_like
        Box bounds (``dim`` is required when both are scalars).
    algorithm : str
        One of :func:`optimizers.available`.
    pop_size : int >= 1 or None
        Population size (None: the algorithm's default, 30; CMA-ES: 4 + floor(3 ln dim)).
    max_iter : int >= 1 or None
        Main-loop iterations. None (default): with ``max_evals`` the budget alone ends the run and an
        algorithm's schedule runs over the horizon it allows (:mod:`optimizers.base`); without, 500.
    seed : int, numpy.random.Generator or None
        Same seed, same numbers.
    max_evals : int >= 1 or None
        Hard budget of objective evaluations; never exceeded.
    callback : callable, optional
        ``callback(opt)`` after each completed iteration; returning True stops the run.
    x0 : (dim,) array_like, optional
        A starting point: the first row of the starting points (before ``init``'s rows). Every
        algorithm evaluates it, so ``fun <= objective(x0)``; CMA-ES and pycma also start their
        mean there (:mod:`optimizers.cmaes`, "Warm starts"). The string ``"random"`` is CMA-ES's
        ``x0`` parameter (a uniform mean), passed on as before.
    init : (k, dim) array_like, optional
        Starting points completed by the algorithm's own sampling (:mod:`optimizers.base`,
        "Starts"); with ``x0``, ``1 + k <= pop_size``. Points must be finite and inside the box
        (refused with :class:`optimizers.errors.ArgumentError` otherwise, never clipped).
    **params
        Algorithm constants (see each algorithm's ``default_params``).

    Returns
    -------
    scipy.optimize.OptimizeResult
        ``x`` (dim,), ``fun``, ``nfev``, ``nit``, ``history`` (best-so-far per iteration, (nit,)),
        ``history_nfev`` (evaluations spent by each iteration's end, (nit,) int), ``seconds`` (wall
        time), ``algorithm``, ``success`` (a finite value was found), ``stop`` (the limit that ended
        the run: "max_evals", "max_iter", "criterion" -- the algorithm's own, see ``message`` -- or
        "callback") and ``message``. When no evaluation was finite, ``x`` is the first candidate
        evaluated, ``fun`` is +inf and ``message`` says so.
    """
    if isinstance(x0, str):  # CMA-ES's x0="random": a parameter, not a point
        params["x0"] = x0
    elif x0 is not None:
        point = real_array(x0, "x0", "a (dim,) point of real numbers")
        if point.ndim != 1:
            raise ArgumentError(f"x0 must be a (dim,) point, got shape {point.shape}")
        if init is not None:
            try:
                point = np.vstack([point[None], np.atleast_2d(np.asarray(init, dtype=float))])
            except (TypeError, ValueError):
                raise ArgumentError(
                    f"init must be a (k, {point.size}) array to follow x0 ({point.size} numbers), got shape {np.shape(init)}"
                ) from None
        init = point
    opt = create(
        algorithm,
        lower,
        upper,
        pop_size=pop_size,
        max_iter=max_iter,
        seed=seed,
        max_evals=max_evals,
        dim=dim,
        init=init,
        **params,
    )
    start = time.perf_counter()
    stopped = False
    seen_iter = 0
    while not opt.done:
        X = opt.ask()
        f = real_array(objective(X), "objective", f"({len(X)},) real numbers for X of shape {X.shape}")
        if f.shape != (len(X),):
            raise ArgumentError(f"objective must return shape ({len(X)},) for X of shape {X.shape}, got {f.shape}")
        opt.tell(f)
        if callback is not None and opt.nit > seen_iter:
            seen_iter = opt.nit
            if callback(opt):
                stopped = True
                break
    seconds = time.perf_counter() - start
    stop = "callback" if stopped else (opt.stop or "max_iter")
    if stop == "callback":
        message = "stopped by callback"
    elif stop == "max_evals":
        message = "evaluation budget spent"
    elif stop == "criterion":
        message = str(opt.stop_reason)
    else:
        message = "iteration limit reached" + ("" if opt.max_iter_given else f" (the default max_iter={opt.max_iter})")
    if not np.isfinite(opt.best_f):
        message += f"; no finite objective value in {opt.nfev} evaluations (x is the first candidate evaluated)"
    return OptimizeResult(
        x=None if opt.best_x is None else opt.best_x.copy(),
        fun=float(opt.best_f),
        nfev=int(opt.nfev),
        nit=int(opt.nit),
        history=np.asarray(opt.history, dtype=float),
        history_nfev=np.asarray(opt.history_nfev, dtype=np.int64),
        seconds=seconds,
        algorithm=opt.name,
        success=bool(np.isfinite(opt.best_f)),
        stop=stop,
        message=message,
    )
