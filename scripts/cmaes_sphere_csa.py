"""``cmaes`` against pycma on the shifted 10-D Sphere at 600 evaluations, with pycma's CSA constants
and with the tutorial's: does pycma 4's retuned step-size adaptation show as a difference?

Both sides run in ``[-5, 5]^10`` with ``x* = 1``, ``optimizers.minimize(..., max_evals=600)``:
``cmaes`` with seeds 0..n-1, pycma with seeds 1000..1000+n-1, then pycma again with its two CSA
constants (``cma.sigma_adaptation._CSA_cs``, ``_CSA_damps``) set to the tutorial's
(``CMAParameters.default``). Printed per seed count: the three median final values and the
two-sided Wilcoxon rank-sum p-values of each pair (``scipy.stats.ranksums``). The test
``tests/test_cmaes.py::test_sphere_shows_no_difference_from_pycmas_retuned_step_size_constants`` is the
20-seed row.

Usage: ``python scripts/cmaes_sphere_csa.py [--seeds 20,100]``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.stats import ranksums

import optimizers
from optimizers.cmaes import CMAParameters

N, BUDGET, HALF = 10, 600, 5.0


def shifted_sphere(X: np.ndarray) -> np.ndarray:
    return np.sum((X - 1.0) ** 2, axis=1)


def finals(algorithm: str, seeds: int, seed0: int) -> np.ndarray:
    return np.array(
        [
            optimizers.minimize(
                shifted_sphere,
                -HALF,
                HALF,
                dim=N,
                algorithm=algorithm,
                max_iter=10**6,
                max_evals=BUDGET,
                seed=seed0 + s,
            ).fun
            for s in range(seeds)
        ]
    )


def measure(seeds: int) -> dict[str, float]:
    import cma.sigma_adaptation as sa

    ours, pycma = finals("cmaes", seeds, 0), finals("pycma", seeds, 1000)
    p = CMAParameters.default(N, 10)
    kept = sa._CSA_cs, sa._CSA_damps
    sa._CSA_cs, sa._CSA_damps = p.cs, p.damps
    try:
        tutorial = finals("pycma", seeds, 1000)
    finally:
        sa._CSA_cs, sa._CSA_damps = kept
    return {
        "median cmaes": float(np.median(ours)),
        "median pycma": float(np.median(pycma)),
        "median pycma-tutorial-csa": float(np.median(tutorial)),
        "p cmaes-pycma": float(ranksums(ours, pycma).pvalue),
        "p cmaes-tutorial": float(ranksums(ours, tutorial).pvalue),
        "p pycma-tutorial": float(ranksums(pycma, tutorial).pvalue),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="20,100", help="comma list of seed counts (default 20,100)")
    args = ap.parse_args()
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; load {os.getloadavg()}")
    for n in (int(v) for v in args.seeds.split(",")):
        r = measure(n)
        print(f"{n} seeds: " + ", ".join(f"{k} {v:.3g}" for k, v in r.items()), flush=True)


if __name__ == "__main__":
    main()
