"""How many reference-count calls the numba cost kernel makes per path, counted under gdb.

numba increments and decrements the reference count of every array a compiled function binds to
a new variable (``NRT_incref`` / ``NRT_decref``, an atomic operation behind a call each), and
LLVM's pruning pass removes the pairs it can match. The ones left inside the per-path loop are
paid on every path. This script scores ``--paths`` random paths of ``--scenario`` (the layout of
``scripts/bench_cost.py``) with one ``_kernels.raw_numba`` call while two hardware breakpoints
(gdb, ``hbreak``: the JIT's code pages cannot take software ones) count the calls by call site,
and prints the total, the calls per path, and the sites by how often each ran (a site run once per
path is in the per-path loop; once per call, in the chunk's setup).

    .venv/bin/python scripts/refcounts.py [--scenario paper-single] [--paths 8]

Needs ``gdb`` on the PATH; the kernel is compiled into a temporary numba cache (cached code cannot
be located), so a run takes about a minute.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import shutil
import subprocess
import sys
import tempfile

MARK = "/tmp/uavplan-refcounts-{pid}.json"


def target(scenario: str, paths: int, mark: str) -> None:
    """The scored process: warm up, write the NRT addresses to ``mark``, then one call between two
    ``getppid`` markers (the gdb side counts between them)."""
    import numba
    import numpy as np
    from numba.core.runtime import nrt

    import uavplan_env as ue
    from uavplan_env import _kernels as K

    numba.set_num_threads(1)
    sc = ue.load_scenario(scenario)
    pc = ue.PathCost(sc)
    prob = ue.PlanningProblem(sc, encoding="free")
    W = prob.decode(np.random.default_rng(0).uniform(prob.lower, prob.upper, (paths, prob.dim)))
    C = np.ascontiguousarray(pc.control_points(W))
    K.kernel_tables(pc.compiled, K.BOUND_AFTER_SAMPLES)  # the bound table on, as in a long run
    for _ in range(2):
        K.raw_numba(pc.compiled, C, samples=False)
    lib = nrt.rtsys.library
    with open(mark, "w") as f:
        json.dump([lib.get_pointer_to_function("NRT_incref"), lib.get_pointer_to_function("NRT_decref")], f)
    os.getppid()
    K.raw_numba(pc.compiled, C, samples=False)
    os.getppid()


def gdb_side() -> None:  # pragma: no cover - runs inside gdb's Python
    import gdb  # type: ignore[import-not-found]

    mark = os.environ["UAVPLAN_REFCOUNTS_MARK"]
    gdb.execute("set pagination off")
    gdb.Breakpoint("getppid")
    gdb.execute("run")
    while not os.path.exists(mark):
        gdb.execute("continue", to_string=True)
    with open(mark) as f:
        inc, dec = json.load(f)
    hits: collections.Counter[tuple[str, int]] = collections.Counter()
    on = [True]

    class Count(gdb.Breakpoint):  # type: ignore[misc]
        def __init__(self, addr: int, kind: str) -> None:
            super().__init__(f"*{addr:#x}", type=gdb.BP_HARDWARE_BREAKPOINT, internal=True)
            self.kind = kind

        def stop(self) -> bool:
            if on[0]:
                hits[(self.kind, int(gdb.parse_and_eval("*(unsigned long*)$rsp")))] += 1
            return False

    Count(inc, "incref")
    Count(dec, "decref")
    gdb.execute("continue", to_string=True)  # to the marker after the call
    on[0] = False
    print("REFCOUNTS " + json.dumps([[k, ra, n] for (k, ra), n in hits.items()]))
    gdb.execute("kill")


def measure(scenario: str, paths: int) -> list[tuple[str, int, int]]:
    """(kind, return address, calls) of every reference-count call site that ran during one
    ``raw_numba`` call on ``paths`` random paths of ``scenario``; RuntimeError without gdb."""
    if shutil.which("gdb") is None:
        raise RuntimeError("refcounts.py: gdb is not on the PATH")
    mark = MARK.format(pid=os.getpid())
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, UAVPLAN_REFCOUNTS_MARK=mark)
        cmd = ["gdb", "-q", "-batch", "-x", __file__, "--args", sys.executable, __file__, "--target"]
        cmd += ["--scenario", scenario, "--paths", str(paths)]
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False).stdout
    if os.path.exists(mark):
        os.remove(mark)
    line = next((ln for ln in out.splitlines() if ln.startswith("REFCOUNTS ")), None)
    if line is None:
        raise RuntimeError("refcounts.py: gdb produced no counts:\n" + out[-2000:])
    return [(k, int(ra), int(n)) for k, ra, n in json.loads(line[len("REFCOUNTS ") :])]


def per_path(sites: list[tuple[str, int, int]], paths: int) -> float:
    """Calls per path at the sites that ran at least once per path (the per-path loop's)."""
    return sum(n for _, _, n in sites if n >= paths) / paths


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-single")
    ap.add_argument("--paths", type=int, default=8)
    ap.add_argument("--target", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.target:
        target(a.scenario, a.paths, os.environ["UAVPLAN_REFCOUNTS_MARK"])
        return
    try:
        sites = measure(a.scenario, a.paths)
    except RuntimeError as e:
        sys.exit(str(e))
    total: collections.Counter[str] = collections.Counter()
    runs: collections.Counter[int] = collections.Counter()
    for kind, _, n in sites:
        total[kind] += n
        runs[n] += 1
    print(f"{a.scenario}, {a.paths} paths, one raw_numba call, one thread")
    print(f"  NRT_incref {total['incref']}, NRT_decref {total['decref']} in all")
    print(f"  in the per-path loop (sites run at least once per path): {per_path(sites, a.paths):.1f} calls per path")
    print("  call sites by how often each ran (runs: sites):")
    for n, k in sorted(runs.items()):
        note = f" ({n / a.paths:g} per path)" if n >= a.paths else ""
        print(f"    {n:>6}: {k}{note}")


if __name__ == "__main__":
    try:
        import gdb  # type: ignore[import-not-found]  # noqa: F401
    except ImportError:
        main()
    else:  # loaded by gdb -x
        gdb_side()
