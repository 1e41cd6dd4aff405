"""Run identity, seeds and command fingerprints.

A benchmark sweep is a list of independent :class:`RunSpec` s. Each spec carries everything its
run needs (the benchmark module that executes it, the task, the algorithm, the run index, the
derived seed and the run options), so a run is a pure function of its spec: the same spec gives
the same numbers in the parent process, in a spawned worker or on a Ray node.

Seeds: ``derive_seed(seed, benchmark, task, algorithm, run)`` hashes the run's identity with
BLAKE2b (never Python's salted ``hash()``) and mixes it with the user's ``--seed`` through
``numpy.random.SeedSequence``; the result is a 64-bit integer stored in ``results.csv``, so a
single run can be replayed with ``optimizers.create(algorithm, ..., seed=row_seed)``.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.errors import BenchError

__all__ = ["RunSpec", "RunOutcome", "stable_hash", "derive_seed", "run_key", "BenchError", "code_version"]

#: the packages whose source decides a sweep's numbers
CODE_PACKAGES = ("optimizers", "uavplan_env", "baselines")


def stable_hash(*parts: object) -> int:
    """Deterministic 64-bit hash of ``parts`` (their ``str()`` joined by a unit separator)."""
    text = "\x1f".join(str(p) for p in parts).encode("utf-8")
    return int.from_bytes(hashlib.blake2b(text, digest_size=8).digest(), "little")


def derive_seed(seed: int, benchmark: str, task: str, algorithm: str, run: int) -> int:
    """The seed of one run: a 64-bit int from ``--seed`` and the run's identity.

    Independent of the backend, the worker count and the order in which runs execute.
    """
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise BenchError(f"--seed must be an integer >= 0, got {seed!r}")
    ss = np.random.SeedSequence([int(seed), stable_hash(benchmark, task, algorithm, int(run))])
    return int(ss.generate_state(1, np.uint64)[0])


def run_key(task: str, algorithm: str, run: int) -> str:
    """File-system-safe, unique name of a run inside one sweep (used for ``runs/<key>.npz``)."""
    slug = re.sub(r"[^A-Za-z0-9_.+-]+", "_", f"{task}__{algorithm}__r{int(run):04d}")[-80:]
    return f"{slug}-{stable_hash(task, algorithm, int(run)) & 0xFFFFFFFF:08x}"


def machine_state() -> dict[str, Any]:
    """The machine a sweep runs on, when it starts (or resumes): CPUs, the load average over 1, 5 and
    15 minutes (``os.getloadavg``; None where the platform has none) and the UTC time. Wall times in
    a summary are read against it (the header prints it)."""
    import datetime
    import os

    try:
        load: list[float] | None = [round(v, 2) for v in os.getloadavg()]
    except (AttributeError, OSError):  # Windows; a platform without the counter
        load = None
    now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    return {"cpus": os.cpu_count(), "load_average": load, "utc": now}


def code_version() -> dict[str, Any]:
    """Provenance of the numbers: ``source_hash`` (BLAKE2b of every .py/.toml file of
    :data:`CODE_PACKAGES`), and when git is available ``commit`` and ``dirty`` (uncommitted
    changes in those packages)."""
    import importlib
    import subprocess
    from pathlib import Path

    h = hashlib.blake2b(digest_size=8)
    roots = []
    for name in CODE_PACKAGES:
        where = importlib.import_module(name).__file__
        if where is None:
            raise BenchError(f"code fingerprint: package {name!r} has no source file")
        root = Path(where).resolve().parent
        roots.append(root)
        for f in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".toml") and "__pycache__" not in p.parts):
            h.update(str(f.relative_to(root.parent)).encode())
            h.update(f.read_bytes())
    info: dict[str, Any] = {"source_hash": h.hexdigest()}
    try:
        top = roots[0].parent
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=top, capture_output=True, text=True, timeout=10)
        status = subprocess.run(
            ["git", "status", "--porcelain", "--", *CODE_PACKAGES], cwd=top, capture_output=True, text=True, timeout=10
        )
        if commit.returncode == 0:
            info["commit"] = commit.stdout.strip()
            info["dirty"] = bool(status.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        pass
    return info


@dataclass(frozen=True)
class RunSpec:
    """One independent run of a sweep.

    Attributes
    ----------
    module : str
        Dotted path of the benchmark module whose ``execute(spec)`` runs it.
    benchmark, task, algorithm : str
        Identity (``algorithm`` may be a variant label, e.g. ``sdscho-no-chaos_init``).
    run : int >= 0
        Repetition index.
    seed : int
        Derived 64-bit seed (:func:`derive_seed`).
    options : dict
        Run options (``pop_size``, ``iterations``, algorithm ``params``, ...); plain data only.
    """

    module: str
    benchmark: str
    task: str
    algorithm: str
    run: int
    seed: int
    options: dict[str, Any] = field(default_factory=dict, hash=False, compare=True)

    @property
    def key(self) -> str:
        return run_key(self.task, self.algorithm, self.run)


@dataclass
class RunOutcome:
    """What a run returns to the parent.

    Attributes
    ----------
    best : float
        Best objective value found.
    evaluations : int
        Objective evaluations spent.
    iterations : int
        Main-loop iterations completed.
    seconds : float
        Wall time of the optimisation loop in the worker.
    curve : (iterations,) float64 array
        Best-so-far value after each iteration.
    x : (dim,) float64 array or None
        Best decision vector.
    extra : dict
        Benchmark-specific result columns (``EXTRA_COLUMNS`` of the module).
    arrays : dict
        More named float arrays for the run's ``.npz`` (e.g. ``bench pareto``'s front ``F``, ``X``).
    """

    best: float
    evaluations: int
    iterations: int
    seconds: float
    curve: np.ndarray
    x: np.ndarray | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
