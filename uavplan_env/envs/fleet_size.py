"""Fleet size drawn per reset: which of the scenario's M UAVs fly an episode (the ``fleet_size`` option).

``fleet_size`` (a field of :class:`uavplan_env.envs.config.EnvConfig`) is None (the scenario's
whole fleet, every episode), an int ``n`` or a pair ``(lo, hi)`` with ``1 <= lo <= hi <= M``
(``M`` = the scenario's UAV count, the maximum). At each reset a fleet env draws, with its seeded
generator, the size ``n`` uniformly from ``{lo, ..., hi}`` and then which ``n`` of the M UAVs fly,
a uniformly random subset kept in scenario order. The result is a bool mask ``(M,)`` per copy
(``True``: the UAV flies; the others are padding).

The draw of one copy is ONE call ``u = rng.random(M + 1)``: ``n = lo + floor(u[0] (hi - lo + 1))``
and the UAVs flying are the ``n`` with the smallest ``u[1:]`` (i.i.d. uniform keys, so every
``n``-subset is equally likely). When ``lo == M`` nothing is random and nothing is drawn, so
``fleet_size=M`` consumes no randomness (the generator stream is that of ``fleet_size=None``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from uavplan_env.errors import EnvConfigError

__all__ = ["FleetSize", "check_fleet_size", "draw_masks"]

_ALLOWED = "None, an int n >= 1 or a pair (lo, hi) of ints with 1 <= lo <= hi (at most the scenario's UAV count)"


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def check_fleet_size(value: Any) -> tuple[int, int] | None:
    """The config-level check of ``fleet_size``: None, or the range ``(lo, hi)`` it stands for.

    ``n`` becomes ``(n, n)``; a list or tuple ``(lo, hi)`` becomes a tuple of Python ints. The bound
    ``hi <= M`` needs the scenario and is checked by :class:`FleetSize`. Raises
    :class:`EnvConfigError` naming ``fleet_size`` and what is allowed.
    """
    if value is None:
        return None
    if _is_int(value):
        lo = hi = int(value)
    elif isinstance(value, (tuple, list)) and len(value) == 2 and all(_is_int(v) for v in value):
        lo, hi = int(value[0]), int(value[1])
    else:
        raise EnvConfigError(f"fleet_size must be {_ALLOWED}, got {value!r}")
    if not 1 <= lo <= hi:
        raise EnvConfigError(f"fleet_size must be {_ALLOWED}, got {value!r}")
    return lo, hi


class FleetSize:
    """The fleet-size range of an env whose scenario has ``n_uav`` UAVs.

    Args:
        fleet_size: the checked config value (:func:`check_fleet_size`): None or ``(lo, hi)``.
        n_uav: ``M``, the scenario's UAV count; ``hi <= M`` is checked here.
    """

    def __init__(self, fleet_size: tuple[int, int] | None, n_uav: int) -> None:
        self.n_uav = m = int(n_uav)
        self.enabled = fleet_size is not None
        self.lo, self.hi = (m, m) if fleet_size is None else fleet_size
        if self.hi > m:
            raise EnvConfigError(f"fleet_size must be {_ALLOWED}; the scenario has {m} UAVs, got {fleet_size!r}")

    def draw(self, rngs: Sequence[np.random.Generator]) -> np.ndarray:
        """Masks ``(len(rngs), M)`` bool, row ``i`` drawn from ``rngs[i]`` (see the module docstring)."""
        return draw_masks(rngs, self.lo, self.hi, self.n_uav)


def draw_masks(rngs: Sequence[np.random.Generator], lo: int, hi: int, m: int) -> np.ndarray:
    """``(b, M)`` bool masks, one per generator: ``n ~ U{lo..hi}`` UAVs of ``m``, a uniform subset.

    One ``random(m + 1)`` call per generator (nothing drawn when ``lo == m``); the arithmetic is
    batched over the copies.
    """
    b = len(rngs)
    if lo == m or b == 0:
        return np.ones((b, m), dtype=np.bool_)
    u = np.stack([rng.random(m + 1) for rng in rngs])  # (b, m + 1), one generator call per copy
    sizes = lo + np.minimum((u[:, 0] * (hi - lo + 1)).astype(np.int64), hi - lo)  # (b,) in [lo, hi]
    ranks = np.argsort(np.argsort(u[:, 1:], axis=1, kind="stable"), axis=1, kind="stable")  # (b, m)
    return ranks < sizes[:, None]
