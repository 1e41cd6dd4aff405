"""Adapters that drive the reference libraries through our ask/tell core: ``pycma`` and ``ngopt``.

Both are optional extras (``pip install 'uavplan[cma]'``, ``pip install 'uavplan[nevergrad]'``);
the library is imported when the optimizer is built, and :mod:`optimizers.registry` lists the
name only when the library is installed. Both hand out every candidate inside the box, never exceed ``max_evals`` and draw
every random number from the optimizer's ``numpy.random.Generator`` (no global state is touched).

* ``pycma``: pycma's ``cma.CMAEvolutionStrategy`` with its defaults (active CMA, CSA,
  ``BoundTransform``) on the caller's box: ``bounds = [lower, upper]``, the initial mean in its
  units and ``CMA_stds = upper - lower`` (so ``sigma0`` is a fraction of each coordinate's width,
  as for ``cmaes``); ``margins="unit"`` runs it on the box rescaled to ``[0, 1]`` instead (the
  behaviour before 2026-12-17: pycma's boundary margins, ``0.05 max(|bound|, 1)``, are not scale
  invariant, and on BBOB's [-5, 5] the unit box's wider margins cost it about 28 % more evaluations
  to 1e-8 on f10, ``scripts/bench_cmaes.py``). ``popsize = pop_size`` (None: pycma's and our default
  ``4 + floor(3 ln dim)``), initial mean ``x0`` and step ``sigma0`` exactly as for ``cmaes``
  (:func:`optimizers.cmaes.unit_start`; default the box centre and 0.3 of the width). Sampling
  uses pycma's ``randn`` option fed by our Generator (``seed=nan``: pycma leaves numpy's global
  generator alone). A warm start (``init``) is evaluated first and the first mean is its best row,
  as for ``cmaes`` (:func:`optimizers.cmaes.evaluate_start`). pycma's own termination criteria end a run (its ``maxiter``/``maxfevals`` are
  switched off; ours apply); ``restarts=N`` starts a new ``CMAEvolutionStrategy`` with ``popsize``
  times ``incpopsize`` and a uniformly drawn mean, the same IPOP rule as ``cmaes``. A truncated
  last generation (fewer evaluations left than ``popsize``) hands out only what remains and is
  not told to pycma (its ``tell`` needs the whole generation, and the run is over). pycma's ``ask``
  and ``tell`` run with BLAS on one thread, as ``cmaes`` does (:func:`optimizers.cmaes.one_blas_thread`). ``dim`` must be
  >= 2: pycma 4.6's std cap fails on a 1-D box ("not yet initialized (dimension needed)").
* ``ngopt``: nevergrad's ``NGOpt`` on ``ng.p.Array(shape=(dim,), lower=0, upper=1)`` with
  ``budget = min(max_evals, pop_size * max_iter)`` and ``num_workers = pop_size``: each iteration
  asks ``pop_size`` candidates (fewer when the budget has fewer left), evaluates them in one
  batch and tells each. NGOpt picks its sub-optimizer from the dimension, budget and
  ``num_workers`` (at 90-D, budget 15,000 and 30 workers: CMA); ``opt.selected`` names it. The
  parametrization's ``random_state`` is a ``numpy.random.RandomState`` seeded from our Generator.
  A warm start (``init``) is handed to NGOpt's ``suggest`` before the first ask: its rows are the
  first candidates asked and evaluated.
"""

from __future__ import annotations

import builtins
import importlib
import math
import warnings
from collections.abc import Generator
from typing import Any, ClassVar

import numpy as np

from optimizers.base import Optimizer
from optimizers.cmaes import check_cma_params, evaluate_start, one_blas_thread, restart_limit, unit_start
from optimizers.registry import OPTIONAL, MissingLibraryError

__all__ = ["PyCMA", "NGOpt"]


def _import(name: str) -> Any:
    """Import the library of adapter ``name`` or raise :class:`MissingLibraryError` naming the extra."""
    _, lib, extra = OPTIONAL[name]
    try:
        return importlib.import_module(lib)
    except ImportError as exc:
        raise MissingLibraryError(
            f"algorithm {name!r} needs the optional library {lib!r}, which is not "
            f"installed: pip install 'uavplan[{extra}]' ({exc})"
        ) from None


def _scalar(x: Any = 0.0) -> float:
    """``float`` as numpy < 2.4 had it: a size-1 array converts to its element."""
    if isinstance(x, np.ndarray) and x.size == 1:
        x = x.reshape(()).item()
    return builtins.float(x)


def _nevergrad_numpy24_shim() -> None:
    """nevergrad 1.0.12's meta-model (``optimization/metamodel.py``, used by NGOpt's portfolios in
    low dimensions) evaluates its surrogate with ``float(model.predict(x[None, :]))`` on a (1,)
    array: a DeprecationWarning since numpy 1.25 (nevergrad issue #1612), a TypeError since numpy
    2.4. This gives that one module a ``float`` with the old behaviour (size-1 arrays only; larger
    ones still raise), so NGOpt runs unchanged on numpy >= 2.4."""
    from nevergrad.optimization import metamodel

    if "float" not in vars(metamodel):
        metamodel.float = _scalar


class _UnitBoxAdapter(Optimizer):
    """Shared mapping between the unit cube the libraries search and the box."""

    schedule_by_iteration: ClassVar[bool] = False  # max_iter only caps the run

    def _to_box(self, U: np.ndarray) -> np.ndarray:
        X = self.lower + np.asarray(U, dtype=float) * (self.upper - self.lower)
        return np.minimum(np.maximum(X, self.lower, out=X), self.upper, out=X)

    def _batch(self, size: int) -> int:
        """How many of ``size`` wanted candidates the budget still allows."""
        left = self.evals_left
        return size if left is None else min(size, left)


class PyCMA(_UnitBoxAdapter):
    """pycma's ``CMAEvolutionStrategy`` behind the ask/tell core (``x0``, ``sigma0``, ``restarts``,
    ``incpopsize`` as for ``cmaes``)."""

    name: ClassVar[str] = "pycma"
    default_params: ClassVar[dict[str, Any]] = {
        "x0": None,
        "sigma0": 0.3,
        "restarts": None,
        "incpopsize": 2,
        "margins": "box",
    }

    @classmethod
    def default_pop_size(cls, dim: int) -> int:
        return 4 + int(3 * math.log(dim))

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._cma = _import("pycma")
        if self.dim < 2:  # its std cap (_stds_into_limits) raises "not yet initialized" on a 1-D box
            raise ValueError(
                "pycma: dim must be >= 2 (pycma 4.6's bound handling fails on a 1-D box); use cmaes for 1-D problems"
            )
        check_cma_params(self)
        if self.params["margins"] not in ("box", "unit"):
            raise ValueError(
                f"pycma: margins must be 'box' (pycma on the caller's box) or 'unit' (on the unit box), "
                f"got {self.params['margins']!r}"
            )
        self._native = self.params["margins"] == "box"
        self.restart_log: list[dict[str, Any]] = []

    def _strategy(self, popsize: int, mean: np.ndarray) -> Any:
        rng = self.rng
        width = self.upper - self.lower
        if self._native:  # pycma on the caller's box: bounds, x0 in its units, sigma0 per coordinate times width
            space: dict[str, Any] = {"bounds": [self.lower.tolist(), self.upper.tolist()], "CMA_stds": width.tolist()}
            mean = self.lower + mean * width
        else:
            space = {"bounds": [0.0, 1.0]}
        opts = {
            "popsize": popsize,
            **space,
            "seed": np.nan,
            "randn": lambda *shape: rng.standard_normal(shape),
            "maxiter": np.inf,
            "maxfevals": np.inf,
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
            "verb_time": False,
            "signals_filename": "",
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # pycma comments on options it re-evaluates
            return self._cma.CMAEvolutionStrategy(mean.tolist(), float(self.params["sigma0"]), opts)

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        lam = self.pop_size
        restarts = restart_limit(self)
        run = 0
        warm = yield from evaluate_start(self)
        while True:
            start_evals = self.nfev
            es = self._strategy(lam, unit_start(self, run, warm))
            reason = None
            while self.nit < self.max_iter:
                k = self._batch(lam)
                if k <= 0:
                    break
                with one_blas_thread():  # as for cmaes: pycma's small matrices on one BLAS thread
                    U = np.asarray(es.ask(), dtype=float)
                f = yield (self._clip(U[:k].copy()) if self._native else self._to_box(U[:k]))
                self._end_iteration()
                if k < len(U):
                    break
                with warnings.catch_warnings(), one_blas_thread():
                    warnings.simplefilter("ignore")  # pycma's notes on flat fitness etc.
                    es.tell(list(U), f.tolist())
                stop = {key: v for key, v in es.stop().items() if key not in ("maxiter", "maxfevals")}
                if stop:
                    reason = ", ".join(stop)
                    break
            self.restart_log.append({"pop_size": lam, "evaluations": self.nfev - start_evals, "reason": reason})
            if reason is None:
                return
            if run >= restarts:
                break
            run += 1
            lam = int(round(lam * float(self.params["incpopsize"])))
        self.stop_reason = f"pycma: stopped on {reason} after {run} restart(s)"


class NGOpt(_UnitBoxAdapter):
    """nevergrad's ``NGOpt`` behind the ask/tell core: ``pop_size`` candidates per batch."""

    name: ClassVar[str] = "ngopt"
    default_params: ClassVar[dict[str, Any]] = {}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._ng = _import("ngopt")
        _nevergrad_numpy24_shim()
        budget = self.pop_size * self.max_iter
        self.budget = budget if self.max_evals is None else min(budget, self.max_evals)
        self.selected: str | None = None

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        ng = self._ng
        param = ng.p.Array(shape=(self.dim,), lower=0.0, upper=1.0)
        param.random_state = np.random.RandomState(int(self.rng.integers(2**32)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            opt = ng.optimizers.NGOpt(parametrization=param, budget=self.budget, num_workers=self.pop_size)
            self.selected = type(opt.optim).__name__ if hasattr(opt, "optim") else None
            if self.init is not None:  # the starts first: NGOpt's suggest() hands them out on its next asks
                for row in (self.init - self.lower) / (self.upper - self.lower):
                    opt.suggest(np.clip(row, 0.0, 1.0))
            while self.nit < self.max_iter:
                k = self._batch(self.pop_size)
                if k <= 0:
                    return
                cands = [opt.ask() for _ in range(k)]
                X = self._to_box(np.array([c.value for c in cands], dtype=float))
                if self.nit == 0 and self.init is not None:  # the suggested starts, exactly (not via the unit box)
                    m = min(len(self.init), k)
                    X[:m] = self.init[:m]
                f = yield X
                for c, v in zip(cands, f, strict=True):
                    opt.tell(c, float(v) if np.isfinite(v) else float(np.finfo(float).max))
                self._end_iteration()
