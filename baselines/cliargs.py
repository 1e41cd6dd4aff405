"""Argument checks shared by every ``uavplan`` command: integer types for argparse and ``--out``.

Every check fails with a message naming what is allowed; ``uavplan`` (``baselines.cli``) turns it
into one line on stderr and exit code 2, before any work starts.
"""

from __future__ import annotations

import argparse
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = [
    "LIMITS",
    "HelpFormatter",
    "bounded_int",
    "describe",
    "nonnegative_int",
    "out_dir_problem",
    "positive_int",
    "torch_device",
]

#: Caps on the size of the work one command may ask for (the error text names each; docs/model.md "Limits").
LIMITS: dict[str, int] = {
    "pop_size": 100_000,  # --pop-size: one population is (pop_size, dim) float64
    "iterations": 1_000_000,  # --iterations
    "runs": 10_000,  # bench --runs per (task, algorithm)
    "steps": 100_000_000,  # env steps (cost evaluations) of one training run
    "budget": 100_000_000,  # bench versus --budget: cost evaluations per agent and run
    "budget_multiplier": 1_000_000,  # bench bbob --budget-multiplier: evaluations per run / dim (x 100 dims: 1e8)
    "time_limit": 3_600,  # --time-limit: wall seconds of planning per UAV
    "n_envs": 1_024,  # env copies of one training run (the n_envs hyperparameter)
    "name": 255,  # characters of one path component (NAME_MAX on Linux)
    "path": 4096,  # characters of a whole path (PATH_MAX on Linux)
}


def _int_at_least(text: str, low: int) -> int:
    try:
        value = int(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {value}")
    return value


def bounded_int(key: str, low: int = 1) -> Callable[[str], int]:
    """argparse type: an integer in ``[low, LIMITS[key]]``; the error names the limit."""
    high = LIMITS[key]

    def parse(text: str) -> int:
        value = _int_at_least(text, low)
        if value > high:
            raise argparse.ArgumentTypeError(
                f"must be an integer in [{low}, {high}] (the limit LIMITS[{key!r}]), got {value}"
            )
        return value

    parse.__name__ = f"integer in [{low}, {high}]"
    return parse


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (``"True"``, ``"1.5"``, ``"-3"`` are refused)."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0 (seeds)."""
    return _int_at_least(text, 0)


def torch_device(text: str) -> str:
    """argparse type: a torch device name (``cpu``, ``cuda``, ``cuda:1``, ``mps``); torch is imported here.

    Without torch the name is passed on unchecked: the command then says which extra it needs
    (:func:`baselines.extras.require`) instead of this argument failing.
    """
    from baselines.extras import installed

    if not installed("torch"):
        return text
    import torch

    try:
        torch.device(text)
    except (RuntimeError, TypeError, ValueError):
        raise argparse.ArgumentTypeError(
            f"must be a torch device such as cpu, cuda, cuda:0 or mps, got {text!r}"
        ) from None
    return text


def out_dir_problem(path: str | os.PathLike) -> str | None:
    """Why ``path`` cannot be an output directory, or None when it can.

    It can when it is a writable directory, or does not exist yet and its nearest existing parent
    is a directory where one can be created. Probed with a temporary entry that is removed at
    once, so nothing is left behind (``/dev/null``, an existing file, ``/proc/...`` and read-only
    places are refused).
    """
    text = os.fspath(path)
    if not text:
        return "an empty path; allowed: a directory path (use '.' for the current directory)"
    if "\0" in str(text):
        return "a path with a NUL character; allowed: a directory path"
    if len(text) > LIMITS["path"]:
        return f"a path of {len(text)} characters; allowed: at most {LIMITS['path']} characters"
    longest = max((len(part) for part in Path(text).parts), default=0)
    if longest > LIMITS["name"]:
        return f"a path component of {longest} characters; allowed: at most {LIMITS['name']} characters per name"
    try:
        return _dir_problem(Path(text))
    except OSError as exc:
        return f"{text!r} cannot be used: {exc.strerror or exc}; allowed: a writable directory"


def _dir_problem(p: Path) -> str | None:
    if p.exists() and not p.is_dir():
        return f"{str(p)!r} exists and is not a directory; allowed: a directory, or a path where one can be created"
    probe_in = p
    while not probe_in.exists():
        parent = probe_in.parent
        if parent == probe_in:
            break
        probe_in = parent
    if not probe_in.is_dir():
        return f"{str(probe_in)!r} is not a directory, so {str(p)!r} cannot be created; allowed: a directory path"
    try:
        if probe_in == p:
            with tempfile.TemporaryFile(dir=p):
                pass
        else:
            os.rmdir(tempfile.mkdtemp(dir=probe_in))
    except OSError as exc:
        what = "written to" if probe_in == p else f"created (in {str(probe_in)!r})"
        return f"{str(p)!r} cannot be {what}: {exc.strerror}; allowed: a writable directory"
    return None


_REST_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")
_REST_LITERAL = re.compile(r"``([^`]+)``")


def describe(doc: str | None, fallback: str = "") -> str:
    """The first line of a module docstring as a ``--help`` description, without reST markup
    (``x`` and :role:`x` become x)."""
    text = (doc or fallback).strip().splitlines()[0] if (doc or fallback).strip() else ""
    return _REST_LITERAL.sub(r"\1", _REST_ROLE.sub(r"\1", text))


class HelpFormatter(argparse.HelpFormatter):
    """``--help`` that states each option's default once: appended as ``(default X)`` only when the
    help text does not already say its default and the default is a value (not None or False)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        # identity, not equality: a default of 0 is a value to state, unlike None or False (0 == False)
        if (
            "default" in text
            or default is None
            or default is False
            or default == argparse.SUPPRESS
            or not action.option_strings
        ):
            return text
        return f"{text} (default {default})"
