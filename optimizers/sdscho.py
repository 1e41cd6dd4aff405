"""SDSCHO: Segment-guided Dynamic-partition Sinh Cosh Optimizer (the paper this project implements).

SCHO (:mod:`optimizers.scho`, reference MATLAB loop, same constants and bounded search) plus the
paper's four strategies, each switchable on its own for the ablation study (errata E11):

``chaos_init`` -- Circle chaotic map initialisation.
    ``c_{i+1} = mod(c_i + 0.2 - 0.5/(2 pi) sin(2 pi c_i), 1)``, iterated along the population
    (row i+1 from row i, each dimension its own sequence, ``c_0 ~ U(0, 1)^D``), then
    ``X_i = lb + c_i (ub - lb)``. Off: uniform initialisation as SCHO.

``nonlinear_factor`` -- the oscillating conversion factor replaces SCHO's phase switch T.
    The paper's ``T_s = T + c sin(t) + a + b t`` with b = 1.5 exceeds t for every t, so the
    "t > T_s" branch could never run (errata E9). Reading used here (the b-term scaled by t/T_max)::

        T_s = T + c sin(t) + a + b t / T_max,   a = 1 + r14/2,  c = 0.7 r14,  b = 1.5

    with one ``r14 ~ U(0, 1)`` per iteration. T_s oscillates around the switch point T (between
    T + 0.3 and T + 3.7), so the phase test ``t <= T_s`` is random near T and both branches are
    taken (``ts_history`` records T_s of every iteration). Off: ``T_s = T`` (SCHO).

``segment_guidance`` -- segment guidance with reverse escape. It AUGMENTS the SCHO step: every
    individual gets one candidate built from its SCHO-updated position, clipped to the box::

        t <= T_s:  S_ij = X_ij + F r15 X_best,j                          (guided by the best)
        t >  T_s:  S_ij = X_best,j + F r16 ((ub_j - lb_j)/2 - X_worst,j)  (reverse escape)

    F = +1 if p <= 0.5 else -1 per element (``F r`` is drawn as one U(-1, 1) number, the same
    distribution); X_worst is the worst member at the start of the iteration. The N candidates
    are evaluated in the same batch as the SCHO step (2N rows) and S_i replaces X_i only if
    strictly better. (Replacing SCHO's exploration stages with these formulas instead -- the
    other reading -- overwrote most of the population with box-sized jumps late in the run and
    made SDSCHO worse than SCHO on Sphere and Shekel.) Off: plain SCHO step.

``dynamic_partition`` -- after the step's evaluation (and the segment selection) the population
    is sorted and split: the better ceil(N/2) ("superior") get random opposition, the rest
    ("inferior") are re-initialised inside temporary bounds (errata E10)::

        superior:  X_new = lb + (ub - r17) * X            (partition_opposition="paper")
                   X_new = lb + ub - r17 * X              (partition_opposition="standard")
        inferior:  X_new = inlb + r18 (inub - inlb),  inub = ub/2 - X,  inlb = lb/2 - X

    r17, r18 per element; every X_new is clipped to the box [lb, ub] (the paper's formulas
    leave it), evaluated in ONE extra batch of N rows, and kept greedily (replaces X_i only if
    strictly better).

Evaluations: all candidates count in ``nfev``; a run costs
``N + (T_max - 1) N (1 + segment_guidance + dynamic_partition)`` evaluations (44 940 for
N = 30, T_max = 500 with all on; SCHO: ``N T_max`` = 15 000). Compare at equal ``max_evals``
when the budget matters.

Iteration 1 is the (chaotic) initial population, as in SCHO. The bounded search is SCHO's
(``bounded_search`` = "reference" by default, see :mod:`optimizers.scho`; its second best and
interval use the population after the partition). With all four switches off, SDSCHO
reproduces SCHO exactly (same seed, same numbers). ``backend`` as in SCHO.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import Any, ClassVar

import numpy as np

from optimizers.scho import SCHO, corrected_interval, reference_interval, scho_step

__all__ = ["SDSCHO", "circle_map_population", "conversion_factor", "partition_candidates", "segment_candidates"]


def circle_map_population(c0: np.ndarray, n: int) -> np.ndarray:
    """``(n, D)`` Circle-map sequence in [0, 1) starting after ``c0`` (D,): row i = map^(i+1)(c0).

    The recurrence runs along the population (inherently sequential, n steps of a (D,) vector,
    once per run).
    """
    out = np.empty((n, c0.size))
    c = c0
    k = 0.5 / (2.0 * np.pi)
    for i in range(n):
        c = np.mod(c + 0.2 - k * np.sin(2.0 * np.pi * c), 1.0)
        out[i] = c
    return out


def conversion_factor(T: float, t: int, T_max: int, r14: float, b: float = 1.5) -> float:
    """``T_s = T + 0.7 r14 sin(t) + (1 + r14/2) + b t / T_max`` (errata E9 reading)."""
    return T + 0.7 * r14 * math.sin(t) + 1.0 + 0.5 * r14 + b * t / T_max


def segment_candidates(
    X: np.ndarray,
    best: np.ndarray,
    worst: np.ndarray,
    step: np.ndarray,
    guided: bool,
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """Segment guidance candidates ``(N, D)``, clipped to the box; ``step`` ~ U(-1, 1) stands for F r.

    guided (t <= T_s): ``X + F r15 X_best``;  else (reverse escape): ``X_best + F r16 ((ub - lb)/2 - X_worst)``.
    """
    S = X + step * best if guided else best + step * (0.5 * (upper - lower) - worst)
    return np.minimum(np.maximum(S, lower, out=S), upper, out=S)


def partition_candidates(
    Xs: np.ndarray, r: np.ndarray, n_sup: int, lower: np.ndarray, upper: np.ndarray, paper: bool = True
) -> np.ndarray:
    """Dynamic boundary partition candidates for a population sorted best first, clipped to the box.

    Rows ``:n_sup`` (superior): ``lb + (ub - r) X`` (paper) or ``lb + ub - r X`` (standard random
    opposition); the other rows (inferior): ``inlb + r (inub - inlb)``, ``inub = ub/2 - X``,
    ``inlb = lb/2 - X``. ``r`` (N, D) uniform.
    """
    P = np.empty_like(Xs)
    sup, rs = Xs[:n_sup], r[:n_sup]
    P[:n_sup] = lower + (upper - rs) * sup if paper else lower + upper - rs * sup
    P[n_sup:] = (0.5 * lower - Xs[n_sup:]) + r[n_sup:] * (0.5 * (upper - lower))
    return np.minimum(np.maximum(P, lower, out=P), upper, out=P)


def _keep(K: Any, X: np.ndarray, f: np.ndarray, C: np.ndarray, fc: np.ndarray) -> None:
    """Greedy, in place: rows of X (and f) replaced by the candidates C (fc) that are strictly better."""
    if K is not None:
        K.greedy_keep(X, f, C, fc)
        return
    keep = fc < f
    X[keep] = C[keep]
    f[keep] = fc[keep]


class SDSCHO(SCHO):
    """SCHO + Circle chaos init, oscillating T_s, segment guidance, dynamic partition (module docstring)."""

    name: ClassVar[str] = "sdscho"
    default_params: ClassVar[dict[str, Any]] = {
        **SCHO.default_params,
        "chaos_init": True,
        "nonlinear_factor": True,
        "segment_guidance": True,
        "dynamic_partition": True,
        "partition_opposition": "paper",
        "b": 1.5,
    }

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        for key in ("chaos_init", "nonlinear_factor", "segment_guidance", "dynamic_partition"):
            if not isinstance(self.params[key], (bool, np.bool_)):
                raise ValueError(f"{self.name}: {key} must be True or False, got {self.params[key]!r}")
        if self.params["partition_opposition"] not in ("paper", "standard"):
            raise ValueError(
                f"{self.name}: partition_opposition must be 'paper' or 'standard', "
                f"got {self.params['partition_opposition']!r}"
            )
        self.ts_history: list[float] = []

    @classmethod
    def run_evaluations(cls, max_iter: int, pop_size: int, params: Any) -> int:
        """``N + (T_max - 1) N (1 + segment_guidance + dynamic_partition)`` (``N + 3N(T_max - 1)`` with all on)."""
        per = 1 + bool(params["segment_guidance"]) + bool(params["dynamic_partition"])
        return int(pop_size) * (1 + (int(max_iter) - 1) * per)

    def _search(self) -> Generator[np.ndarray, np.ndarray, None]:
        prm, N, D, T_max = self.params, self.pop_size, self.dim, self.max_iter
        rng, lower, upper = self.rng, self.lower, self.upper
        literal = prm["bounded_search"] == "reference"
        chaos, nonlinear = prm["chaos_init"], prm["nonlinear_factor"]
        segment, partition = prm["segment_guidance"], prm["dynamic_partition"]
        paper_opposition = prm["partition_opposition"] == "paper"
        T = int(np.floor(T_max / prm["ct"]))
        BS = int(np.floor(T_max / prm["beta"]))
        BSi = 0
        lb2, ub2 = lower.copy(), upper.copy()
        second = np.zeros(D)
        width = upper - lower
        n_sup = (N + 1) // 2
        n_draws = 4 + bool(segment) + bool(partition)

        if chaos:
            X = lower + circle_map_population(rng.random(D), N) * width
        else:
            X = self._uniform(N)
        X = self._start(X)
        f = yield X
        k = int(np.argmin(f))
        best, best_f = X[k].copy(), f[k]
        worst = X[int(np.argmax(f))].copy()
        Xprev = X
        self._end_iteration()

        K = self._kernels
        for t in range(2, T_max + 1):
            z = t / T_max
            # one draw per iteration: SCHO's 4 arrays, then the segment and the partition arrays
            Rall = rng.random((n_draws, N, D))
            R = Rall[:4]
            Ts = conversion_factor(T, t, T_max, rng.random(), prm["b"]) if nonlinear else float(T)
            self.ts_history.append(Ts)
            phase1 = t <= Ts
            # the step population (and, with segment guidance, its candidates below it): one batch
            buf = np.empty((2 * N if segment else N, D))
            X = buf[:N]
            if t == BSi:
                interval = reference_interval if literal else corrected_interval
                lb2, ub2 = interval(best, second, z, lower, upper)
                fresh = self._uniform(N, lb2, ub2)
                scho_step(K, fresh, best, R, z, phase1, prm, lb2, ub2, out=X)
                if literal:  # only the last row's update survives the row-by-row re-draws
                    fresh[-1] = X[-1]  # (fresh rows lie inside [lb2, ub2]: the repair leaves them)
                    X[...] = fresh
            else:
                scho_step(K, Xprev, best, R, z, phase1, prm, lb2, ub2, out=X)

            if segment:  # candidates from the updated population, evaluated in the same batch
                # F r15 / F r16: a random sign times a U(0, 1) draw is one U(-1, 1) draw
                if K is None:
                    buf[N:] = segment_candidates(X.copy(), best, worst, 2.0 * Rall[4] - 1.0, phase1, lower, upper)
                else:
                    K.segment_fill(X, best, worst, Rall[4], phase1, lower, upper, buf[N:])
                fb = yield buf
                k = int(np.argmin(fb))
                if fb[k] < best_f:
                    best, best_f = buf[k].copy(), fb[k]
                f = fb[:N].copy()
                _keep(K, X, f, buf[N:], fb[N:])
            else:
                f = (yield X).copy()
                k = int(np.argmin(f))
                if f[k] < best_f:
                    best, best_f = X[k].copy(), f[k]

            if partition:
                order = np.argsort(f, kind="stable")
                X, f = X[order], f[order]
                if K is None:
                    P = partition_candidates(X, Rall[-1], n_sup, lower, upper, paper_opposition)
                else:
                    P = K.partition_fill(X, Rall[-1], n_sup, lower, upper, paper_opposition, np.empty((N, D)))
                fp = yield P
                k = int(np.argmin(fp))
                if fp[k] < best_f:
                    best, best_f = P[k].copy(), fp[k]
                _keep(K, X, f, P, fp)
            Xprev = X
            worst = X[int(np.argmax(f))].copy()
            if t == BS:
                BSi = BS + 1
                BS += int(np.floor((T_max - BS) / prm["alpha"]))
                if not literal:
                    second = X[np.argsort(f, kind="stable")[min(1, N - 1)]].copy()
            self._end_iteration()
