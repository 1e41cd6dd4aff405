"""The ask/tell core shared by every optimizer.

An algorithm is written once, as a generator that reads like its reference loop::

    def _search(self):
        X = self._uniform(self.pop_size)       # (pop, dim)
        f = yield X                            # one batched evaluation
        ...
        for t in range(1, self.max_iter + 1):
            X = update(X)                      # whole-population array maths
            f = yield X
            ...
            self._end_iteration()              # appends best-so-far to history

and :class:`Optimizer` turns that generator into ``ask()`` / ``tell(fitness)``. Algorithms that
evaluate twice in one iteration (greedy trial moves, opposition learning) just ``yield`` twice.

Budget exactness: when ``max_evals`` is set, ``ask()`` never hands out more rows than remain;
the rows the algorithm wanted but cannot have are told to it as ``+inf`` (worst, never
selected), they are not counted in ``nfev``, and the run is ``done`` afterwards.

Budgets drive the schedule. The limits a run obeys are the ones the caller set:

* ``max_iter`` given: exactly as before (the run ends after ``max_iter`` iterations or on the
  budget, whichever comes first);
* only ``max_evals`` given: the budget ends the run, whole. An algorithm whose constants follow a
  schedule over ``max_iter`` (``schedule_by_iteration``) runs it over the horizon the budget
  allows, :func:`optimizers.budget.budget_max_iter`: the fewest iterations whose complete run
  needs at least ``max_evals`` evaluations (:meth:`Optimizer.run_evaluations`, e.g. SDSCHO's
  ``N + 3N(T - 1)``), so the schedule reaches its end as the budget runs out. An algorithm
  without one (CMA-ES, the library adapters) gets no iteration cap (``max_iter = max_evals``,
  which cannot bind first: every iteration evaluates at least one row);
* neither: ``max_iter`` = :data:`DEFAULT_MAX_ITER` (500).

``stop`` names the limit that ended a run (``"max_evals"``, ``"max_iter"`` or ``"criterion"``:
the algorithm's own termination, see ``stop_reason``); ``history_nfev[i]`` is ``nfev`` at the
end of iteration ``i`` (as long as ``history``). A budget that runs out inside an iteration ends
that iteration there (it is counted in ``nit`` and recorded), so a budgeted run's
``history_nfev[-1]`` is its final ``nfev`` for every algorithm.

Non-finite fitness (NaN, +inf, -inf) is treated as the worst possible value, ``+inf``: it is
never recorded as the best and always loses a comparison. When no evaluation is finite,
``best_x`` is the FIRST candidate evaluated (``best_f`` stays ``+inf``), so a run always has a
point to report.

Starts (warm starts). ``init`` is an ``(k, dim)`` array (or one ``(dim,)`` point) of starting
points, ``1 <= k <= pop_size``, finite and inside ``[lower, upper]`` (a point outside the box is
refused, not clipped: clip it yourself when that is what you mean). The algorithm draws its
initial population as it always does (the same random numbers, so a run with a start consumes
the stream exactly as one without) and its first ``k`` rows are then replaced by ``init``
(:meth:`Optimizer._start`); CMA-ES and the library adapters, which have no initial population,
evaluate ``init`` first and start their search from it (their docstrings). Every start is
evaluated, so ``best_f <= min f(init)``: a start at the optimum is kept. Without ``init`` every
algorithm is unchanged, number for number.
"""

from __future__ import annotations

from collections.abc import Generator, Mapping
from typing import Any, ClassVar

import numpy as np

from optimizers.errors import ArgumentError, ArgumentTypeError

__all__ = ["DEFAULT_MAX_ITER", "Optimizer", "as_bounds", "as_generator", "as_start", "real_array"]

DEFAULT_MAX_ITER = 500  # main-loop iterations when the caller sets neither max_iter nor max_evals


def as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    """``np.random.Generator`` from an int seed >= 0, a Generator (used as is) or None (fresh entropy).

    A negative int raises ``ValueError`` and a bool or any other type ``TypeError``, both naming ``seed``.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        return np.random.default_rng()
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        if seed < 0:
            raise ValueError(f"seed must be a non-negative integer, a numpy.random.Generator or None, got {seed!r}")
        return np.random.default_rng(int(seed))
    raise TypeError(
        f"seed must be a non-negative integer, a numpy.random.Generator or None, got {seed!r} ({type(seed).__name__})"
    )


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` on one line, cut to ``limit`` characters (an array's repr spans many lines)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def real_array(value: Any, name: str, allowed: str) -> np.ndarray:
    """``value`` as a float64 array, or one ``ArgumentTypeError`` naming ``name`` for what is not
    real numbers (a string, None, a bool, complex numbers, a ragged list, objects), instead of
    numpy's "could not convert string to float" or a silently dropped imaginary part."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        return value.astype(np.float64, copy=False)
    if value is None or isinstance(value, (str, bytes, bool, np.bool_, dict, set)):
        raise ArgumentTypeError(f"{name}: got {_short(value)} ({type(value).__name__}); allowed: {allowed}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        raise ArgumentTypeError(
            f"{name}: got {_short(value)}, not a rectangular array of numbers; allowed: {allowed}"
        ) from None
    if arr.dtype.kind not in "iuf":
        raise ArgumentTypeError(f"{name}: got an array of dtype {arr.dtype} ({_short(value)}); allowed: {allowed}")
    return arr.astype(np.float64, copy=False)


def as_bounds(lower: Any, upper: Any, dim: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Validate and broadcast box bounds to two float64 ``(dim,)`` arrays.

    ``lower``/``upper`` are scalars or 1-D arrays; with two scalars ``dim`` is required.
    Raises ``ValueError`` naming the argument on shape mismatch, an empty box (dim 0), non-finite
    values, ``lower >= upper`` in any coordinate, or a width ``upper - lower`` that overflows float64
    (e.g. lower = -1e308, upper = 1e308: no candidate could be drawn inside such a box).
    """
    lo = real_array(lower, "lower", "a finite number or a 1-D (dim,) array of them")
    hi = real_array(upper, "upper", "a finite number or a 1-D (dim,) array of them")
    if dim is not None and (isinstance(dim, (bool, np.bool_)) or not isinstance(dim, (int, np.integer))):
        raise ArgumentTypeError(f"dim: got {_short(dim)}; allowed: an integer >= 1 or None")
    for name, arr in (("lower", lo), ("upper", hi)):
        if arr.ndim > 1:
            raise ArgumentError(f"{name} must be a scalar or a 1-D (dim,) array, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ArgumentError(f"{name} must be finite, got {arr}")
    sizes = {a.size for a in (lo, hi) if a.ndim == 1}
    if dim is not None:
        if int(dim) < 1:
            raise ArgumentError(f"dim must be >= 1, got {dim}")
        sizes.add(int(dim))
    if len(sizes) > 1:
        raise ArgumentError(
            f"lower, upper (and dim) disagree on the dimension: lower shape {lo.shape}, "
            f"upper shape {hi.shape}, dim {dim}"
        )
    if not sizes:
        raise ArgumentError("dim is required when lower and upper are both scalars")
    n = sizes.pop()
    if n < 1:
        raise ArgumentError("lower and upper must have at least one coordinate (dim >= 1), got empty arrays")
    lo = np.broadcast_to(lo, (n,)).astype(float)
    hi = np.broadcast_to(hi, (n,)).astype(float)
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        j = int(bad[0])
        raise ArgumentError(
            f"lower must be < upper in every coordinate; coordinate {j}: lower={lo[j]} >= upper={hi[j]}"
        )
    with np.errstate(over="ignore"):
        width = hi - lo
    wide = np.flatnonzero(~np.isfinite(width))
    if wide.size:
        j = int(wide[0])
        raise ArgumentError(
            f"upper - lower must be a finite float in every coordinate; coordinate {j}: "
            f"lower={lo[j]}, upper={hi[j]} (width overflows float64)"
        )
    return lo, hi


def as_start(init: Any, lower: np.ndarray, upper: np.ndarray, pop_size: int, name: str = "init") -> np.ndarray | None:
    """Validate starting points: None, or a ``(k, dim)`` float64 copy of ``init`` (a ``(dim,)`` point is
    one row). Raises :class:`optimizers.errors.ArgumentError` naming ``name`` for a wrong shape, more
    than ``pop_size`` rows, a non-finite value or a point outside ``[lower, upper]`` (refused, not clipped).
    """
    from optimizers.errors import ArgumentError

    if init is None:
        return None
    dim = lower.size
    try:
        X = np.array(init, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name} must be a ({dim},) point or a (k, {dim}) array of numbers, got {init!r}") from None
    if X.ndim == 1:
        X = X[None]
    if X.ndim != 2 or X.shape[1] != dim or X.shape[0] < 1:
        raise ArgumentError(
            f"{name} must be a ({dim},) point or a (k, {dim}) array with k >= 1, got shape {np.shape(init)}"
        )
    if X.shape[0] > pop_size:
        raise ArgumentError(f"{name} has {X.shape[0]} rows; allowed: at most pop_size = {pop_size}")
    bad = ~np.isfinite(X)
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise ArgumentError(f"{name} must be finite; row {i}, coordinate {j} is {X[i, j]}")
    out = (X < lower) | (X > upper)
    if out.any():
        i, j = (int(v) for v in np.argwhere(out)[0])
        raise ArgumentError(
            f"{name} must lie inside [lower, upper] (points outside are refused, not clipped); row {i}, "
            f"coordinate {j} is {X[i, j]}, allowed [{lower[j]}, {upper[j]}]"
        )
    return X


class Optimizer:
    """Base class: a population metaheuristic minimising a batched objective on a box.

    Parameters
    ----------
    lower, upper : float or array_like (dim,)
        Box bounds; every candidate from :meth:`ask` lies inside them.
    pop_size : int >= 1 or None
        Population size N (None: the algorithm's :meth:`default_pop_size`, 30 unless it says otherwise).
    max_iter : int >= 1 or None
        Main-loop iterations T_max (the run is ``done`` after it). None: set from the budget (see
        the module docstring: the schedule's horizon when only ``max_evals`` is given), else 500.
    seed : int, numpy.random.Generator or None
        The only source of randomness.
    max_evals : int >= 1 or None
        Hard budget of objective evaluations (rows told); never exceeded.
    dim : int, optional
        Required when both bounds are scalars.
    init : array_like (k, dim) or (dim,), optional
        Starting points, ``k <= pop_size`` (module docstring, "Starts"); None: the algorithm's own start.
    **params
        Algorithm constants overriding ``default_params`` (unknown names raise ``TypeError``).

    Attributes
    ----------
    best_x : (dim,) float64 array, best position seen (None before the first tell).
    best_f : float, its value (+inf before the first tell).
    nfev : int, evaluations told so far.  nit : int, completed iterations.
    history : list[float], best-so-far value after each completed iteration.
    history_nfev : list[int], ``nfev`` at the end of each completed iteration (as long as ``history``).
    stop_reason : str or None, why the run ended before ``max_iter``/``max_evals`` (e.g. CMA-ES's
    termination criteria), None otherwise.
    max_iter_given : bool, whether the caller set ``max_iter`` (False: derived, module docstring).
    """

    name: ClassVar[str] = "base"
    default_params: ClassVar[dict[str, Any]] = {}
    # True when constants follow a schedule over max_iter (PSO's inertia, SCHO's phases, AOA's MOA):
    # then max_iter shapes the search; False when it is only a cap (CMA-ES and the library adapters)
    schedule_by_iteration: ClassVar[bool] = True

    def __init__(
        self,
        lower: Any,
        upper: Any,
        pop_size: int | None = None,
        max_iter: int | None = None,
        seed: int | np.random.Generator | None = None,
        max_evals: int | None = None,
        dim: int | None = None,
        init: Any = None,
        **params: Any,
    ) -> None:
        self.lower, self.upper = as_bounds(lower, upper, dim)
        self.dim = self.lower.size
        if pop_size is None:
            pop_size = self.default_pop_size(self.dim)
        for label, value in (("pop_size", pop_size), ("max_iter", max_iter)):
            if label == "max_iter" and value is None:
                continue
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
                raise ArgumentError(
                    f"{label} must be an integer >= 1{' or None' if label == 'max_iter' else ''}, got {_short(value)}"
                )
        if max_evals is not None and (
            not isinstance(max_evals, (int, np.integer)) or isinstance(max_evals, (bool, np.bool_)) or max_evals < 1
        ):
            raise ArgumentError(f"max_evals must be an integer >= 1 or None, got {_short(max_evals)}")
        self.pop_size = int(pop_size)
        self.init = as_start(init, self.lower, self.upper, self.pop_size)
        self.max_evals = None if max_evals is None else int(max_evals)
        self.rng = as_generator(seed)
        unknown = sorted(set(params) - set(self.default_params))
        if unknown:
            allowed = ", ".join(sorted(self.default_params)) or "none"
            raise TypeError(f"{self.name}: unknown parameter(s) {unknown}; allowed: {allowed}")
        self.params: dict[str, Any] = {**self.default_params, **params}
        self.max_iter_given = max_iter is not None
        self.max_iter = self._horizon(max_iter)

        self.best_x: np.ndarray | None = None
        self.best_f: float = np.inf
        self.nfev = 0
        self.nit = 0
        self.history: list[float] = []
        self.history_nfev: list[int] = []
        self.stop_reason: str | None = None  # set by an algorithm that ends on its own criteria
        self._gen: Generator[np.ndarray, np.ndarray, None] = self._search()
        self._pending: np.ndarray | None = None  # the algorithm's full request
        self._granted = 0  # how many of its rows ask() handed out
        self._finished = False
        self._started = False
        self._next_request: np.ndarray | None = None

    # ------------------------------------------------------------------ public API
    @classmethod
    def default_pop_size(cls, dim: int) -> int:
        """The population used when ``pop_size`` is None (30; CMA-ES: 4 + floor(3 ln dim))."""
        return 30

    @classmethod
    def run_evaluations(cls, max_iter: int, pop_size: int, params: Mapping[str, Any]) -> int | None:
        """Evaluations a complete run of ``max_iter`` iterations needs (``pop_size`` per iteration here;
        subclasses with other counts override it), None when it is not fixed in advance (an algorithm
        without a schedule, ``schedule_by_iteration = False``). ``params`` are the full constants."""
        return int(pop_size) * int(max_iter) if cls.schedule_by_iteration else None

    def _horizon(self, max_iter: int | None) -> int:
        """``max_iter`` as given, else the budget's horizon (module docstring), else DEFAULT_MAX_ITER."""
        if max_iter is not None:
            return int(max_iter)
        if self.max_evals is None:
            return DEFAULT_MAX_ITER
        if not type(self).schedule_by_iteration:
            return self.max_evals  # no iteration cap: each iteration evaluates >= 1 row, the budget binds first
        from optimizers.budget import smallest_max_iter

        budget = self.max_evals

        def enough(t: int) -> bool:
            n = self.run_evaluations(t, self.pop_size, self.params)
            return n is not None and n >= budget

        return smallest_max_iter(enough)

    @property
    def budget_driven(self) -> bool:
        """True when only ``max_evals`` was given: the budget alone ends the run."""
        return self.max_evals is not None and not self.max_iter_given

    @property
    def stop(self) -> str | None:
        """Which limit ended the run: "max_evals", "max_iter", "criterion" (``stop_reason``); None while running."""
        if self.max_evals is not None and self.nfev >= self.max_evals:
            return "max_evals"
        if self.stop_reason is not None:
            return "criterion"
        if self.nit >= self.max_iter or self._finished:
            return "max_iter"
        return None

    @property
    def done(self) -> bool:
        """True once ``max_iter`` iterations ran or the evaluation budget is spent."""
        budget_spent = self.max_evals is not None and self.nfev >= self.max_evals
        return self._finished or budget_spent or self.nit >= self.max_iter

    @property
    def evals_left(self) -> int | None:
        return None if self.max_evals is None else self.max_evals - self.nfev

    def ask(self) -> np.ndarray:
        """Candidates to evaluate next: a fresh ``(n, dim)`` float64 array, ``1 <= n <= pop``-ish.

        Calling ``ask()`` twice without ``tell`` returns the same candidates again.
        """
        if self.done:
            raise RuntimeError(f"{self.name}: the run is done (nit={self.nit}, nfev={self.nfev}); nothing to ask")
        if self._pending is None:
            if not self._started:
                self._started = True
                self._next_request = self._advance(None)
            if self._next_request is None:
                raise RuntimeError(f"{self.name}: the run is done; nothing to ask")
            self._pending = np.asarray(self._next_request, dtype=float)
            if self._pending.ndim != 2 or self._pending.shape[1] != self.dim:
                raise AssertionError(f"{self.name} yielded shape {self._pending.shape}, expected (n, {self.dim})")
            left = self.evals_left
            self._granted = len(self._pending) if left is None else min(len(self._pending), left)
        return self._pending[: self._granted].copy()

    def tell(self, fitness: Any) -> None:
        """Report the objective values of the last ``ask()``: shape ``(n,)`` matching it."""
        if self._pending is None:
            raise RuntimeError(f"{self.name}: tell() called without a pending ask()")
        values = real_array(fitness, "fitness", f"({self._granted},) real numbers, one per row of ask()")
        f = values.reshape(-1) if values.ndim <= 1 else None
        if f is None or f.shape[0] != self._granted:
            shape = np.shape(fitness)
            raise ArgumentError(f"fitness must have shape ({self._granted},) to match ask(), got {shape}")
        f = np.where(np.isfinite(f), f, np.inf)
        full = np.full(len(self._pending), np.inf)
        full[: self._granted] = f
        self.nfev += self._granted
        X = self._pending
        if self._granted:
            k = int(np.argmin(f))
            if f[k] < self.best_f:
                self.best_f = float(f[k])
                self.best_x = X[k].copy()
            elif self.best_x is None:  # nothing finite yet: keep the first candidate evaluated
                self.best_x = X[0].copy()
        self._pending = None
        self._next_request = self._advance(full)
        if self.max_evals is not None and self.nfev >= self.max_evals and self.nfev > self._recorded_nfev():
            # the budget ran out inside an iteration that evaluates more than once (SDSCHO's
            # trial moves): that iteration is the run's last, so the history ends at the final
            # nfev for every algorithm (it stopped at the previous iteration's 750 of 777)
            self._end_iteration()

    def _recorded_nfev(self) -> int:
        return self.history_nfev[-1] if self.history_nfev else 0

    def _advance(self, fitness: Any) -> np.ndarray | None:
        """Run the algorithm's generator up to its next request (None once it has returned)."""
        try:
            return self._gen.send(fitness)
        except StopIteration:
            self._finished = True
            return None

    # ------------------------------------------------------------ for subclasses
    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:  # pragma: no cover - abstract
        raise NotImplementedError
        yield

    def _end_iteration(self) -> None:
        """Call once at the end of every main-loop iteration."""
        self.nit += 1
        self.history.append(self.best_f)
        self.history_nfev.append(self.nfev)

    def _start(self, X: np.ndarray) -> np.ndarray:
        """The initial population ``X`` (n, dim), drawn by the algorithm, with its first ``k`` rows
        replaced by ``init`` (in place; unchanged without ``init``)."""
        if self.init is not None:
            X[: len(self.init)] = self.init
        return X

    def _uniform(self, n: int, lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> np.ndarray:
        """``(n, dim)`` uniform draws in ``[lower, upper)`` (the search box by default)."""
        lo = self.lower if lower is None else lower
        hi = self.upper if upper is None else upper
        return lo + self.rng.random((n, self.dim)) * (hi - lo)

    def _clip(self, X: np.ndarray) -> np.ndarray:
        return np.clip(X, self.lower, self.upper)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(dim={self.dim}, pop_size={self.pop_size}, max_iter={self.max_iter}, "
            f"max_evals={self.max_evals}, params={self.params})"
        )
