"""The on-disk result store of one sweep: ``--out/results.csv``, ``--out/runs/``, ``--out/bench.json``.

Layout::

    OUT/bench.json        the command fingerprint (benchmark + every argument that changes results)
    OUT/results.csv       one row per finished run, appended at once (single write, flush, fsync)
    OUT/runs/<key>.npz    per run: ``curve`` (iterations,) best-so-far and ``x`` (dim,) best vector, and
                          the benchmark's own arrays (``RunOutcome.arrays``, e.g. a front)
    OUT/summary.md, *.png rendered from the above by the benchmark's ``report``

Only the parent process writes, and only one process per ``--out``: :meth:`Store.lock` holds an
exclusive ``filelock`` on ``OUT/.lock`` for the whole run, so a second ``uavplan bench`` on the same
``--out`` fails at once with one line (two concurrent ``--resume`` runs used to append the same
runs twice). A run's ``.npz`` is written (atomically, via rename) before its CSV row, so a row
always has its curve. On ``--resume`` every stored row is verified (:func:`row_problem`: the
numbers parse, counts are integers >= 0, seconds finite, the key is the one its task, algorithm and
run give, keys unique) and so is every run file (:func:`run_file_problem`: it loads with
``allow_pickle=False`` and holds a 1-D float ``curve``, and ``x`` 1-D float if present); a torn last
line, a damaged row or run file is dropped (with a note on stderr) and that run is run again.
Without ``--resume`` an ``--out`` that already holds results is refused; with it, the fingerprint
must match the one on disk. :func:`read_results` (what ``report`` reads) refuses duplicate keys,
damaged rows, a torn last line and lines with the wrong field count instead of counting (or
silently skipping) them; a ``results.csv`` that is not UTF-8 text or not a regular file is one
:class:`BenchError` for both.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import sys
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from baselines.bench.spec import BenchError, RunOutcome, RunSpec, run_key

__all__ = [
    "Store",
    "COMMON_COLUMNS",
    "read_results",
    "load_run",
    "row_problem",
    "run_file_problem",
    "RESULTS",
    "META",
    "RUNS",
    "LOCK",
]

RESULTS = "results.csv"
META = "bench.json"
RUNS = "runs"
PACK = "runs.npz"
LOCK = ".lock"

COMMON_COLUMNS = [
    "benchmark",
    "task",
    "algorithm",
    "run",
    "seed",
    "best",
    "evaluations",
    "iterations",
    "seconds",
    "key",
]


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _csv_line(values: list[Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


def _format(value: Any) -> Any:
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_results(out: str | Path) -> list[dict[str, str]]:
    """The rows of ``OUT/results.csv`` as dicts of strings.

    Raises :class:`BenchError` for a file that is not UTF-8 text or not a regular file, a torn
    last line, a line with the wrong number of fields, a damaged row or a key that appears twice:
    a report must not count a run twice, nor miss one silently (``--resume`` repairs all but the
    first two).
    """
    path = Path(out) / RESULTS
    if not path.exists():
        raise BenchError(f"{path} does not exist: no results to report")
    rows, _, broken = _parse(_read_results_file(path), path)
    if broken:
        raise BenchError(f"{path} {broken[0]}; rerun the sweep with --resume to repair it")
    seen: dict[str, int] = {}
    for i, row in enumerate(rows, start=2):  # line numbers: the header is line 1
        problem = row_problem(row)
        if problem:
            raise BenchError(f"{path} line {i}: {problem}; rerun the sweep with --resume to repair it")
        if row["key"] in seen:
            raise BenchError(
                f"{path} line {i}: run {row['key']} is already on line {seen[row['key']]} (a duplicate "
                "would be counted twice); rerun the sweep with --resume to repair it"
            )
        seen[row["key"]] = i
    return rows


def row_problem(row: dict[str, str]) -> str | None:
    """Why a stored row of the common columns is damaged, or None (see the module docstring)."""
    ints = {}
    for col in ("run", "seed", "evaluations", "iterations"):
        try:
            ints[col] = int(row.get(col, ""))
        except (TypeError, ValueError):
            return f"{col} = {row.get(col)!r} is not an integer"
        if ints[col] < 0:
            return f"{col} = {ints[col]} is negative"
    try:
        float(row.get("best", ""))  # a non-finite best is a result (every evaluation non-finite)
        seconds = float(row.get("seconds", ""))
    except (TypeError, ValueError):
        return f"best = {row.get('best')!r} or seconds = {row.get('seconds')!r} is not a number"
    if not (math.isfinite(seconds) and seconds >= 0):
        return f"seconds = {seconds} is not a finite number >= 0"
    task, algorithm = row.get("task", ""), row.get("algorithm", "")
    if row.get("key") != run_key(task, algorithm, ints["run"]):
        return f"key {row.get('key')!r} is not the key of task {task!r}, algorithm {algorithm!r}, run {ints['run']}"
    return None


def run_file_problem(path: Path) -> str | None:
    """Why ``runs/<key>.npz`` is damaged, or None: it must load without pickle and hold a 1-D float
    ``curve`` of at least one point (and ``x``, if present, 1-D float)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {name: z[name] for name in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        return f"{path.name} does not load ({type(exc).__name__})"
    curve = arrays.get("curve")
    if curve is None or curve.ndim != 1 or curve.size < 1 or curve.dtype.kind != "f":
        return f"{path.name} has no 1-D float curve"
    x = arrays.get("x")
    if x is not None and (x.ndim != 1 or x.dtype.kind != "f"):
        return f"{path.name} has an x that is not a 1-D float array"
    return None


def _read_results_file(path: Path) -> bytes:
    """The bytes of ``results.csv``; BenchError for a directory, device or FIFO in its place."""
    import stat

    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise BenchError(f"{path} is not a regular file (a directory, FIFO or device); allowed: a results.csv file")
        return path.read_bytes()
    except OSError as exc:
        raise BenchError(f"{path} cannot be read: {exc.strerror or exc}") from None


def _parse(data: bytes, path: Path) -> tuple[list[dict[str, str]], list[str], list[str]]:
    """(complete rows, header, broken lines) of CSV bytes. A torn last line (no newline) and a
    line whose field count is not the header's are not rows: each is described in ``broken``
    ("line N: ..."). Bytes that are not UTF-8 are one BenchError naming the file."""
    if not data:
        return [], [], []
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BenchError(
            f"{path} is not UTF-8 text (byte {exc.start}): not a results file this command wrote; "
            "move it away or choose another --out"
        ) from None
    cut = text.rfind("\n") + 1
    reader = csv.reader(io.StringIO(text[:cut]))
    lines = [(reader.line_num, r) for r in reader]
    broken: list[str] = []
    rows = []
    header = lines[0][1] if lines else []
    for i, r in lines[1:]:
        if len(r) == len(header):
            rows.append(dict(zip(header, r, strict=True)))
        else:
            broken.append(f"line {i}: {len(r)} fields, the header has {len(header)}")
    if cut < len(text):
        n = lines[-1][0] + 1 if lines else 1
        broken.append(f"line {n}: the last line is cut short (torn: {len(text) - cut} characters without a newline)")
    return rows, header, broken


def load_run(out: str | Path, key: str, _cache: dict = {}) -> dict[str, np.ndarray]:  # noqa: B006
    """``{"curve": (iterations,), "x": (dim,)}`` of run ``key`` from ``runs/<key>.npz`` or ``runs.npz``.

    A thinned pack (``bench report --pack --pack-every k``) adds ``curve_it``: the 1-based
    iteration of each kept curve point.
    """
    out = Path(out)
    single = out / RUNS / f"{key}.npz"
    if single.exists():
        with np.load(single, allow_pickle=False) as z:
            return {name: z[name] for name in z.files}
    pack = out / PACK
    if pack.exists():
        stamp = (str(pack), pack.stat().st_mtime_ns)
        if _cache.get("stamp") != stamp:
            with np.load(pack, allow_pickle=False) as z:
                data = {name: z[name] for name in z.files}
            data["index"] = {str(k): i for i, k in enumerate(data["keys"])}
            _cache["data"], _cache["stamp"] = data, stamp
        data = _cache["data"]
        i = data["index"].get(key)
        if i is not None:
            n = int(data["curve_len"][i])
            run = {"curve": data["curves"][i, :n]}
            if "curve_it" in data:
                run["curve_it"] = data["curve_it"][i, :n]
            if int(data["x_len"][i]):
                run["x"] = data["x"][i, : int(data["x_len"][i])]
            return run
    raise BenchError(f"no curve for run {key} in {out / RUNS} or {pack}")


class Store:
    """Append-only result store of one sweep (see the module docstring)."""

    def __init__(self, out: Path, columns: list[str]) -> None:
        self.out = out
        self.columns = columns
        self.results = out / RESULTS
        self.runs_dir = out / RUNS
        self.finished: dict[str, dict[str, str]] = {}
        self._fd: int | None = None

    # ------------------------------------------------------------------ opening
    @staticmethod
    @contextlib.contextmanager
    def lock(out: str | Path) -> Iterator[None]:
        """Hold an exclusive lock on ``OUT/.lock`` (``filelock``) for the block; creates ``out``. The
        file exists only while the lock is held.

        Raises :class:`BenchError` at once when another process holds it.
        """
        from filelock import FileLock, Timeout

        out = Path(out)
        if out.exists() and not out.is_dir():
            raise BenchError(f"--out {out} exists and is not a directory")
        out.mkdir(parents=True, exist_ok=True)
        lock = FileLock(str(out / LOCK), timeout=0)
        try:
            lock.acquire()
        except Timeout:
            raise BenchError(
                f"--out {out} is in use by another `uavplan bench` run (it holds {out / LOCK}); "
                "wait for it to finish, or choose another --out"
            ) from None
        try:
            yield
        finally:
            # unlinked while still held, so --out keeps no empty .lock: a peer that opened the old
            # file sees it unlinked when its flock succeeds and does not take it (filelock 4.7)
            (out / LOCK).unlink(missing_ok=True)
            lock.release()

    @classmethod
    def check(cls, out: str | Path, meta: dict[str, Any], resume: bool) -> None:
        """Refuse, before anything is written, an ``--out`` that holds results it may not touch."""
        out = Path(out)
        if out.exists() and not out.is_dir():
            raise BenchError(f"--out {out} exists and is not a directory")
        held = (out / RESULTS).exists() or (out / META).exists()
        if not held:
            return
        old = cls._read_meta(out)
        same = old is not None and old.get("fingerprint") == meta["fingerprint"]
        if not resume:
            what = "this same command (pass --resume to finish it)" if same else "a different command"
            raise BenchError(
                f"--out {out} already holds results of {what}; pass --resume to continue, or choose another --out"
            )
        if old is None:
            raise BenchError(f"--out {out} holds {RESULTS} without a readable {META}; cannot resume it")
        if not same:
            diff = _diff(old.get("fingerprint", {}), meta["fingerprint"])
            raise BenchError(
                f"--resume: --out {out} holds results of a different command ({diff}); choose another --out"
            )

    @classmethod
    def open(cls, out: str | Path, meta: dict[str, Any], columns: list[str], resume: bool) -> Store:
        """Create or reopen the store; afterwards ``finished`` maps run keys to their rows."""
        out = Path(out)
        cls.check(out, meta, resume)
        store = cls(out, columns)
        if (out / RESULTS).exists():
            store._recover()
            store._note_resume(meta)
        else:
            out.mkdir(parents=True, exist_ok=True)
            store.runs_dir.mkdir(exist_ok=True)
            _atomic_write_bytes(out / META, (json.dumps(meta, indent=2, sort_keys=True) + "\n").encode())
            _atomic_write_bytes(store.results, _csv_line(columns).encode())
        store.runs_dir.mkdir(exist_ok=True)
        store._fd = os.open(store.results, os.O_WRONLY | os.O_APPEND)
        return store

    @staticmethod
    def _read_meta(out: Path) -> dict[str, Any] | None:
        try:
            return json.loads((out / META).read_text())
        except (OSError, ValueError):
            return None

    def _note_resume(self, meta: dict[str, Any]) -> None:
        """Record a resume in bench.json; warn when the code changed since the sweep started."""
        old = self._read_meta(self.out) or {}
        now = meta.get("code", {})
        before = old.get("code", {})
        if now and before and now.get("source_hash") != before.get("source_hash") and self.finished:
            print(
                f"warning: the source of {', '.join(('optimizers', 'uavplan_env', 'baselines'))} changed since this "
                f"sweep started (hash {before.get('source_hash')} -> {now.get('source_hash')}); results.csv will "
                f"mix runs of both versions (bench.json records it)",
                file=sys.stderr,
            )
        if now:
            resume = {"finished_before": len(self.finished), "code": now}
            if meta.get("machine"):
                resume["machine"] = meta["machine"]
            old.setdefault("resumes", []).append(resume)
            _atomic_write_bytes(self.out / META, (json.dumps(old, indent=2, sort_keys=True) + "\n").encode())

    def _recover(self) -> None:
        data = _read_results_file(self.results)
        rows, header, broken = _parse(data, self.results)
        if header and header != self.columns:
            raise BenchError(f"--resume: {self.results} has columns {header}, this command writes {self.columns}")
        kept: list[dict[str, str]] = []
        damaged: list[str] = list(broken)  # a torn or malformed line: dropped, its run (if any) runs again
        for row in rows:
            key = row.get("key", "")
            if key in self.finished:
                damaged.append(f"{key} (a duplicate row)")
                continue
            run_file = self.runs_dir / f"{key}.npz"
            problem = row_problem(row) or (run_file_problem(run_file) if run_file.exists() else "no run file")
            if problem:
                damaged.append(f"{key or '?'} ({problem})")
                if run_file.exists() and row_problem(row) is None:
                    run_file.unlink()  # written again when the run is
                continue
            self.finished[key] = row
            kept.append(row)
        if damaged:
            print(
                f"resume: {len(damaged)} stored row(s) dropped and to be run again: {'; '.join(damaged[:5])}"
                f"{' ...' if len(damaged) > 5 else ''}",
                file=sys.stderr,
            )
        if len(kept) != len(rows) or broken or not data.endswith(b"\n") or not header:
            text = _csv_line(self.columns) + "".join(_csv_line([r[c] for c in self.columns]) for r in kept)
            _atomic_write_bytes(self.results, text.encode())

    # ------------------------------------------------------------------ writing
    def append(self, spec: RunSpec, outcome: RunOutcome) -> dict[str, Any]:
        """Write the run's ``.npz`` then its CSV row (one write + fsync); return the row."""
        if self._fd is None:
            raise RuntimeError("store is closed")
        key = spec.key
        arrays: dict[str, Any] = {"curve": np.asarray(outcome.curve, dtype=float)}
        if outcome.x is not None:
            arrays["x"] = np.asarray(outcome.x, dtype=float)
        for name, value in outcome.arrays.items():
            if name in arrays:
                raise BenchError(f"run {key}: array name {name!r} is reserved")
            arrays[name] = np.asarray(value, dtype=float)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        tmp = self.runs_dir / f".{key}.tmp"
        tmp.write_bytes(buf.getvalue())
        os.replace(tmp, self.runs_dir / f"{key}.npz")
        row: dict[str, Any] = {
            "benchmark": spec.benchmark,
            "task": spec.task,
            "algorithm": spec.algorithm,
            "run": spec.run,
            "seed": spec.seed,
            "best": float(outcome.best),
            "evaluations": int(outcome.evaluations),
            "iterations": int(outcome.iterations),
            "seconds": round(float(outcome.seconds), 6),
            "key": key,
        }
        for name in self.columns:
            if name not in row:
                row[name] = outcome.extra.get(name, "")
        line = _csv_line([_format(row[c]) for c in self.columns]).encode()
        os.write(self._fd, line)
        os.fsync(self._fd)
        self.finished[key] = {c: str(_format(row[c])) for c in self.columns}
        return row

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _diff(old: dict[str, Any], new: dict[str, Any]) -> str:
    keys = sorted(set(old) | set(new))
    parts = [f"{k}: {old.get(k)!r} on disk vs {new.get(k)!r} now" for k in keys if old.get(k) != new.get(k)]
    return "; ".join(parts) or "unknown difference"
