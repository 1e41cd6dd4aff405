"""Array arguments of the public functions, checked once: one named error instead of numpy's text.

``np.asarray(x, dtype=float)`` answers a string with "could not convert string to float", a ragged
list with "setting an array element with a sequence", ``None`` with a 0-d NaN array and a complex
number with a ``TypeError`` or a silently dropped imaginary part; none of these names the argument.
:func:`float_array` reads any array-like of real numbers (Python or numpy ints and floats, in lists,
tuples or arrays) and raises :class:`~uavplan_env.errors.ArgumentTypeError` naming the argument for
everything else (strings, bytes, None, bools, complex numbers, objects, ragged nesting).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavplan_env.errors import ArgumentError, ArgumentTypeError

__all__ = ["float_array", "shape_error", "short"]

#: numpy dtype kinds read as real numbers: signed and unsigned integers, floats (not bool, complex, text, objects)
REAL_KINDS = "iuf"


def short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` on one line, cut to ``limit`` characters (an array's repr spans many lines)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def float_array(value: Any, name: str, allowed: str) -> np.ndarray:
    """``value`` as a float64 array (any shape; the caller checks it), or one ``ArgumentTypeError``
    ``"{name}: got ...; allowed: {allowed}"``."""
    if isinstance(value, np.ndarray) and value.dtype.kind in REAL_KINDS:
        return value.astype(np.float64, copy=False)
    if value is None or isinstance(value, (str, bytes, bool, np.bool_, dict, set)):
        raise ArgumentTypeError(f"{name}: got {short(value)} ({type(value).__name__}); allowed: {allowed}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):  # ragged nesting, objects numpy cannot take in
        raise ArgumentTypeError(
            f"{name}: got {short(value)}, not a rectangular array of numbers; allowed: {allowed}"
        ) from None
    if arr.dtype.kind not in REAL_KINDS:
        what = {"b": "bools", "c": "complex numbers", "U": "strings", "S": "bytes", "O": "objects"}.get(
            arr.dtype.kind, f"dtype {arr.dtype}"
        )
        raise ArgumentTypeError(f"{name}: got an array of {what} ({short(value)}); allowed: {allowed}")
    return arr.astype(np.float64, copy=False)


def shape_error(name: str, shape: tuple[int, ...], allowed: str) -> ArgumentError:
    """The error of an array argument of the wrong shape."""
    return ArgumentError(f"{name}: got shape {shape}; allowed: {allowed}")
