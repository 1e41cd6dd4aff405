"""Speed of the batched path cost against its references, measured in the same run.

For ``paper-single`` (paths/s) and ``paper-three`` (fleets/s, collision term included), as
shipped (10 waypoints, 100 samples), on populations of 1024 random decision vectors:

* ``PathCost`` default backend (the fused numba kernel when numba is installed), with all
  numba threads and with one thread;
* ``PathCost(backend="numpy")``: the batched numpy reference;
* naive peer: a Python loop over fleets, each UAV's spline evaluated by
  ``scipy.interpolate.BSpline`` at the dense parameters, resampled along its length with
  ``numpy.interp``, and scored by the same cost terms on that one fleet;
* ``--against REV``: the ``uavplan_env`` of git revision REV (e.g. the model before the
  flight-model change), imported beside this one and timed on the same decision vectors,
  alternating call by call (all threads and 1 thread).

Buildings (issue 24): a 10 km x 10 km elevation scenario in metres (a window of the built-in
Jacksboro ground resampled to 30 m cells, 334 x 334 nodes) with a city of 300 buildings, scored
on the same kind of population as ``paper-single``; its time per path over paper-single's, both
measured alternating call by call in this run (the issue's bound: at most 1.5x). ``--only
buildings`` prints that row alone.

Then a scaling table: microseconds per fleet against the number of UAVs (1-16, on a procedural
map), of waypoints (5-40) and of samples (50-400), one varied at a time from (3 UAVs, 10, 100).
The naive loop's costs are checked against the batched ones before timing. Usage::

Then the targets as ratios: microseconds of CPU per paper-single path on one thread, the best of
15 calls (the least disturbed by other load, as ``timeit`` advises; the rate's mean beside it;
target <= 10, or >= 2x the ``--against`` revision), and 2 threads against 1 thread at ``--pop`` paths (wall
time; target >= 1.8).

    .venv/bin/python scripts/bench_cost.py [--pop 1024] [--seconds 2] [--against REV] [--no-scaling]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

import numpy as np
from scipy.interpolate import BSpline

import uavplan_env as ue
from uavplan_env.cost import raw_from_samples
from uavplan_env.world import spline

ROOT = Path(__file__).resolve().parents[1]


def rate(fn, n_items: int, seconds: float) -> tuple[float, float]:
    """(items per wall second, items per CPU second of this process) of ``fn()``, which handles
    ``n_items``, timed over at least ``seconds`` of wall time. On a shared, loaded machine the CPU
    rate is the fairer figure for single-threaded code."""
    fn()
    reps, t0, c0 = 0, time.perf_counter(), time.process_time()
    while True:
        fn()
        reps += 1
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return reps * n_items / dt, reps * n_items / max(time.process_time() - c0, 1e-9)


def naive_costs(cost: ue.PathCost, W: np.ndarray) -> np.ndarray:
    """Per-fleet loop: scipy BSpline and numpy.interp per UAV, then the cost terms of that fleet."""
    cs = cost.compiled
    t = spline.knots(cost.n_control)
    u = np.linspace(0.0, 1.0, cs.dense_first.shape[0])
    out = np.empty(W.shape[0])
    for i in range(W.shape[0]):
        C = cost.control_points(W[i])  # (1, n_uav, n_c, 3)
        S = np.empty((1, cost.n_uav, cost.n_samples, 3))
        for k in range(cost.n_uav):
            D = BSpline(t, C[0, k], 3)(u)
            cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(D, axis=0), axis=1))]
            s = np.linspace(0.0, cum[-1], cost.n_samples)
            S[0, k] = np.stack([np.interp(s, cum, D[:, a]) for a in range(3)], axis=1)
        out[i] = cost.assemble(raw_from_samples(cs, S)).total[0]
    return out


def load_revision(rev: str, tmp: str):
    """``uavplan_env`` as of git revision ``rev``, imported under the name ``uavplan_against`` (its
    sources copied to ``tmp`` with the package name replaced), so both models run in this process."""
    import importlib

    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev, "uavplan_env"], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
    pkg = Path(tmp) / "uavplan_against"
    (Path(tmp) / "uavplan_env").rename(pkg)
    for f in pkg.rglob("*.py"):
        f.write_text(f.read_text().replace("uavplan_env", "uavplan_against"))
    sys.path.insert(0, tmp)
    return importlib.import_module("uavplan_against")


def alternating(this, that, rounds: int = 15) -> tuple[float, float]:
    """(this, that): the best CPU seconds per call of each over ``rounds`` alternating calls, which
    of the two goes first alternating too: alternating in one process keeps a changing machine load
    from favouring either side."""
    this()
    that()
    t_this: list[float] = []
    t_that: list[float] = []
    for r in range(rounds):
        for fn, ts in ((this, t_this), (that, t_that)) if r % 2 else ((that, t_that), (this, t_this)):
            t = time.process_time()
            fn()
            ts.append(time.process_time() - t)
    return min(t_this), min(t_that)


def best_of(fn, rounds: int = 15) -> float:
    """The best CPU seconds per call of ``fn()`` over ``rounds`` calls (after one untimed call)."""
    fn()
    best = np.inf
    for _ in range(rounds):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def city_on_dem(
    n_buildings: int = 300, cell: float = 30.0, side: float = 10_000.0, package: ModuleType = ue
) -> ue.Scenario:
    """A ``side`` x ``side`` metre scenario: the built-in Jacksboro ground (100 m cells) from its
    south-west corner, resampled bilinearly to ``cell`` metre cells, and a city of ``n_buildings``
    rectangular buildings (40-70 m by 30-50 m, 10-60 m tall) on a street grid around the centre;
    one UAV crossing it diagonally 150 m above the ground (10 waypoints, 100 samples, as paper-single).
    ``package``: the ``uavplan_env`` whose Scenario is built (another revision's, for ``--against``)."""
    from uavplan_env.scenario.geo import metric_penalty
    from uavplan_env.world.procedural import jacksboro_grid

    z = jacksboro_grid()
    src = package.HeightGrid(z, (0.0, 100.0 * (z.shape[1] - 1), 0.0, 100.0 * (z.shape[0] - 1)))
    n = int(round(side / cell)) + 1
    g = np.linspace(0.0, side, n)
    ground = package.Terrain(grid=src).height(g[None, :], g[:, None])
    grid = package.HeightGrid(ground, (0.0, side, 0.0, side))
    rng = np.random.default_rng(24)
    k = int(np.ceil(np.sqrt(n_buildings)))
    pitch = 110.0
    x0 = side / 2 - k * pitch / 2
    tables = []
    for b in range(n_buildings):
        cx, cy = x0 + (b % k + 0.5) * pitch, x0 + (b // k + 0.5) * pitch
        w, d = rng.uniform(20.0, 35.0), rng.uniform(15.0, 25.0)
        fp = [[cx - w, cy - d], [cx + w, cy - d], [cx + w, cy + d], [cx - w, cy + d]]
        tables.append({"footprint": fp, "height": float(rng.uniform(10.0, 60.0))})
    top = float(ground.max()) + 400.0
    box = [[0.0, side], [0.0, side], [float(ground.min()) - 10.0, top]]
    const, slope = metric_penalty(box)
    h = package.Terrain(grid=grid).height
    start, goal = np.array([200.0, 200.0]), np.array([side - 200.0, side - 200.0])
    return package.Scenario(
        starts=[[*start, float(h(*start)) + 150.0]],
        goals=[[*goal, float(h(*goal)) + 150.0]],
        name=f"dem-city-{n_buildings}",
        units="m",
        x_range=(0.0, side),
        y_range=(0.0, side),
        z_range=(box[2][0], top),
        height_grid=grid,
        buildings=tables,
        min_clearance=30.0,
        safe_separation=100.0,
        penalty=const,
        penalty_slope=slope,
    )


def buildings_row(pop: int) -> None:
    """The issue-24 row: time per path on :func:`city_on_dem` over paper-single's, alternating calls."""
    sc_city = city_on_dem()
    out = []
    for sc in (ue.load_scenario("paper-single"), sc_city):
        prob = ue.PlanningProblem(sc, encoding="free")
        W = prob.decode(np.random.default_rng(0).uniform(prob.lower, prob.upper, (pop, prob.dim)))
        cost = ue.PathCost(sc)
        cost(W)  # compile / build the tables
        out.append((cost, W))
    (c_ps, W_ps), (c_city, W_city) = out
    ps, city = (pop / t for t in alternating(lambda: c_ps(W_ps), lambda: c_city(W_city)))  # paths per CPU second
    viol = np.mean(["building" in r for r in c_city(W_city).reason])
    g = sc_city.height_grid
    print(
        f"\nbuildings: {sc_city.name}: {g.extent[1] / 1000:g} km x {g.extent[3] / 1000:g} km, "
        f"{g.z.shape[1]} x {g.z.shape[0]} nodes ({g.extent[1] / (g.z.shape[1] - 1):g} m cells), "
        f"{len(sc_city.buildings)} buildings ({viol:.0%} of the paths hit one)"
    )
    print(f"{'scenario':<18} {'paths/s':>10} {'us/path':>9}")
    print(f"{'paper-single':<18} {ps:10.0f} {1e6 / ps:9.2f}")
    print(f"{sc_city.name:<18} {city:10.0f} {1e6 / city:9.2f}")
    print(
        f"time per path {sc_city.name} / paper-single: {ps / city:.2f}x (bound 1.5x; CPU time, best of 15 calls "
        "alternating in one process, all threads)"
    )


def fleet_of(n_uav: int) -> ue.Scenario:
    """A procedural medium map with ``n_uav`` UAVs crossing it west to east, 6 units apart."""
    base = ue.random_scenario(0, "easy")
    ys = 50.0 + 6.0 * (np.arange(n_uav) - (n_uav - 1) / 2)
    starts = np.stack([np.full(n_uav, 2.0), ys, np.full(n_uav, 60.0)], axis=1)
    goals = np.stack([np.full(n_uav, 98.0), ys[::-1], np.full(n_uav, 65.0)], axis=1)
    return base.replace(starts=starts, goals=goals, name=f"fleet-{n_uav}")


def scaling(pop: int, seconds: float) -> None:
    print(
        "\nscaling: CPU microseconds per fleet (default backend, one thread: CPU time is steady on a loaded "
        "machine), one setting varied from (3 UAVs, 10 waypoints, 100 samples)"
    )
    threads = None
    if ue.cost.numba_available():
        import numba

        threads = numba.get_num_threads()
        numba.set_num_threads(1)
    print(f"{'varied':<10} {'value':>6} {'us/fleet':>10} {'us/path':>9} {'x first':>8}")
    for label, values in (
        ("n_uav", (1, 2, 4, 8, 16)),
        ("waypoints", (5, 10, 20, 40)),
        ("samples", (50, 100, 200, 400)),
    ):
        first = None
        for v in values:
            kw = {"n_uav": 3, "n_waypoints": 10, "n_samples": 100}
            kw[{"n_uav": "n_uav", "waypoints": "n_waypoints", "samples": "n_samples"}[label]] = v
            sc = fleet_of(kw["n_uav"]).replace(n_waypoints=kw["n_waypoints"], n_samples=kw["n_samples"])
            prob = ue.PlanningProblem(sc, encoding="free")  # the layout every revision has
            W = prob.decode(np.random.default_rng(0).uniform(prob.lower, prob.upper, (pop, prob.dim)))
            cost = ue.PathCost(sc)
            us = 1e6 / rate(lambda: cost(W), pop, seconds)[1]
            first = first or us
            print(f"{label:<10} {v:6d} {us:10.2f} {us / kw['n_uav']:9.2f} {us / first:7.2f}x")
    print("(the separation check is pairwise: its share grows as n_uav^2; length and sample terms grow linearly)")
    if threads:
        numba.set_num_threads(threads)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=1024, help="fleets per batched call (default 1024)")
    ap.add_argument("--seconds", type=float, default=2.0, help="minimum timing per measurement")
    ap.add_argument("--naive", type=int, default=300, help="fleets in the naive loop (default 300)")
    ap.add_argument(
        "--against",
        default=None,
        metavar="REV",
        help="also time uavplan_env at git revision REV on the same vectors (e.g. the model it replaces)",
    )
    ap.add_argument("--no-scaling", action="store_true", help="skip the scaling table")
    ap.add_argument("--only", choices=("buildings",), default=None, help="print only this row")
    args = ap.parse_args(argv)
    numba_threads = None
    if ue.cost.numba_available():
        import numba

        numba_threads = numba.get_num_threads()
    print(
        f"pop {args.pop} per call; numba: {'threads ' + str(numba_threads) if numba_threads else 'not installed'}; "
        f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())} on {os.cpu_count()} CPUs"
    )
    if args.only == "buildings":
        buildings_row(args.pop)
        print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        return 0
    rows = []
    tmp = tempfile.TemporaryDirectory()
    old_pkg = load_revision(args.against, tmp.name) if args.against else None
    for name in ("paper-single", "paper-three"):
        sc = ue.load_scenario(name)
        prob = ue.PlanningProblem(sc, encoding="free")  # the layout every revision has
        rng = np.random.default_rng(0)
        X = rng.uniform(prob.lower, prob.upper, (args.pop, prob.dim))
        W = prob.decode(X)
        fast = ue.PathCost(sc)
        ref = ue.PathCost(sc, backend="numpy")
        t0 = time.perf_counter()
        fast(W[:2])
        first = time.perf_counter() - t0
        # correctness before speed: all three agree
        tot = fast(W).total
        np.testing.assert_allclose(ref(W).total, tot, rtol=1e-10)
        np.testing.assert_allclose(naive_costs(ref, W[:50]), tot[:50], rtol=1e-10)
        unit = "paths/s" if sc.n_uav == 1 else "fleets/s"
        r_naive = rate(lambda: naive_costs(ref, W[: args.naive]), args.naive, args.seconds)
        r_numpy = rate(lambda: ref(W), args.pop, args.seconds)
        r_fast = rate(lambda: fast(W), args.pop, args.seconds)
        r_one = best_one = None
        if numba_threads and fast.backend == "numba":
            numba.set_num_threads(1)
            r_one = rate(lambda: fast(W), args.pop, args.seconds)
            best_one = best_of(lambda: fast(W))
            numba.set_num_threads(numba_threads)
        r_old = None
        if old_pkg is not None:
            c_old, W_old = old_pkg.PathCost(old_pkg.load_scenario(name)), W  # waypoints: what every revision scores
            r_old = {}
            for threads in (numba_threads, 1) if numba_threads else (None,):
                if threads:
                    numba.set_num_threads(threads)
                r_old[threads] = tuple(args.pop / t for t in alternating(lambda: fast(W), lambda: c_old(W_old)))
            if numba_threads:
                numba.set_num_threads(numba_threads)
        rows.append((name, unit, fast.backend, r_fast, r_one, r_numpy, r_naive, first, r_old, best_one))
    print()
    print(
        f"{'scenario':<13} {'unit':<9} {'clock':<5} {'PathCost':>10} {'1 thread':>10} {'numpy':>10} {'naive':>9} "
        f"{'x numpy':>8} {'x naive':>8} {'1 thr x naive':>13}"
    )
    for name, unit, backend, r_fast, r_one, r_numpy, r_naive, first, *_ in rows:
        for c, clock in enumerate(("wall", "cpu")):
            one = f"{r_one[c]:10.0f}" if r_one else f"{'-':>10}"
            ratio1 = f"{r_one[c] / r_naive[c]:12.1f}x" if r_one else f"{'-':>13}"
            print(
                f"{name:<13} {unit:<9} {clock:<5} {r_fast[c]:10.0f} {one} {r_numpy[c]:10.0f} {r_naive[c]:9.0f} "
                f"{r_fast[c] / r_numpy[c]:7.1f}x {r_fast[c] / r_naive[c]:7.1f}x {ratio1}"
            )
    if args.against:
        print(
            f"\nagainst uavplan_env at {args.against} (same vectors, CPU time, best of 15 calls alternating "
            "with this model in one process; ratio = this model's throughput / that one's):"
        )
        print(f"{'scenario':<13} {'threads':>7} {'that':>10} {'this':>10} {'ratio':>6}")
        for name, unit, backend, r_fast, r_one, r_numpy, r_naive, first, r_old, _ in rows:
            for threads, (this, that) in r_old.items():
                print(f"{name:<13} {threads or '-':>7} {that:10.0f} {this:10.0f} {this / that:5.2f}x")
    single = rows[0]
    if single[4]:
        us = 1e6 * single[9] / args.pop
        line = (
            f"\ntargets: paper-single, one thread: {us:.2f} us of CPU per path, the best of 15 calls "
            f"({1e6 / single[4][1]:.2f} in the {args.seconds:g}-second rate above) (target <= 10"
        )
        if single[8]:
            this, that = single[8][1]
            line += f", or >= 2x {args.against}: {this / that:.2f}x"
        print(line + ")")
        print(
            f"  2 threads / 1 thread at {args.pop} paths (wall): {single[3][0] / single[4][0]:.2f}x (target >= 1.8; "
            f"numba threads {numba_threads})"
        )
    print("\nfirst call (numba compile or cache load): " + ", ".join(f"{r[0]} {r[7]:.2f} s" for r in rows))
    print(
        "PathCost = default backend (%s, all threads); 1 thread = the same with numba.set_num_threads(1); "
        "numpy = batched reference backend;\nnaive = per-fleet Python loop, scipy BSpline + numpy.interp per UAV + the same terms. "
        "wall = items per wall second; cpu = items per CPU second of this process (fairer on a loaded machine, "
        "but it charges both threads)." % rows[0][2]
    )
    buildings_row(args.pop)
    if not args.no_scaling:
        scaling(min(args.pop, 500), args.seconds / 2)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
