"""CMA-ES: the (mu/mu_w, lambda) covariance matrix adaptation evolution strategy, with IPOP restarts.

References: N. Hansen, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772 (2016/2023),
Table 1 and Fig. 6 (the algorithm and its default parameters); pycma's ``purecma.py`` (the
reading code of the same algorithm: lazy eigendecomposition, the step-size cap, termination);
A. Auger & N. Hansen, "A restart CMA evolution strategy with increasing population size", CEC 2005
(IPOP). One generation, in the tutorial's notation (all of it whole-population array maths)::

    z_k ~ N(0, I),  y_k = B D z_k,  x_k = m + sigma y_k            k = 1..lambda   (one batch)
    sort by f;  y_w = sum_{i<=mu} w_i y_{i:lambda};  m <- m + c_m sigma y_w
    p_s <- (1 - c_s) p_s + sqrt(c_s (2 - c_s) mu_eff) C^-1/2 y_w             (C^-1/2 y_w = B z_w)
    h_s = ||p_s|| / sqrt(1 - (1 - c_s)^(2 g)) < (1.4 + 2/(n+1)) E||N(0,I)||
    p_c <- (1 - c_c) p_c + h_s sqrt(c_c (2 - c_c) mu_eff) y_w
    w°_i = w_i (w_i >= 0),  w_i n / ||C^-1/2 y_i:lambda||^2 (w_i < 0)
    C <- (1 + c_1 d(h_s) - c_1 - c_mu sum w_j) C + c_1 p_c p_c' + c_mu sum_i w°_i y_i y_i'
    sigma <- sigma exp(min(1, c_s/d_s (||p_s|| / E||N(0,I)|| - 1)))

with the tutorial's defaults: ``lambda = 4 + floor(3 ln n)`` (``pop_size=None``), ``mu =
floor(lambda/2)``, ``w'_i = ln((lambda+1)/2) - ln i`` for all ``i`` (positive weights normalised to
sum 1; the negative ones scaled by ``min(alpha_mu-, alpha_mueff-, alpha_posdef-)``: the
tutorial's active CMA, which is also pycma's default), ``c_c = (4 + mu_eff/n)/(n + 4 + 2 mu_eff/n)``,
``c_s = (mu_eff + 2)/(n + mu_eff + 5)``, ``c_1 = 2/((n + 1.3)^2 + mu_eff)``, ``c_mu = min(1 - c_1,
2 (mu_eff - 2 + 1/mu_eff)/((n + 2)^2 + mu_eff))``, ``d_s = 1 + 2 max(0, sqrt((mu_eff-1)/(n+1)) - 1)
+ c_s``, ``c_m = 1``. ``active=False`` zeroes the negative weights (``purecma.py``'s default).
The ``min(1, .)`` cap on the log step-size change is ``purecma.py``'s and pycma's.

Lazy eigendecomposition (``purecma.py``): ``C = B D^2 B'`` is recomputed only when more than
``0.5 n lambda / (c_1 + c_mu) / n^2`` evaluations passed since the last one (about every
``0.5 / (n (c_1 + c_mu))`` generations, 5-6 at n = 90), so a generation costs O(lambda n^2).

**Search space and bounds.** The search runs on the box rescaled to the unit cube
``u = (x - lower) / (upper - lower)`` (so one step size fits every coordinate, as pycma advises
for variables of different ranges), with pycma's default boundary handler ``BoundTransform``:
the distribution lives on an unbounded genotype ``g`` and each candidate is ``u =
T(g)``, the periodic piecewise linear/quadratic map of pycma's
``BoxConstraintsLinQuadTransformation`` (identity on ``[0.05, 0.95]``, quadratic up to each bound,
mirrored and periodic beyond), so every candidate handed out is inside the box (a final clip
guards against the last ulp of ``lower + u (upper - lower)``). The margins are pycma's for the
CALLER's box (``margins="box"``, default): pycma's margin ``min(w/2, 0.05 max(|bound|, 1))`` of
``[lower, upper]`` in units of the width ``w`` (:func:`box_margins`), so the search is pycma's
with ``bounds=[lower, upper]``, ``x0`` and ``sigma0 = 0.3 w`` in the box's units. (pycma's
margins are not scale invariant: on BBOB's [-5, 5] they are 2.5 % of the width, on the unit box
5 %; ``margins="unit"``, the handling before 2026-12-17, took the unit box's and needed about
1.3x pycma's evaluations to reach 1e-8 on f10, ``scripts/bench_cmaes.py``.) What still differs
from pycma: the tutorial's step-size constants (pycma 4 retunes ``c_s``/``d_s``) and the
termination thresholds applied in unit-box units. The fitness of ``x`` is credited to
its genotype; as in pycma, a coordinate's standard deviation ``sigma sqrt(C_ii)`` is capped at
1/3 of the box width (pycma's ``maxstd_boundrange``; applied by rescaling row and column ``i``
of ``C``).

Defaults: ``x0`` = the box centre (or a ``(dim,)`` point in the box in the original units, or
``"random"``: uniform in the box), ``sigma0 = 0.3`` in units of the box width (0.3 of every
coordinate's range).

**Warm starts** (``init``, :mod:`optimizers.base`; ``optimizers.minimize(..., x0=point)`` passes the
point as ``init``). The starting points are evaluated first, in one batch of ``k`` rows that counts
in ``nfev`` but is not a generation (so ``best_f <= min f(init)``), and the first run's mean is
the best of them (the ``x0`` parameter, when also given, wins: it is the mean and ``init`` only
evaluated), with the given ``sigma0``. Restarts after a warm start follow the IPOP rule below
unchanged: a uniform mean, ``sigma0``, ``lambda`` times ``incpopsize``. A refinement that must stay
near its start therefore sets ``restarts=0`` and a small ``sigma0`` (0.01-0.1 of the box).

**Termination and restarts.** After each generation the run stops on pycma's criteria with its
default thresholds: ``tolfun`` (range of this generation's values and of the best values of the
last ``10 + ceil(30 n / lambda)`` generations below 1e-11), ``tolfunhist`` (that history's range
below 1e-12 after 10 generations), ``tolx`` (every ``sigma sqrt(C_ii)`` and ``sigma |p_c,i|`` below
1e-11, unit-box units), ``tolconditioncov`` (condition number of C above 1e14), ``noeffectaxis``
and ``noeffectcoord`` (Auger & Hansen 2005). ``restarts=N`` (IPOP) then starts again up to N
times (``restarts=None``, the default: until the budget is spent when the caller gave only
``max_evals``, none otherwise), each time with ``lambda`` multiplied by ``incpopsize`` (2), the
step size ``sigma0`` and a mean drawn uniformly in the box (as in Auger & Hansen 2005); ``opt.restart_log`` records each
start (population, evaluations used, reason). Without restarts left the run ends and
``stop_reason`` says why (``nfev`` may then be below ``max_evals``).

**Budgets.** ``max_iter`` counts generations over all restarts (none given with a ``max_evals``:
no generation cap, the budget ends the run); ``max_evals`` is exact: when fewer
than ``lambda`` evaluations remain, the last generation is sampled in full (the random stream
does not depend on the budget) but only its first ``evals_left`` candidates are handed out and
evaluated; they count for the best point, and no distribution update follows (the run is over,
and an update from a truncated ranking would not be CMA-ES's).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Generator
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from optimizers.base import Optimizer

__all__ = [
    "CMAES",
    "CMAParameters",
    "check_cma_params",
    "evaluate_start",
    "linquad_transform",
    "restart_limit",
    "unit_start",
]

MAXSTD_BOUNDRANGE = 1.0 / 3.0  # pycma's maxstd_boundrange: a std above 1/3 of the range is capped
_BLAS: list[Any] = []  # the threadpoolctl controller, made on first use


def one_blas_thread() -> Any:
    """Context that holds BLAS to one thread while CMA-ES does its own linear algebra.

    The matrices are small (n x n, lambda x n): a multi-threaded OpenBLAS only adds
    synchronisation, and on a loaded machine that costs several times the work (a 30-D run of
    15,000 evaluations took 17.5 s instead of 2.3 s at a load of 10 on 2 cores). Held only
    between two ``yield``s, so the user's objective keeps its threads. Without threadpoolctl (it
    comes with the ``nevergrad`` extra) BLAS keeps its default.
    """
    ctl = _controller()
    return contextlib.nullcontext() if ctl is None else ctl.limit(limits=1, user_api="blas")


def _controller() -> Any:
    """The process's threadpoolctl ``ThreadpoolController`` (made on first use), None without threadpoolctl."""
    if not _BLAS:
        try:
            from threadpoolctl import ThreadpoolController

            _BLAS.append(ThreadpoolController())
        except ImportError:
            _BLAS.append(None)
    return _BLAS[0]


class BlasPin:
    """BLAS held to one thread between two ``yield`` s of a run, cheaply.

    The BLAS libraries are looked up once per run (threadpoolctl's ``select``, tens of
    microseconds); :meth:`pin` and :meth:`unpin` then only call each library's
    ``set_num_threads`` (one C call), once per generation: pinned when the run resumes after a
    ``yield``, restored before the next, so the user's objective keeps its threads. (The
    previous per-block ``ThreadpoolController.limit`` contexts cost about 20 us each, a quarter
    of the run's own time at 10-40 dimensions.) Without threadpoolctl it does nothing.
    """

    def __init__(self) -> None:
        ctl = _controller()
        self._libs = [] if ctl is None else list(ctl.select(user_api="blas").lib_controllers)
        self._saved: list[int] | None = None

    def pin(self) -> None:
        if self._libs and self._saved is None:
            self._saved = [lib.num_threads for lib in self._libs]
            for lib, n in zip(self._libs, self._saved, strict=True):
                if n != 1:
                    lib.set_num_threads(1)

    def unpin(self) -> None:
        if self._saved is not None:
            for lib, n in zip(self._libs, self._saved, strict=True):
                if n != 1:
                    lib.set_num_threads(n)
            self._saved = None


def _margin(bound: Any, lb: Any, ub: Any) -> Any:
    """pycma's ``linquad_margin_width`` (``margin_width2``): ``min((ub-lb)/2, 0.05 max(|bound|, 1))``."""
    return np.minimum((ub - lb) / 2.0, 0.05 * np.maximum(np.abs(bound), 1.0))


def box_margins(lower: np.ndarray, upper: np.ndarray) -> tuple[Any, Any]:
    """pycma's margins of the box ``[lower, upper]`` (:func:`_margin`) in units of its width, i.e. on
    the unit box the search runs in: floats when every coordinate has the same, else (n,) arrays."""
    w = upper - lower
    al, au = _margin(lower, lower, upper) / w, _margin(upper, lower, upper) / w
    if np.all(al == al[0]) and np.all(au == au[0]):
        return float(al[0]), float(au[0])
    return al, au


def linquad_transform(
    G: np.ndarray, lower: Any = 0.0, upper: Any = 1.0, margins: tuple[Any, Any] | None = None
) -> np.ndarray:
    """pycma's ``BoxConstraintsLinQuadTransformation`` on a whole population: ``(..., n)`` -> in ``[lower, upper]``.

    Periodic (period ``2 (ub - lb + al + au)``), mirrored at ``lb - al`` and ``ub + au``,
    quadratic on ``[lb - al, lb + al]`` and ``[ub - au, ub + au]`` and the identity in between,
    with pycma's margins ``al``, ``au`` (:func:`_margin`; ``margins=(al, au)`` gives them, e.g.
    :func:`box_margins` of the caller's box for the unit box). Tested against pycma's class.
    """
    y = np.array(G, dtype=float, copy=True)
    lb: Any = np.asarray(lower, dtype=float)
    ub: Any = np.asarray(upper, dtype=float)
    if lb.ndim == 0 and ub.ndim == 0:  # plain floats: 0-d array arithmetic would cost more than the passes
        lb, ub = float(lb), float(ub)
    al: Any
    au: Any
    if margins is not None:
        al, au = margins
    elif isinstance(lb, float) and isinstance(ub, float):
        al, au = float(_margin(np.float64(lb), lb, ub)), float(_margin(np.float64(ub), lb, ub))
    else:
        al, au = _margin(lb, lb, ub), _margin(ub, lb, ub)
    lo_y, hi_y = y.min(initial=np.inf), y.max(initial=-np.inf)
    if lo_y >= np.max(lb + al) and hi_y <= np.min(ub - au):  # all in the identity region (the usual case)
        return y
    start = lb - 2 * al - (ub - lb) / 2.0
    period = 2 * (ub - lb + al + au)
    # whole-array passes (cheaper than indexing the entries that move): shift far entries into
    # one period, mirror at ub + au and lb - al, then the two quadratic pieces
    if lo_y < np.min(start) or hi_y > np.max(start + period):
        far = (y < start) | (y > start + period)
        y = np.where(far, y - period * np.floor((y - start) / period), y)
    y = np.where(y > ub + au, 2 * (ub + au) - y, y)
    y = np.where(y < lb - al, 2 * (lb - al) - y, y)
    y = np.where(y < lb + al, lb + (y - (lb - al)) ** 2 / (4 * al), y)
    return np.where(y > ub - au, ub - (y - (ub + au)) ** 2 / (4 * au), y)


@dataclass(frozen=True)
class CMAParameters:
    """The tutorial's default strategy parameters for dimension ``n`` and population ``lam``."""

    n: int
    lam: int
    mu: int
    weights: np.ndarray  # (lam,): positive (sum 1) for the mu best, negative (active) or 0 after
    mueff: float
    cc: float
    cs: float
    c1: float
    cmu: float
    damps: float
    chi_n: float  # E||N(0, I)||
    lazy_gap_evals: float

    @classmethod
    def default(cls, n: int, lam: int, active: bool = True) -> CMAParameters:
        mu = lam // 2
        raw = math.log((lam + 1) / 2.0) - np.log(np.arange(1, lam + 1))
        pos, neg = raw[:mu], raw[mu:]
        mueff = pos.sum() ** 2 / (pos**2).sum()
        cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
        cs = (mueff + 2) / (n + mueff + 5)
        c1 = 2 / ((n + 1.3) ** 2 + mueff)
        cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
        damps = 1 + 2 * max(0.0, math.sqrt((mueff - 1) / (n + 1)) - 1) + cs
        weights = np.zeros(lam)
        weights[:mu] = pos / pos.sum()
        neg_sum = -neg[neg < 0].sum()
        if active and neg_sum > 0 and cmu > 0:  # (cmu = 0 at lambda = 2: no rank-mu update to make active)
            mueff_neg = neg.sum() ** 2 / (neg**2).sum()
            alpha_mu = 1 + c1 / cmu
            alpha_mueff = 1 + 2 * mueff_neg / (mueff + 2)
            alpha_posdef = (1 - c1 - cmu) / (n * cmu)
            scale = min(alpha_mu, alpha_mueff, alpha_posdef) / neg_sum
            weights[mu:] = np.where(neg < 0, neg * scale, 0.0)
        chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n**2))
        lazy = 0.5 * n * lam / (c1 + cmu) / n**2
        return cls(n, lam, mu, weights, float(mueff), cc, cs, c1, cmu, damps, chi_n, lazy)


def _spread(values: Any) -> float:
    """max - min of finite values; +inf when any value is non-finite (never "flat")."""
    v = np.asarray(values, dtype=float)
    return float(v.max() - v.min()) if np.all(np.isfinite(v)) else np.inf


def check_cma_params(opt: Optimizer) -> None:
    """Validate the options shared by ``cmaes`` and the ``pycma`` adapter (one error naming each)."""
    p = opt.params
    if opt.pop_size < 2:
        raise ValueError(
            f"{opt.name}: pop_size must be >= 2 (CMA-ES recombines mu = pop_size // 2 >= 1), got {opt.pop_size}"
        )
    s = p["sigma0"]
    if isinstance(s, bool) or not isinstance(s, (int, float, np.integer, np.floating)) or not (0 < s < np.inf):
        raise ValueError(
            f"{opt.name}: sigma0 must be a positive finite number (a fraction of the box width), got {s!r}"
        )
    r = p["restarts"]
    if r is not None and (isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 0):
        raise ValueError(
            f"{opt.name}: restarts must be an integer >= 0 or None (until the budget is spent when "
            f"only max_evals is given, else 0), got {r!r}"
        )
    inc = p["incpopsize"]
    if isinstance(inc, bool) or not isinstance(inc, (int, float, np.integer, np.floating)) or not (1 < inc < np.inf):
        raise ValueError(f"{opt.name}: incpopsize must be a finite number > 1, got {inc!r}")
    x0 = p["x0"]
    if x0 is None or (isinstance(x0, str) and x0 == "random"):
        return
    try:
        arr = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if (
        arr is None
        or arr.shape not in ((), (opt.dim,))
        or not np.all(np.isfinite(arr))
        or np.any(arr < opt.lower)
        or np.any(arr > opt.upper)
    ):
        raise ValueError(
            f"{opt.name}: x0 must be None (the box centre), 'random' or a finite ({opt.dim},) point "
            f"inside [lower, upper], got {x0!r}"
        )


def restart_limit(opt: Optimizer) -> float:
    """How many IPOP restarts a run may make: ``restarts`` when given; with ``restarts=None``
    unlimited (until the budget is spent) when the run is budget-driven (only ``max_evals``
    given), else 0."""
    r = opt.params["restarts"]
    if r is not None:
        return int(r)
    return math.inf if opt.budget_driven else 0


def evaluate_start(opt: Optimizer) -> Generator[np.ndarray, np.ndarray, np.ndarray | None]:
    """Evaluate the starting points ``opt.init`` in one batch before the first generation and return
    the best of them (the first on ties), None without ``init``. Not a generation: ``nit`` and
    ``history`` are unchanged, ``nfev`` counts the rows."""
    if opt.init is None:
        return None
    f = yield opt.init.copy()
    return opt.init[int(np.argmin(f))].copy()


def unit_start(opt: Optimizer, restart: int, warm: np.ndarray | None = None) -> np.ndarray:
    """The initial mean on the unit box: ``x0`` rescaled (start 0), else the best starting point
    ``warm`` (start 0), else the centre; uniform in the box for restarts and ``x0='random'``."""
    x0 = opt.params["x0"]
    if restart > 0 or (isinstance(x0, str) and x0 == "random"):
        return opt.rng.random(opt.dim)
    if x0 is None and warm is not None:
        return (warm - opt.lower) / (opt.upper - opt.lower)
    if x0 is None:
        return np.full(opt.dim, 0.5)
    x = np.broadcast_to(np.asarray(x0, dtype=float), (opt.dim,))
    return (x - opt.lower) / (opt.upper - opt.lower)


class CMAES(Optimizer):
    """CMA-ES (tutorial defaults, active CMA, CSA) on the unit-rescaled box with pycma's BoundTransform.

    ``pop_size`` is lambda (None: ``4 + floor(3 ln dim)``); see the module docstring for the
    parameters ``x0``, ``sigma0``, ``restarts``, ``incpopsize``, ``active``, ``margins`` and the
    termination thresholds ``tolfun``, ``tolfunhist``, ``tolx``, ``tolconditioncov``.
    """

    name: ClassVar[str] = "cmaes"
    schedule_by_iteration: ClassVar[bool] = False  # max_iter only caps the generations
    default_params: ClassVar[dict[str, Any]] = {
        "x0": None,
        "sigma0": 0.3,
        "restarts": None,
        "incpopsize": 2,
        "active": True,
        "tolfun": 1e-11,
        "tolfunhist": 1e-12,
        "tolx": 1e-11,
        "tolconditioncov": 1e14,
        "margins": "box",
    }

    @classmethod
    def default_pop_size(cls, dim: int) -> int:
        return 4 + int(3 * math.log(dim))

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        check_cma_params(self)
        for key in ("tolfun", "tolfunhist", "tolx", "tolconditioncov"):
            v = self.params[key]
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not v >= 0:
                raise ValueError(f"cmaes: {key} must be a number >= 0, got {v!r}")
        if self.params["margins"] not in ("box", "unit"):
            raise ValueError(
                f"cmaes: margins must be 'box' (pycma's on the caller's box) or 'unit' (the unit "
                f"box's), got {self.params['margins']!r}"
            )
        self.restart_log: list[dict[str, Any]] = []

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        lam = self.pop_size
        restarts = restart_limit(self)
        run = 0
        warm = yield from evaluate_start(self)
        while True:
            start_evals = self.nfev
            reason = yield from self._one_run(lam, unit_start(self, run, warm))
            self.restart_log.append({"pop_size": lam, "evaluations": self.nfev - start_evals, "reason": reason})
            if reason is None:  # budget or max_iter reached: the whole run is over
                return
            if run >= restarts:
                break
            run += 1
            lam = int(round(lam * float(self.params["incpopsize"])))
        self.stop_reason = f"cmaes: stopped on {reason} after {run} restart(s)"

    def _one_run(self, lam: int, mean: np.ndarray) -> Generator[np.ndarray, np.ndarray, str | None]:
        """One CMA-ES run from ``mean`` (unit box); returns the termination reason, None when the
        budget or ``max_iter`` ended it."""
        n = self.dim
        par = CMAParameters.default(n, lam, bool(self.params["active"]))
        w, mu = par.weights, par.mu
        wpos, wsum = w[:mu], float(w.sum())
        lo, width = self.lower, self.upper - self.lower
        tolfun, tolfunhist, tolx, tolcond = (
            float(self.params[k]) for k in ("tolfun", "tolfunhist", "tolx", "tolconditioncov")
        )
        m = mean.astype(float).copy()
        sigma = float(self.params["sigma0"])
        C, B, BD, cond = np.eye(n), np.eye(n), np.eye(n), 1.0
        pc, ps = np.zeros(n), np.zeros(n)
        C, stale = self._cap_stds(C, sigma)
        eigen_evals = -np.inf if stale else 0.0
        evals, gen = 0, 0
        best_hist = np.full(10 + math.ceil(30 * n / lam), np.nan)  # ring buffer of generation bests
        csn = math.sqrt(par.cs * (2 - par.cs) * par.mueff)
        ccn = math.sqrt(par.cc * (2 - par.cc) * par.mueff)
        hsig_limit = (1.4 + 2 / (n + 1)) * par.chi_n
        margins = box_margins(self.lower, self.upper) if self.params["margins"] == "box" else None
        blas = BlasPin()  # our linear algebra on one BLAS thread: pinned after each yield, restored before the next
        blas.pin()
        try:
            while self.nit < self.max_iter:
                left = self.evals_left
                if left is not None and left <= 0:
                    return None
                if evals > eigen_evals + par.lazy_gap_evals:  # lazy eigendecomposition
                    d2, B = np.linalg.eigh(0.5 * (C + C.T))
                    if not d2[0] > 0 or not np.all(np.isfinite(d2)):
                        return "tolconditioncov (C lost positive definiteness)"
                    cond = float(d2[-1] / d2[0])
                    BD = B * np.sqrt(d2)
                    eigen_evals = evals
                Z = self.rng.standard_normal((lam, n))
                Y = Z @ BD.T
                G = m + sigma * Y
                X = lo + linquad_transform(G, margins=margins) * width
                np.minimum(np.maximum(X, self.lower, out=X), self.upper, out=X)
                k = lam if left is None else min(lam, left)
                blas.unpin()
                f = yield X[:k]
                blas.pin()
                if k < lam:  # truncated last generation: counted, not used for an update
                    self._end_iteration()
                    return None
                evals += lam
                gen += 1

                order = np.argsort(f, kind="stable")
                fs, Ys, Zs = f[order], Y[order], Z[order]
                y_w = wpos @ Ys[:mu]
                m = m + sigma * y_w
                ps = (1 - par.cs) * ps + csn * (B @ (wpos @ Zs[:mu]))
                ps_norm = float(np.sqrt(ps @ ps))
                hsig = ps_norm / math.sqrt(1 - (1 - par.cs) ** (2 * gen)) < hsig_limit
                pc = (1 - par.cc) * pc + (ccn * y_w if hsig else 0.0)
                wc = w.copy()
                neg = wc < 0
                if neg.any():  # ||C^-1/2 y||^2 = ||B z||^2 = ||z||^2 for the decomposition y was drawn with
                    wc[neg] *= n / np.einsum("ij,ij->i", Zs[neg], Zs[neg])
                c1a = par.c1 * (1 - (1 - hsig) * par.cc * (2 - par.cc))
                C *= 1 - c1a - par.cmu * wsum
                # rank-one and rank-mu updates in one product: [p_c; y_1..y_lam]' diag(c1, c_mu w°) [...]
                Yx = np.vstack((pc, Ys))
                C += (Yx.T * np.concatenate(([par.c1], par.cmu * wc))) @ Yx
                sigma *= math.exp(min(1.0, par.cs / par.damps * (ps_norm / par.chi_n - 1)))
                C, stale = self._cap_stds(C, sigma)
                if stale:
                    eigen_evals = -np.inf
                self._end_iteration()

                # termination (pycma's criteria and default thresholds; Auger & Hansen 2005)
                if not (np.isfinite(sigma) and np.all(np.isfinite(C)) and np.all(np.isfinite(m))):
                    return "numerical failure (non-finite state)"
                best_hist[(gen - 1) % best_hist.size] = fs[0]
                filled = best_hist if gen >= best_hist.size else best_hist[:gen]
                hist_range = _spread(filled)
                stds = sigma * np.sqrt(np.diag(C))
                if _spread(fs) < tolfun and hist_range < tolfun:
                    return "tolfun"
                if gen > 9 and hist_range < tolfunhist:
                    return "tolfunhist"
                if np.all(stds < tolx) and np.all(sigma * np.abs(pc) < tolx):
                    return "tolx"
                if cond > tolcond:
                    return "tolconditioncov"
                if np.all(m == m + 0.1 * sigma * BD[:, gen % n]):
                    return "noeffectaxis"
                if np.any(m == m + 0.2 * stds):
                    return "noeffectcoord"
        finally:
            blas.unpin()
        return None

    @staticmethod
    def _cap_stds(C: np.ndarray, sigma: float) -> tuple[np.ndarray, bool]:
        """Cap each ``sigma sqrt(C_ii)`` at 1/3 of the (unit) range; returns (C, whether C was rescaled)."""
        stds = sigma * np.sqrt(np.diag(C))
        over = stds > MAXSTD_BOUNDRANGE
        if not over.any():
            return C, False
        s = np.where(over, MAXSTD_BOUNDRANGE / stds, 1.0)
        return C * np.outer(s, s), True
