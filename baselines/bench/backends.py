"""Where runs execute: ``serial`` (this process), ``process`` (a spawn-context process pool) or ``ray``.

Every backend maps the same top-level function, :func:`execute_spec`, over independent
:class:`~baselines.bench.spec.RunSpec` s and yields ``(spec, outcome)`` pairs as runs finish (in
completion order, which differs between backends; the numbers do not, since a run is a pure
function of its spec). The parent consumes the pairs and is the only writer of results.

Use a backend as a context manager: ``with open_backend(name, workers, address) as b:`` starts the
pool / connects to Ray (failing fast, before the caller writes anything) and ``b.map(specs)``
yields results. Ray is imported only here, only for ``--backend ray``.
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import signal
import socket
import sys
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from baselines.bench.spec import BenchError, RunOutcome, RunSpec

__all__ = ["BACKENDS", "WorkerDiedError", "execute_spec", "open_backend", "default_workers", "check_address"]

BACKENDS = ("serial", "process", "ray")

#: Ray's errors for a task whose worker (or node) died under it, not for an exception of the run itself
#: (that is a ``RayTaskError``): a SIGKILL, Ray's memory monitor, a lost node or raylet
_RAY_DEATHS = ("WorkerCrashedError", "OutOfMemoryError", "NodeDiedError", "LocalRayletDiedError")


class WorkerDiedError(RuntimeError):
    """A worker died under a run (killed by a signal, the out-of-memory killer, a lost Ray node): not a
    bug of the run. The process pool raises ``BrokenProcessPool`` for it, the Ray backend this; the
    runner gives either one line and keeps the runs finished so far for ``--resume``."""


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - non-Linux
        return os.cpu_count() or 1


def execute_spec(spec: RunSpec) -> RunOutcome:
    """Run one spec in whatever process this is: ``import spec.module; module.execute(spec)``."""
    return importlib.import_module(spec.module).execute(spec)


class _Serial:
    def __init__(self, workers: int) -> None:
        self.workers = 1

    def map(self, specs: Iterable[RunSpec]) -> Iterator[tuple[RunSpec, RunOutcome]]:
        for spec in specs:
            yield spec, execute_spec(spec)

    def close(self) -> None:
        pass

    def abort(self) -> None:
        pass


def _die_with_parent() -> None:
    """Worker initializer: on Linux, ask the kernel to SIGKILL this worker when its parent dies,
    so a killed sweep leaves no orphan finishing a run nobody will record."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
        except OSError:  # pragma: no cover - exotic libc
            pass
        if os.getppid() == 1:  # the parent died before prctl took effect
            os._exit(1)


class _Process:
    """Process pool in the ``spawn`` context (safe with threads, Ray and macOS/Windows)."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_die_with_parent
        )

    def map(self, specs: Iterable[RunSpec]) -> Iterator[tuple[RunSpec, RunOutcome]]:
        specs = list(specs)
        # A bounded window of in-flight runs keeps memory flat and lets an interrupt lose little.
        window = max(4 * self.workers, 8)
        it = iter(specs)
        running: dict[Any, RunSpec] = {}
        for spec in it:
            running[self.pool.submit(execute_spec, spec)] = spec
            if len(running) >= window:
                break
        while running:
            done, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for fut in done:
                spec = running.pop(fut)
                yield spec, fut.result()
                nxt = next(it, None)
                if nxt is not None:
                    running[self.pool.submit(execute_spec, nxt)] = nxt

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)

    def abort(self) -> None:
        """Interrupted: stop the workers now (their unfinished runs are not recorded anyway)."""
        for proc in list(getattr(self.pool, "_processes", {}).values()):
            proc.terminate()
        self.pool.shutdown(wait=False, cancel_futures=True)


def check_address(address: str, timeout: float = 3.0) -> None:
    """Fail fast when ``--address host:port`` (or ``ray://host:port``) accepts no TCP connection."""
    if address in ("auto", "local"):
        return
    target = address.split("://", 1)[-1]
    host, sep, port = target.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise BenchError(f"--address must be host:port, ray://host:port or 'auto', got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise BenchError(f"--address {address}: no Ray cluster reachable there ({exc.strerror or exc})") from None


class _Ray:
    """Ray tasks of one CPU each; a local cluster of ``workers`` CPUs unless ``address`` is given.

    Reuses an already initialised Ray (and then leaves it running).
    """

    def __init__(self, workers: int, address: str | None) -> None:
        if address:
            check_address(address)  # before the (slow) ray import: fail fast
        try:
            import ray
        except ModuleNotFoundError:
            raise BenchError("--backend ray needs the package 'ray': pip install 'uavplan[ray]'") from None
        self.ray = ray
        self.workers = workers
        self.owned = False
        if not ray.is_initialized():
            if address:
                try:
                    ray.init(address=address, log_to_driver=False)
                except (ConnectionError, RuntimeError, ValueError) as exc:
                    raise BenchError(f"--address {address}: cannot connect to Ray ({exc})") from None
            else:
                # "local": always a fresh local instance, never a cluster someone started with `ray start`
                ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
            self.owned = True
        # no retries: a run that killed its worker (out of memory) would most likely kill the next one too
        self.remote = ray.remote(num_cpus=1, max_retries=0)(execute_spec)
        self.deaths = tuple(c for c in (getattr(ray.exceptions, n, None) for n in _RAY_DEATHS) if c is not None)
        self.running: dict[Any, RunSpec] = {}

    def map(self, specs: Iterable[RunSpec]) -> Iterator[tuple[RunSpec, RunOutcome]]:
        ray = self.ray
        specs = list(specs)
        window = max(8 * self.workers, 16)
        it = iter(specs)
        running = self.running  # what abort() cancels

        def submit(spec: RunSpec) -> None:
            running[self.remote.remote(spec)] = spec

        for spec in it:
            submit(spec)
            if len(running) >= window:
                break
        while running:
            refs = list(running)
            ray.wait(refs, num_returns=1)  # block until one is ready, then take all that are
            ready, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
            for ref in ready:
                spec = running.pop(ref)
                try:
                    outcome = ray.get(ref)
                except self.deaths as exc:
                    raise WorkerDiedError(f"Ray {type(exc).__name__} in run {spec.key}") from None
                yield spec, outcome
                nxt = next(it, None)
                if nxt is not None:
                    submit(nxt)

    def close(self) -> None:
        if self.owned:
            self.ray.shutdown()

    def abort(self) -> None:
        """Interrupted or a worker died: cancel the runs still in flight (on a cluster we did not start,
        they would otherwise run on unrecorded), then shut down a Ray we started."""
        for ref in list(self.running):
            try:
                self.ray.cancel(ref, force=True)
            except Exception:  # noqa: BLE001 - already finished or its worker already gone
                pass
        self.running.clear()
        self.close()


class open_backend:  # noqa: N801 - used like a function: ``with open_backend(...) as b``
    """Context manager returning a started backend with ``.map(specs)`` and ``.workers``."""

    def __init__(self, name: str, workers: int, address: str | None = None) -> None:
        if name not in BACKENDS:
            raise BenchError(f"--backend must be one of {', '.join(BACKENDS)}, got {name!r}")
        if not isinstance(workers, int) or workers < 1:
            raise BenchError(f"--workers must be an integer >= 1, got {workers!r}")
        if address and name != "ray":
            raise BenchError("--address is only meaningful with --backend ray")
        self.name, self.workers, self.address = name, workers, address
        self.backend: Any = None

    def __enter__(self) -> Any:
        if self.name == "serial":
            self.backend = _Serial(self.workers)
        elif self.name == "process":
            self.backend = _Process(self.workers)
        else:
            self.backend = _Ray(self.workers, self.address)
        return self.backend

    def __exit__(self, *exc: object) -> None:
        if self.backend is not None:
            self.backend.close()
