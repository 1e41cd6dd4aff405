"""Extra peak memory of one ``PathCost`` call on a large population (chunked scoring).

Each measurement runs in a fresh subprocess: it builds the decision vectors, warms the kernel on
two of them, then reads the peak RSS before and after one call on the whole population. The
difference is the call's extra memory: the results themselves plus at most one chunk of
temporaries (``uavplan_env.cost.CHUNK_PATHS`` paths). Usage::

    .venv/bin/python scripts/bench_memory.py [--pop 200000] [--scenarios paper-single,paper-three]
"""

from __future__ import annotations

import argparse
import subprocess
import sys

_ONE = r"""
import resource, sys
import numpy as np
import uavplan_env as ue
name, pop = sys.argv[1], int(sys.argv[2])
p = ue.PlanningProblem(name)
p.objective(np.tile(p.lower, (2, 1)))
W = p.decode(np.random.default_rng(0).uniform(p.lower, p.upper, (pop, p.dim)))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
res = p.cost(W)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(f"{name:<13} {pop:>8} {W.nbytes / 2**20:10.0f} {(peak - base) / 1024:15.0f} {(peak - base) * 1024 / (pop * p.n_uav):12.0f}")
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=200_000, help="fleets per call (default 200000)")
    ap.add_argument("--scenarios", default="paper-single,paper-three", help="comma list of scenarios")
    args = ap.parse_args(argv)
    print(f"{'scenario':<13} {'fleets':>8} {'input MiB':>10} {'extra peak MiB':>15} {'bytes/path':>12}")
    for name in args.scenarios.split(","):
        subprocess.run([sys.executable, "-c", _ONE, name, str(args.pop)], check=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
