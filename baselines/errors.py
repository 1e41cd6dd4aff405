"""Every error ``baselines`` raises on purpose, under one base: ``except BaselinesError``.

Each class also derives from the built-in type a caller would expect. The CLI prints any of them
as one line and exits with status 2 (``baselines.cli.main``).

===================  ================  ===================================================
class                built-in base     raised for
===================  ================  ===================================================
``BenchError``       ``ValueError``    a bad benchmark argument or ``--out`` state
``ModelTrustError``  ``ValueError``    a model folder that would need unpickling, untrusted
``BudgetExceeded``   ``RuntimeError``  an env step past the arena's evaluation budget
``MissingExtra``     ``ImportError``   a command needs an optional extra that is not installed
``IndicatorError``   ``ValueError``    a front or reference point an indicator cannot take
===================  ================  ===================================================
"""

from __future__ import annotations

__all__ = [
    "BaselinesError",
    "BenchError",
    "BudgetExceeded",
    "IndicatorError",
    "MissingExtra",
    "ModelTrustError",
    "option_name",
]


class BaselinesError(Exception):
    """Base of every error that ``baselines`` raises on purpose."""


class BenchError(BaselinesError, ValueError):
    """A bad benchmark argument or state: printed as one clear message, exit status 2."""


class ModelTrustError(BaselinesError, ValueError):
    """Loading this model folder would unpickle data from it (run code), and the user did not trust it."""


class BudgetExceeded(BaselinesError, RuntimeError):
    """Raised when an env step would take the ledger past its budget."""


class MissingExtra(BaselinesError, ImportError):
    """A command or agent needs an optional library that is not installed; the message names the
    extra of ``uavplan`` that installs it (:mod:`baselines.extras`)."""


class IndicatorError(BaselinesError, ValueError):
    """A front or reference point a quality indicator cannot take (non-finite, unbounded, empty)."""


def option_name(exc: Exception) -> str:
    """The command-line option spelling of the field a settings error names first (``"max_seconds:
    got ..."`` -> ``"max-seconds"``): the library's errors start with the field, the CLI's lines
    with ``argument --<option>``."""
    return str(exc).split(":")[0].replace("_", "-")
