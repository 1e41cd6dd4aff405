"""Env throughput against named peers, measured in the same run (``make bench-env``).

Prints, for the one-shot env at ``--num-envs`` copies (default 64):

* the native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``), in
  env-steps/s = paths scored per second;
* ``gymnasium.vector.SyncVectorEnv`` over ``gym.make`` copies (``vectorization_mode="sync"``);
* the raw batched ``PathCost`` on the same number of paths (the ceiling: paths/s);
* the ratios native / sync (target >= 3) and native / raw cost (target >= 0.8);

and for the sequential env ``UAVPath-v0``: ``gym.make``'s single env, single-threaded steps/s
(target >= 5,000), next to the raw ``PathCost`` on one path (its ceiling: one cost call per step)
and to the env layer alone (the same env whose cost call returns a cached result: decoding, the
completed path, observation, info, wrappers), which shows what the env adds per step; and the
sequential env at ``--num-envs`` copies, native vector env against ``SyncVectorEnv``.

And for the fleet (``--fleet-scenario``, default paper-three, 3 UAVs) at each of ``--fleet-copies``
(default 64, 256, 1024, 4096 copies): the batched :class:`uavplan_env.FleetVectorEnv` (sequential
and one-shot), its TorchRL form :class:`uavplan_env.torchrl.FleetTorchEnv`, the raw batched
``PathCost`` on that many fleets (the ceiling: one cost call per step) and the named peer VMAS 1.5.2
``navigation`` with 3 agents at that many envs (targets: FleetVectorEnv >= 2x VMAS at 64 copies and
>= 1x at 1,024, one thread), so a reader sees how each side scales with the batch; at ``--num-envs``
copies also ``num_envs`` PettingZoo ``parallel_env`` copies in a Python loop (the way before the
batched env). Both sides run on ``--threads`` threads (default 1): ours through numba, torch and the
BLAS pools (threadpoolctl), VMAS through ``torch.set_num_threads``; with ``--threads`` > 1 the script
also times the 1-thread rows, so the two are printed side by side (the fleet kernel itself is serial
below ``uavplan_env._kernels.PARALLEL_MIN_PATHS`` paths, 256, so 64 fleets of 3 UAVs use one thread
either way). VMAS needs the old
``gym`` package, so it runs in a separate venv, ``.venv-peers-vmas/`` (git-ignored), which this
script creates on first use: ``python -m venv .venv-peers-vmas && .venv-peers-vmas/bin/pip install
--no-deps vmas==1.5.2 gym==0.26.2 gym-notices==0.0.8 pyglet==1.5.27 cloudpickle six`` plus a
``.pth`` file that lends it this venv's torch and numpy (no second torch). The VMAS timing runs
there in a subprocess (``scripts/peers/vmas_timing.py``), once per round between ours (all copy
counts in one process), timing ``--seconds`` of steps per count after its start-up. ``--no-vmas``
skips it; when the venv cannot be set up the script exits 2.

Both vector envs use ``autoreset_mode="SameStep"``, so every call scores ``num_envs`` paths (with
``NextStep`` every other call of a one-step env would only reset). Each contender is timed in
``--rounds`` interleaved rounds of ``--seconds`` and its best round is reported, so background
load on the machine hits all of them alike.

    .venv/bin/python scripts/bench_env.py [--num-envs 64] [--fleet-copies 64,256,1024,4096] [--seconds 1.0]
        [--rounds 3] [--threads 1] [--no-vmas]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np
import threadpoolctl
import torch

import uavplan_env as ue
from uavplan_env import multi_uav_v0
from uavplan_env.envs.fleet_vector import FleetVectorEnv
from uavplan_env.torchrl import FleetTorchEnv


@dataclass
class Args:
    num_envs: int = 64
    scenario: str = "paper-single"
    seconds: float = 1.0
    rounds: int = 3
    seed: int = 0
    fleet_scenario: str = "paper-three"
    fleet_copies: str = "64,256,1024,4096"
    threads: int = 1
    no_vmas: bool = False


ROOT = Path(__file__).resolve().parents[1]
VMAS_VENV = ROOT / ".venv-peers-vmas"
VMAS_SCRIPT = ROOT / "scripts" / "peers" / "vmas_timing.py"
VMAS_PINS = ["vmas==1.5.2", "gym==0.26.2", "gym-notices==0.0.8", "pyglet==1.5.27", "cloudpickle", "six"]


def parse() -> Args:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for name, default in vars(Args()).items():
        flag = "--" + name.replace("_", "-")
        if isinstance(default, bool):
            p.add_argument(flag, action="store_true")
        else:
            p.add_argument(flag, type=type(default), default=default)
    return Args(**vars(p.parse_args()))


def vmas_python() -> Path:
    """The VMAS peers venv's interpreter, creating the venv (and its ``.pth`` to our torch) when needed."""
    py = VMAS_VENV / "bin" / "python"
    if not py.exists():
        print(f"setting up the VMAS peers environment in {VMAS_VENV} ({', '.join(VMAS_PINS)}) ...", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(VMAS_VENV)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", *VMAS_PINS], check=True)
    purelib = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    ours = next(p for p in sys.path if p.endswith("site-packages") and Path(p, "torch").is_dir())
    (Path(purelib) / "zz_project_torch.pth").write_text(ours + "\n", encoding="utf-8")  # after its own packages
    return py


def vmas_rates(py: Path, args: Args, counts: list[int], threads: int) -> tuple[dict[int, float], dict]:
    """VMAS navigation env-steps/s per env count (and versions) from one run of the peer script on
    ``threads`` torch threads."""
    cfg = {"num_envs": counts, "n_agents": 3, "seconds": args.seconds, "seed": args.seed, "threads": threads}
    proc = subprocess.run([str(py), str(VMAS_SCRIPT), json.dumps(cfg)], check=True, capture_output=True, text=True)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return {int(k): float(v) for k, v in out["env_steps_per_s"].items()}, out["versions"]


def set_threads(k: int) -> None:
    """Run our side on ``k`` threads: numba's pool, torch's intra-op pool and the BLAS/OpenMP pools."""
    numba.set_num_threads(min(k, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    torch.set_num_threads(k)
    threadpoolctl.threadpool_limits(k)


def rate(fn, seconds: float) -> float:
    """Calls of ``fn`` per second over about ``seconds``."""
    fn()
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return n / dt


def main() -> None:
    args = parse()
    if args.threads < 1:
        print(f"error: --threads must be an int >= 1, got {args.threads}", file=sys.stderr)
        sys.exit(2)
    set_threads(1)
    n = args.num_envs
    rng = np.random.default_rng(args.seed)
    sc = ue.load_scenario(args.scenario)
    cost = ue.PathCost(sc)
    prob = ue.PlanningProblem(sc, cost=cost)
    X = prob.lower + rng.random((n, prob.dim)) * (prob.upper - prob.lower)
    wp = prob.decode(X)
    one = wp[:1]
    cost(wp)  # compile the numba kernel (cached on disk after the first run)

    oneshot = "uavplan/UAVPathOneShot-v0"
    native = gym.make_vec(
        oneshot, num_envs=n, vectorization_mode="vector_entry_point", scenario=sc, autoreset_mode="SameStep"
    )
    sync = gym.make_vec(
        oneshot, num_envs=n, vectorization_mode="sync", scenario=sc, vector_kwargs={"autoreset_mode": "SameStep"}
    )
    actions = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
    native.reset(seed=args.seed)
    sync.reset(seed=args.seed)

    seq_native = gym.make_vec(
        "uavplan/UAVPath-v0",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        scenario=sc,
        autoreset_mode="SameStep",
    )
    seq_sync = gym.make_vec(
        "uavplan/UAVPath-v0",
        num_envs=n,
        vectorization_mode="sync",
        scenario=sc,
        vector_kwargs={"autoreset_mode": "SameStep"},
    )
    seq_native.reset(seed=args.seed)
    seq_sync.reset(seed=args.seed)
    moves = rng.uniform(-1, 1, seq_native.action_space.shape).astype(np.float32)

    seq = gym.make("uavplan/UAVPath-v0", scenario=sc)
    seq.reset(seed=args.seed)
    seq_actions = rng.uniform(-1, 1, (1024, 3)).astype(np.float32)
    state = {"i": 0}

    def seq_step():
        i = state["i"] = (state["i"] + 1) % len(seq_actions)
        if seq.step(seq_actions[i])[2]:
            seq.reset()

    layer = gym.make("uavplan/UAVPath-v0", scenario=sc)
    layer.reset(seed=args.seed)
    cached = cost(layer.unwrapped._planner.waypoints)
    layer.unwrapped._planner.cost = lambda _wp: cached  # the env layer without the cost kernel

    def layer_step():
        i = state["i"] = (state["i"] + 1) % len(seq_actions)
        if layer.step(seq_actions[i])[2]:
            layer.reset()

    fleet_sc = ue.load_scenario(args.fleet_scenario)
    try:
        copies = [int(c) for c in args.fleet_copies.split(",")]
        assert copies and min(copies) >= 1
    except (ValueError, AssertionError):
        print(
            f"error: --fleet-copies must be a comma-separated list of ints >= 1, got {args.fleet_copies!r}",
            file=sys.stderr,
        )
        sys.exit(2)
    fleet_cost = ue.PathCost(fleet_sc)
    fprob = ue.PlanningProblem(fleet_sc, cost=fleet_cost, encoding="free")
    fleet_rows: dict[int, dict] = {}
    for m in copies:  # per copy count: the raw cost, the two batched envs and the TorchRL env
        fleet_wp = fprob.decode(fprob.lower + rng.random((m, fprob.dim)) * (fprob.upper - fprob.lower))
        fleet_cost(fleet_wp)
        fvec = FleetVectorEnv(m, scenario=fleet_sc)
        fvec.reset(seed=args.seed)
        fvec_one = FleetVectorEnv(m, one_shot=True, scenario=fleet_sc)
        fvec_one.reset(seed=args.seed)
        fleet_moves = rng.uniform(-1, 1, (m, fvec.n_uav, 3))
        fleet_x = rng.uniform(-1, 1, (m, fvec.n_uav, 3 * fvec.n_waypoints))
        torch_env = FleetTorchEnv(num_envs=m, scenario=fleet_sc, seed=args.seed)
        td = torch_env.reset()
        td[("uav", "action")] = torch.as_tensor(fleet_moves, dtype=torch.float32)
        tstate = {"td": td, "action": td[("uav", "action")]}

        def torch_step(env=torch_env, st=tstate):
            _, nxt = env.step_and_maybe_reset(st["td"])
            nxt[("uav", "action")] = st["action"]
            st["td"] = nxt

        fleet_rows[m] = {
            "fleet raw PathCost": lambda wp=fleet_wp: fleet_cost(wp),
            "FleetVectorEnv": lambda e=fvec, a=fleet_moves: e.step_arrays(a),
            "FleetVectorEnv one-shot": lambda e=fvec_one, a=fleet_x: e.step_arrays(a),
            "FleetTorchEnv": torch_step,
        }
    fleet_moves = rng.uniform(-1, 1, (n, fleet_sc.n_uav, 3))

    pz = [multi_uav_v0.parallel_env(scenario=fleet_sc) for _ in range(n)]
    for i, e in enumerate(pz):
        e.reset(seed=args.seed + i)
    pz_actions = [
        {a: fleet_moves[i, j].astype(np.float32) for j, a in enumerate(pz[0].possible_agents)} for i in range(n)
    ]

    def pz_loop():
        for e, act in zip(pz, pz_actions, strict=True):
            if not e.agents:
                e.reset()
            e.step(act)

    py = None
    if not args.no_vmas:
        try:
            py = vmas_python()
        except (subprocess.CalledProcessError, OSError, StopIteration) as exc:
            print(f"error: cannot set up the VMAS peers environment {VMAS_VENV}: {exc}", file=sys.stderr)
            sys.exit(2)

    contenders = {
        "raw PathCost, batch": lambda: cost(wp),
        "native vector env": lambda: native.step(actions),
        "SyncVectorEnv": lambda: sync.step(actions),
        "raw PathCost, 1 path": lambda: cost(one),
        "UAVPath-v0 (gym.make)": seq_step,
        "env layer alone": layer_step,
        "sequential native vector env": lambda: seq_native.step(moves),
        "sequential SyncVectorEnv": lambda: seq_sync.step(moves),
        "parallel_env loop": pz_loop,
    }
    counts = [1] if args.threads == 1 else [1, args.threads]
    many_rows = ("FleetVectorEnv", "FleetTorchEnv")  # also timed at --threads when > 1
    best = dict.fromkeys(contenders, 0.0)
    fbest = {m: dict.fromkeys(row, 0.0) for m, row in fleet_rows.items()}  # calls/s per copy count
    many = {m: dict.fromkeys(many_rows, 0.0) for m in copies}
    vmas_best = {k: dict.fromkeys(copies, 0.0) for k in counts}  # env-steps/s
    vmas_versions: dict = {}
    for _ in range(args.rounds):
        for k in counts:
            set_threads(k)
            if k == 1:
                for name, fn in contenders.items():
                    best[name] = max(best[name], rate(fn, args.seconds))
            for m, row in fleet_rows.items():
                for name, fn in row.items():
                    if k == 1:
                        fbest[m][name] = max(fbest[m][name], rate(fn, args.seconds))
                    elif name in many_rows:
                        many[m][name] = max(many[m][name], rate(fn, args.seconds))
            if py is not None:
                r, vmas_versions = vmas_rates(py, args, copies, k)
                for m in copies:
                    vmas_best[k][m] = max(vmas_best[k][m], r[m])
    set_threads(1)

    paths = {
        k: v * n
        for k, v in best.items()
        if k not in ("raw PathCost, 1 path", "UAVPath-v0 (gym.make)", "env layer alone")
    }
    print(
        f"scenario {sc.name}: n_waypoints={sc.n_waypoints}, n_samples={sc.n_samples}, PathCost backend {cost.backend}"
    )
    print(f"one-shot env, {n} copies (env-steps/s = paths scored/s; best of {args.rounds} x {args.seconds:g} s)")
    print(f"  raw batched PathCost on {n} paths : {paths['raw PathCost, batch']:>12,.0f} paths/s")
    print(f"  native vector env                 : {paths['native vector env']:>12,.0f} env-steps/s")
    print(f"  SyncVectorEnv                     : {paths['SyncVectorEnv']:>12,.0f} env-steps/s")
    print(
        f"  native / SyncVectorEnv            : {paths['native vector env'] / paths['SyncVectorEnv']:>12.2f} x  (target >= 3)"
    )
    print(
        f"  native / raw PathCost             : {paths['native vector env'] / paths['raw PathCost, batch']:>12.1%}    (target >= 80%)"
    )
    print("sequential env UAVPath-v0, single-threaded")
    print(f"  gym.make('uavplan/UAVPath-v0')    : {best['UAVPath-v0 (gym.make)']:>12,.0f} steps/s  (target >= 5,000)")
    print(f"  raw PathCost on 1 path (ceiling)  : {best['raw PathCost, 1 path']:>12,.0f} calls/s")
    print(
        f"  env / raw 1-path PathCost         : {best['UAVPath-v0 (gym.make)'] / best['raw PathCost, 1 path']:>12.1%}"
    )
    print(
        f"  env layer alone (cost cached)     : {best['env layer alone']:>12,.0f} steps/s"
        f"  ({1e6 / best['env layer alone']:.0f} us per step)"
    )
    print(f"sequential env UAVPath-v0, {n} copies")
    print(f"  native vector env                 : {paths['sequential native vector env']:>12,.0f} env-steps/s")
    print(f"  SyncVectorEnv                     : {paths['sequential SyncVectorEnv']:>12,.0f} env-steps/s")
    print(
        f"  native / SyncVectorEnv            : "
        f"{paths['sequential native vector env'] / paths['sequential SyncVectorEnv']:>12.2f} x"
    )
    print(
        f"fleet {fleet_sc.name} ({fleet_sc.n_uav} UAVs, n_waypoints={fleet_sc.n_waypoints}), env-steps/s (one env-step = "
        f"one fleet step, every UAV acts), 1 thread; best of {args.rounds} x {args.seconds:g} s"
    )
    vname = f"VMAS {vmas_versions.get('vmas')} nav." if py is not None else "VMAS (off)"
    print(
        f"  {'copies':>6} {'raw PathCost':>12} {'FleetVectorEnv':>14} {'one-shot':>9} {'FleetTorchEnv':>13} "
        f"{vname:>15} {'FVE/VMAS':>8} {'FTE/VMAS':>8} {'FVE/raw':>7}"
    )
    for m in copies:
        r = {k: v * m for k, v in fbest[m].items()}
        v = vmas_best[1][m] if py is not None else float("nan")
        print(
            f"  {m:>6,} {r['fleet raw PathCost']:>12,.0f} {r['FleetVectorEnv']:>14,.0f} "
            f"{r['FleetVectorEnv one-shot']:>9,.0f} {r['FleetTorchEnv']:>13,.0f} {v:>15,.0f} "
            f"{r['FleetVectorEnv'] / v:>7.2f}x {r['FleetTorchEnv'] / v:>7.2f}x {r['FleetVectorEnv'] / r['fleet raw PathCost']:>7.1%}"
        )
    print(
        "  (targets: FleetVectorEnv / VMAS >= 2 at 64 copies, >= 1 at 1,024; raw PathCost = the ceiling, one cost "
        "call per step)"
    )
    if n in fbest:
        fvec_rate = fbest[n]["FleetVectorEnv"] * n
        print(f"  {n} parallel_env in a Python loop: {paths['parallel_env loop']:>12,.0f}")
        print(f"  FleetVectorEnv / parallel_env loop at {n} copies: {fvec_rate / paths['parallel_env loop']:.2f} x")
    if py is not None:
        print(f"  VMAS: {vmas_versions.get('vmas')} navigation, 3 agents, torch {vmas_versions.get('torch')}")
    if args.threads > 1:
        k = args.threads
        print(f"  at {k} threads (ours: numba, torch, BLAS; VMAS: torch):")
        print(f"  {'copies':>6} {'FleetVectorEnv':>14} {'FleetTorchEnv':>13} {'VMAS':>10} {'FVE/VMAS':>8}")
        for m in copies:
            v = vmas_best[k][m] if py is not None else float("nan")
            fv = many[m]["FleetVectorEnv"] * m
            print(f"  {m:>6,} {fv:>14,.0f} {many[m]['FleetTorchEnv'] * m:>13,.0f} {v:>10,.0f} {fv / v:>7.2f}x")


if __name__ == "__main__":
    main()
