"""Compile the numba kernels before a clock starts, and say when compiling happens.

numba compiles a kernel the first time it is called with a new signature (argument types), and
with ``cache=True`` (every kernel of the project) writes the machine code to its disk cache
(``NUMBA_CACHE_DIR``, else ``__pycache__`` beside the module), so a later process only loads it.
The first compile takes seconds to tens of seconds (the fused cost kernel alone about 10 s on a
loaded 2-core machine). Two things follow:

* anything timed (a planner's wall-clock limit, a reported run time) must not pay for a compile:
  :func:`warm_up` calls every kernel signature the cost and the world queries use on tiny inputs,
  once per process (a cache load when the cache is warm: milliseconds), and callers run it before
  their clocks start;
* a user waiting for a compile is told: :func:`compile_notice` listens to numba's
  ``"numba:compile"`` events (numba fires them only for a real compile, never for a cache load)
  and prints one line, ``compiling numba kernels (once per machine; numba caches them) ...``,
  completed with ``done, N kernels in S s`` when the block ends.

Several processes starting on a cold cache at once (pytest-xdist's workers) would each compile every
kernel at the same time: :func:`fill_cache` compiles them once, split over a few subprocesses run
side by side, before those processes start (``tests/conftest.py``).

The kernels' signatures do not depend on the scenario (every :class:`CompiledScenario` holds
read-only arrays of the same types), so one warm-up serves every scenario of the process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import IO, Any

import numpy as np

from uavplan_env._backend import numba_available

__all__ = ["CompileLog", "compile_notice", "fill_cache", "warm_up"]

_WARM: set[str] = set()


@dataclass
class CompileLog:
    """What :func:`compile_notice` saw: ``kernels`` (names of the kernels numba compiled, in order)
    and ``seconds`` (wall time spent in those compiles)."""

    kernels: list[str] = field(default_factory=list)
    seconds: float = 0.0


#: ``sys.stderr`` when this module was imported, the default ``file`` of :func:`compile_notice`, which
#: stands for the stderr current at the call (a stream bound at import may be closed by then).
_IMPORT_STDERR = sys.stderr

#: The open :func:`compile_notice` blocks, innermost last: only the innermost one reports.
_OPEN: list[object] = []

#: The notice's opening, printed when the first compile starts; :func:`_done` completes the line.
_NOTICE = "compiling numba kernels (once per machine; numba caches them on disk) ..."


def _done(n: int, seconds: float) -> str:
    """The notice's ending: `` done, N kernels in S s``."""
    return f" done, {n} kernel{'s' * (n != 1)} in {seconds:.1f} s"


@contextmanager
def compile_notice(file: IO[str] | None = sys.stderr, enabled: bool = True) -> Iterator[CompileLog]:
    """Within the block, announce numba compiles: at the first one, ``compiling numba kernels ...``
    on ``file`` (default stderr), completed on the same line at the end of the block with the
    number of kernels and the seconds they took. Nothing is printed when nothing compiles (a warm
    cache) or when ``enabled`` is False or ``file`` None; the :class:`CompileLog` is filled either
    way. Blocks nest: a compile is reported by the innermost reporting block only."""
    log = CompileLog()
    if file is _IMPORT_STDERR:  # the default: the stderr of this call (a test or a redirect may have swapped it)
        file = sys.stderr
    if not numba_available():
        yield log
        return
    from numba.core import event

    state = {"depth": 0, "t0": 0.0, "said": False}
    me = object()
    reporting = enabled and file is not None  # a silent block leaves the report to an enclosing one

    class Listener(event.Listener):
        def on_start(self, ev: Any) -> None:
            if reporting and _OPEN[-1] is not me:
                return
            if state["depth"] == 0:
                state["t0"] = time.perf_counter()
                disp = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
                log.kernels.append(getattr(disp, "__name__", "?"))
                if file is not None and reporting and not state["said"]:
                    print(_NOTICE, end="", file=file)
                    file.flush()
                    state["said"] = True
            state["depth"] += 1

        def on_end(self, ev: Any) -> None:
            if reporting and _OPEN[-1] is not me:
                return
            state["depth"] -= 1
            if state["depth"] == 0:
                log.seconds += time.perf_counter() - state["t0"]

    listener = Listener()
    if reporting:
        _OPEN.append(me)
    event.register("numba:compile", listener)
    try:
        yield log
    finally:
        event.unregister("numba:compile", listener)
        if reporting:
            _OPEN.remove(me)
        if state["said"] and file is not None:
            print(_done(len(log.kernels), log.seconds), file=file, flush=True)


def _straight_control_points(cs: Any, n_waypoints: int, fleets: int) -> np.ndarray:
    """(fleets, n_uav, n_waypoints + 2, 3): every UAV's start-goal line, a valid kernel input."""
    t = np.linspace(0.0, 1.0, n_waypoints + 2)[:, None]
    line = cs.starts[:, None, :] * (1.0 - t) + cs.goals[:, None, :] * t  # (n_uav, n_control, 3)
    # a writable copy: numba compiles a read-only array (broadcast_to's view) as another type
    return np.array(np.broadcast_to(line, (fleets, *line.shape)))


def warm_up(
    scenario: Any = "paper-single", world: bool = True, file: IO[str] | None = None, enabled: bool = True
) -> CompileLog:
    """Compile (or load from the disk cache) every numba kernel signature the cost model uses
    (``PathCost``: the serial and the multi-threaded fleet kernel, the terrain tables, the
    terrain bound table and the compiled assembly of terms and verdicts) and, with ``world``, the World queries (``segment_ok``, ``segments_free``,
    ``points_free``: one kernel), on tiny inputs of ``scenario`` (a Scenario or built-in name).
    Once per process; a no-op without numba (``UAVPLAN_NO_NUMBA``). A compile is announced on
    ``file`` (None: nothing printed) by :func:`compile_notice`, whose log is returned."""
    todo = {"serial", "parallel"} | ({"world"} if world else set())
    todo -= _WARM
    with compile_notice(file, enabled) as log:
        if numba_available() and todo:
            _compile(scenario, todo)
    return log


def _compile(scenario: Any, todo: set[str]) -> None:
    from uavplan_env import _kernels
    from uavplan_env.scenario import load_scenario
    from uavplan_env.world.compiled import compile_scenario

    sc = load_scenario(scenario)
    cs = compile_scenario(sc)
    if "serial" in todo:
        from uavplan_env.cost import PathCost

        raw, _ = _kernels.raw_numba(cs, _straight_control_points(cs, sc.n_waypoints, 1))  # fleet_serial, terrain_tables
        PathCost(sc, backend="numba").assemble(raw)  # the compiled assembly (uavplan_env._assembly)
        consts, pinv = _kernels.terrain_tables(cs)
        _kernels.terrain_bounds(cs, consts, pinv, 2)  # built mid-run otherwise (kernel_tables)
        _WARM.add("serial")
    if "parallel" in todo:
        many = _straight_control_points(cs, sc.n_waypoints, -(-_kernels.PARALLEL_MIN_PATHS // sc.n_uav))
        _kernels.raw_numba(cs, many)  # fleet_parallel (when numba runs more than one thread)
        _WARM.add("parallel")
    if "world" in todo:
        from uavplan_env.world import World

        w = World(sc, margin=0.5)  # a planner's inflated world: the same types as margin 0
        a = np.array(sc.starts[0], dtype=np.float64)
        w.segment_ok(a, np.array(sc.goals[0], dtype=np.float64), 1.0)
        w.segment_ok(a, a, None)
        _WARM.add("world")


#: The parts of :func:`fill_cache`, one subprocess each, balanced by their compile times from an empty
#: cache, one part at a time (``NUMBA_CACHE_DIR=$(mktemp -d) python -c "from uavplan_env.warmup import
#: _fill_part; _fill_part(['serial'])"`` prints the kernels and seconds; 2026-12-21 00:00 UTC, load 1-2
#: on the 2-core machine): the serial cost kernel with the terrain tables 62 s and the World's kernel
#: 23 s; the threaded cost kernel 73 s. The compiled assembly (uavplan_env._assembly, in the serial
#: part since 21 December) adds 4.4 s (alone, 06:03 UTC, load 1.6).
FILL_PARTS: tuple[tuple[str, ...], ...] = (("serial", "world"), ("parallel",))


def fill_cache(processes: int = 2, file: IO[str] | None = None, timeout: float = 1800.0) -> CompileLog:
    """Fill numba's disk cache with every kernel :func:`warm_up` compiles, in ``processes`` (1 or 2)
    subprocesses run at once, each compiling a part of :data:`FILL_PARTS`: from an empty cache two
    processes take the time of the longest part (about 85 s on the 2-core machine) where one takes
    the sum (about 160 s). For a machine about to start several processes on a cold cache, which would
    otherwise each compile every kernel at the same time. With a warm cache each part only loads (a
    second or two, mostly imports). A no-op without numba.

    The subprocesses import the ``uavplan_env`` of this process (its folder first on ``PYTHONPATH``),
    so they fill the cache this process and its children read. A compile is announced on ``file``
    (None: nothing printed) in one line, as :func:`compile_notice` does. Returns the kernels compiled
    (in part order) and the wall seconds of the whole fill. Raises ``RuntimeError`` naming the part
    when a subprocess fails or outlives ``timeout`` seconds."""
    log = CompileLog()
    if not numba_available():
        return log
    if processes not in (1, 2):
        from uavplan_env.errors import ArgumentError

        raise ArgumentError(f"processes must be 1 or 2, got {processes!r}")
    parts = FILL_PARTS if processes == 2 else (tuple(p for part in FILL_PARTS for p in part),)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    code = "import sys; from uavplan_env.warmup import _fill_part; _fill_part(sys.argv[1:])"
    t0 = time.perf_counter()
    procs = [
        (
            part,
            subprocess.Popen(
                [sys.executable, "-c", code, *part], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
            ),
        )
        for part in parts
    ]
    failed = ""
    for part, proc in procs:
        try:
            out, err = proc.communicate(timeout=max(1.0, timeout - (time.perf_counter() - t0)))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            failed = failed or f"fill_cache: part {'+'.join(part)} still compiling after {timeout:.0f} s"
            continue
        if proc.returncode != 0:
            last = (err.strip().splitlines() or ["no output"])[-1]
            failed = failed or f"fill_cache: part {'+'.join(part)} exited with status {proc.returncode}: {last}"
            continue
        log.kernels += json.loads(out.strip().splitlines()[-1])["kernels"]
    log.seconds = time.perf_counter() - t0
    if failed:
        raise RuntimeError(failed)
    if log.kernels and file is not None:
        processes_used = f"{len(parts)} process{'es' * (len(parts) != 1)}"
        print(f"{_NOTICE}{_done(len(log.kernels), log.seconds)} ({processes_used})", file=file, flush=True)
    return log


def _fill_part(part: list[str]) -> None:
    """One subprocess of :func:`fill_cache`: compile ``part`` (names of :data:`FILL_PARTS`), print the
    kernels compiled as one JSON line."""
    with compile_notice(None) as log:
        _compile("paper-single", set(part))
    print(json.dumps({"kernels": log.kernels, "seconds": log.seconds}))
