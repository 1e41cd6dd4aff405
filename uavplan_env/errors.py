"""Every error ``uavplan_env`` raises on purpose, under one base: ``except UavplanEnvError``.

Each class also derives from the built-in type a caller would expect (``ValueError`` for a bad
value, ``TypeError`` for a bad type, ``RuntimeError`` for a call out of order), so code written
against the built-ins keeps working.

=====================  ====================  =================================================
class                  built-in base         raised for
=====================  ====================  =================================================
``ScenarioError``      ``ValueError``        a scenario field (TOML, dict, ``Scenario``) out of range
``EnvConfigError``     ``ValueError``        an env argument out of range
``UnknownArgumentError`` ``TypeError``       an env argument the env does not take
``NotResetError``      ``RuntimeError``      ``step`` before ``reset``
``ArgumentError``      ``ValueError``        any other bad argument value of a public function
``ArgumentTypeError``  ``TypeError``         any other argument of the wrong type
``MissingExtraError``  ``ImportError``       a feature whose optional dependency (an extra) is not installed
=====================  ====================  =================================================
"""

from __future__ import annotations

__all__ = [
    "ArgumentError",
    "ArgumentTypeError",
    "EnvConfigError",
    "MissingExtraError",
    "NotResetError",
    "ScenarioError",
    "UavplanEnvError",
    "UnknownArgumentError",
]


class UavplanEnvError(Exception):
    """Base of every error that ``uavplan_env`` raises on purpose."""


class ArgumentError(UavplanEnvError, ValueError):
    """A bad argument value; the message names the argument and what is allowed."""


class ArgumentTypeError(UavplanEnvError, TypeError):
    """An argument of the wrong type; the message names the argument and what is allowed."""


class ScenarioError(ArgumentError):
    """A scenario field out of range; the message names the field (TOML key) and what is allowed."""


class EnvConfigError(ArgumentError):
    """An env argument out of range; the message names the argument and what is allowed."""


class UnknownArgumentError(EnvConfigError, TypeError):
    """An env argument the env does not take (a ``TypeError``, as Python gives for a bad keyword)."""


class NotResetError(UavplanEnvError, RuntimeError):
    """``step`` (or a read of the episode state) before the first ``reset``."""


class MissingExtraError(UavplanEnvError, ImportError):
    """A feature whose optional dependency is not installed; the message names the extra to install."""
