"""Where the time of one batched fleet step goes (the breakdown in docs/envs.md, "Speed").

Steps ``FleetVectorEnv(--num-envs, scenario=--scenario)`` (sequential) with random moves, records
the completed fleets its cost calls score, then times, each as the best of ``--rounds`` rounds of
``--seconds`` of process CPU time (less sensitive to other jobs than wall time), per step of all
copies:

* the whole env step (``step_arrays``);
* the ``PathCost`` call on the recorded fleets, and inside it the numba kernel alone
  (``_kernels.raw_numba``, with its shortcuts and with ``prefilter=False``) and the assembly of
  terms and verdicts (``PathCost.assemble``);
* the env layer with the cost call replaced by a cached result, and inside it the observations
  (``FleetWorld.observe``) and the infos (``FleetWorld.infos``);
* the fixed work around the kernel: the env step and the ``PathCost`` call with the compiled fleet
  kernel replaced by a Python no-op (everything else runs: input checks, control points, result
  arrays, the kernel's Python wrapper, assembly, the env layer; numba's unboxing of the kernel's
  arguments, about 20 us per call, is not in it), the part of a step that does not grow with the
  kernel's per-path work;

and the share of the recorded samples that the terrain bound table proves clear (their exact
height is skipped). One thread (numba, torch and BLAS pools).

What a step must compute. Each step re-scores every UAV's *completed* path (the placed waypoints,
then the straight line to the goal), because the reward is the drop of that path's cost. The
script measures how much of that work a step could take over from the copy's previous step
(consecutive steps of one episode):

* the spline spans whose four control points did not change (the cubic B-spline's local support:
  the dense spline of those spans is the same), the most an incremental dense spline could reuse;
* the arc-length samples that did not change (bit for bit): every term and check (terrain, threats,
  turns, climb, the shared clock and the pair separation) reads only the samples, so a sample
  that moves must be scored again. Placing waypoint k moves the rest of the path, hence its
  length, hence every sample of the arc-length spacing;

and the fleet-level stages of the kernel (the shared clock and the pair separation) timed alone.

    .venv/bin/python scripts/profile_fleet_step.py [--num-envs 64] [--scenario paper-three] [--rounds 5]
"""

from __future__ import annotations

import argparse
from typing import Any

import numba
import numpy as np
import threadpoolctl
from numba import njit
from profile_cost import cpu_us  # the timing loop of both profiles (this directory is on sys.path)

from uavplan_env import _kernels
from uavplan_env.envs.fleet_vector import FleetVectorEnv


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--scenario", default="paper-three")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--seconds", type=float, default=0.3)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    numba.set_num_threads(1)
    threadpoolctl.threadpool_limits(1)
    n = a.num_envs
    env = FleetVectorEnv(n, scenario=a.scenario)
    env.reset(seed=a.seed)
    world = env._world
    rng = np.random.default_rng(a.seed)
    moves = rng.uniform(-1.0, 1.0, (n, env.n_uav, 3))
    cost = world.cost
    recorded: list[np.ndarray] = []
    planner = world.planner
    planner.cost = lambda wp: (recorded.append(np.array(wp)), cost(wp))[1]  # type: ignore[method-assign]
    for _ in range(2 * env.n_waypoints):
        env.step_arrays(moves)
    planner.cost = cost  # type: ignore[method-assign]
    C = [cost.control_points(w) for w in recorded]
    state = {"i": 0}

    def turn() -> int:
        state["i"] = (state["i"] + 1) % len(recorded)
        return state["i"]

    cs = cost.compiled
    raw, _ = _kernels.raw_numba(cs, C[0])
    rows: dict[str, float] = {}
    rows["env step (step_arrays)"] = cpu_us(lambda: env.step_arrays(moves), a.rounds, a.seconds)
    rows["  PathCost call"] = cpu_us(lambda: cost(recorded[turn()]), a.rounds, a.seconds)
    rows["    numba kernel (raw_numba)"] = cpu_us(lambda: _kernels.raw_numba(cs, C[turn()]), a.rounds, a.seconds)
    rows["    kernel without its shortcuts"] = cpu_us(
        lambda: _kernels.raw_numba(cs, C[turn()], prefilter=False), a.rounds, a.seconds
    )
    rows["    assembly (PathCost.assemble)"] = cpu_us(lambda: cost.assemble(raw), a.rounds, a.seconds)
    res = cost(planner.waypoints)
    planner.cost = lambda _wp: res  # type: ignore[method-assign]
    rows["  env layer (cost cached)"] = cpu_us(lambda: env.step_arrays(moves), a.rounds, a.seconds)
    planner.cost = cost  # type: ignore[method-assign]
    pos = planner.position.copy()
    rows["    observations (observe)"] = cpu_us(lambda: world.observe(pos, np.zeros(n)), a.rounds, a.seconds)
    step, done = np.ones(n, dtype=np.int64), np.zeros(n, dtype=bool)
    flown = planner.waypoints.copy()
    rows["    infos (infos)"] = cpu_us(lambda: world.infos(res, step, flown, done), a.rounds, a.seconds)
    # the fixed work around the kernel: the same calls with the compiled fleet kernel replaced by
    # a no-op (its results stay zeros; the rest of the call, checks, control points, result
    # arrays, the kernel's Python wrapper, assembly, env layer, runs as always)
    kernels = _kernels.fleet_serial, _kernels.fleet_parallel
    _kernels.fleet_serial = _kernels.fleet_parallel = lambda *_args: None
    try:
        rows["fixed work per step (kernel a no-op)"] = cpu_us(lambda: env.step_arrays(moves), a.rounds, a.seconds)
        rows["  of the PathCost call"] = cpu_us(lambda: cost(recorded[turn()]), a.rounds, a.seconds)
    finally:
        _kernels.fleet_serial, _kernels.fleet_parallel = kernels

    S = cost(np.concatenate(recorded), return_samples=True).samples
    assert S is not None
    bounds, frame = _kernels.kernel_tables(cs, _kernels.BOUND_AFTER_SAMPLES)[2:4]
    cells = bounds.shape[0]
    i = ((S[..., 0] - frame[0]) * frame[2]).astype(np.int64)
    j = ((S[..., 1] - frame[1]) * frame[3]).astype(np.int64)
    inside = (i >= 0) & (i < cells) & (j >= 0) & (j < cells)
    proven = inside & (S[..., 2] - cs.min_clearance > bounds[j.clip(0, cells - 1), i.clip(0, cells - 1)])
    ground = cost.terrain_height(S[..., 0], S[..., 1])
    print(
        f"FleetVectorEnv({n}, scenario={a.scenario!r}), sequential, {env.n_uav} UAVs: process CPU time per step "
        f"of {n} copies, best of {a.rounds} x {a.seconds:g} s"
    )
    for name, us in rows.items():
        print(f"  {name:38s}: {us / 1e3:7.2f} ms")
    print(
        f"  samples proven clear by the terrain bound table: {proven.mean():.1%} "
        f"(clear of min_clearance in fact: {(S[..., 2] - cs.min_clearance > ground).mean():.1%})"
    )
    print(f"  env-steps/s at that CPU time: {n / rows['env step (step_arrays)'] * 1e6:,.0f}")
    step_us = rows["env step (step_arrays)"]
    print(
        f"  the full-path cost call is {rows['  PathCost call'] / step_us:.1%} of the step, its kernel "
        f"{rows['    numba kernel (raw_numba)'] / step_us:.1%}, the env layer {rows['  env layer (cost cached)'] / step_us:.1%}"
    )
    spans, same = reuse(C, list(S.reshape(len(recorded), n, *S.shape[1:])), env.episode_length)
    print(
        f"  what a step could reuse from the copy's previous step: spline spans with unchanged control points "
        f"{spans:.1%}, arc-length samples unchanged {same:.1%}"
    )
    if env.n_uav > 1:
        seg = np.sqrt((np.diff(S, axis=2) ** 2).sum(-1))
        fleet = fleet_stages(S, seg, cs)
        us = cpu_us(lambda: fleet_stages(S, seg, cs), a.rounds, a.seconds) / S.shape[0] * n
        print(
            f"  fleet-level stages alone (shared clock + pair separation): {us / 1e3:.2f} ms per step, "
            f"{us / rows['    numba kernel (raw_numba)']:.1%} of the kernel ({fleet:.1%} of the pairs too close)"
        )


def reuse(C: list[np.ndarray], S: list[np.ndarray], K: int) -> tuple[float, float]:
    """Over consecutive steps of one episode (the copies step in lockstep from the reset, so calls
    ``t - 1`` and ``t`` share an episode unless ``t`` is a multiple of ``K``), the share of spline
    spans whose 4 control points are unchanged and of arc-length samples that are bit-identical;
    ``C`` and ``S`` per call: (n, M, n_control, 3) and (n, M, n_samples, 3)."""
    spans, samples = [], []
    for t in range(1, len(C)):
        if t % K == 0:  # a new episode
            continue
        eq = (C[t - 1] == C[t]).all(axis=-1)  # (n, M, n_control)
        spans.append(np.lib.stride_tricks.sliding_window_view(eq, 4, axis=-1).all(axis=-1).mean())
        samples.append((S[t - 1] == S[t]).all(axis=-1).mean())
    return float(np.mean(spans)), float(np.mean(samples))


@njit(cache=False)
def _fleet_stages(S, L, seg, cs, act, tj, pos, pv, pd, flags):  # noqa: ANN001, ANN202
    bad = 0
    for p in range(S.shape[0]):
        _kernels.clock_positions(S[p], L[p], seg[p], cs.synchronous, cs.speed_ratio, act[p], tj, pos)
        _kernels.separation_terms(pos, cs.safe_separation, act[p], pv, pd, flags, True)
        for i in range(pv.shape[0]):
            for j in range(i + 1, pv.shape[0]):
                bad += pv[i, j]
    return bad


def fleet_stages(S: np.ndarray, seg: np.ndarray, cs: Any) -> float:
    """Run the kernel's clock and separation stages on fleets' samples ``S`` (P, M, n, 3) with their
    interval lengths ``seg`` (P, M, n - 1); returns the share of pairs closer than the safe separation."""
    P, m = S.shape[:2]
    L = seg.sum(axis=-1)
    n = S.shape[2]
    tj = np.arange(n) / (n - 1)
    pos = np.empty(3 * m * n)
    pv = np.zeros((m, m), dtype=np.bool_)
    pd = np.zeros((m, m))
    bad = _fleet_stages(S, L, seg, cs, np.ones((P, m), dtype=np.bool_), tj, pos, pv, pd, np.empty(n, dtype=np.int64))
    return bad / (P * m * (m - 1) / 2)


if __name__ == "__main__":
    main()
