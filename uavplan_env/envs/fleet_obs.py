"""The fleet observation core in one compiled pass over every UAV of every copy.

:meth:`uavplan_env.envs.fleet_core.FleetWorld.observe` needs, every step, the
:class:`~uavplan_env.envs.observation.ObservationBuilder` layout (position, goal offset,
fraction placed, clearance, the G x G local terrain, the T nearest threats, the offsets to the
M - 1 teammates) of ``b * M`` UAVs. The numpy builder spends about 2 us per UAV on it in a dozen
array passes and temporaries (``(R, G*G, 4)`` terrain corners, an argsort of the threats per UAV),
10 % of a fleet step at 1,024 copies (``scripts/profile_fleet_step.py``). :func:`fleet_core` is
the same arithmetic, operation for operation, as one numba loop per UAV writing into the output:
the same bilinear weights and corner order, the threats picked by the stable order of their
clearance, the same clipping, then float32. Its output equals ``ObservationBuilder.build`` bit for
bit (``tests/test_fleet_obs.py``), so the fleet envs' observations do not change; without numba
(``UAVPLAN_NO_NUMBA``, or numba not installed) the builder itself is called.

Compiled on first use with ``cache=True``, like the cost kernels: once per machine (6 s with
numba's import on the project's 2-core machine at load 13, 20 December 2026), then a cache load.
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan_env._backend import numba_available

if TYPE_CHECKING:
    from uavplan_env.envs.observation import ObservationBuilder

__all__ = ["fleet_core"]


def _kernel() -> Any:
    """The compiled loop (numba imported on first use, never at import)."""
    from uavplan_env.envs._fleet_obs_kernel import fleet_core_kernel

    return fleet_core_kernel


def fleet_core(
    builder: ObservationBuilder, pos: np.ndarray, goals: np.ndarray, frac: np.ndarray, others: np.ndarray
) -> np.ndarray:
    """``builder.build`` of every UAV of ``b`` fleets, ``(b, M, D)`` float32.

    Args:
        builder: the scenario's observation builder (``M`` = ``builder.M`` UAVs per fleet).
        pos: ``(b, M, 3)`` positions, world units, inside the map box.
        goals: ``(M, 3)`` the UAVs' goals.
        frac: ``(b,)`` fraction of waypoints placed, in [0, 1].
        others: ``(M, M - 1)`` int64, the teammates of each UAV in agent order.

    The same values as ``builder.build(pos.reshape(-1, 3), tile(goals), repeat(frac, M),
    pos[:, others].reshape(-1, M - 1, 3)).reshape(b, M, -1)`` (the batched path of the builder,
    which is the one a fleet of M >= 2 UAVs always takes).
    """
    b, m = pos.shape[0], pos.shape[1]
    if not numba_available() or m < 2:
        flat = np.ascontiguousarray(pos, dtype=np.float64).reshape(b * m, 3)
        return builder.build(
            flat,
            np.tile(goals, (b, 1)),
            np.repeat(np.asarray(frac, dtype=np.float64), m),
            pos[:, others].reshape(b * m, m - 1, 3) if m > 1 else None,
        ).reshape(b, m, -1)
    out = np.empty((b, m, builder.size), dtype=np.float32)
    _kernel()(
        np.ascontiguousarray(pos, dtype=np.float64),
        np.ascontiguousarray(goals, dtype=np.float64),
        np.ascontiguousarray(frac, dtype=np.float64).reshape(b),
        np.ascontiguousarray(others, dtype=np.int64),
        *_constants(builder),
        out,
    )
    return out


#: each builder's arguments of the kernel, made once (its threat columns are strided views, which
#: the kernel takes as contiguous copies: not a copy per step); weak keys, so a builder's entry
#: goes with it (``randomize=True`` envs make a builder per episode)
_CONSTANTS: weakref.WeakKeyDictionary[ObservationBuilder, tuple[Any, ...]] = weakref.WeakKeyDictionary()


def _constants(builder: ObservationBuilder) -> tuple[Any, ...]:
    """The kernel's arguments that depend on ``builder`` alone, in its order (cached)."""
    c = _CONSTANTS.get(builder)
    if c is None:
        c = _CONSTANTS[builder] = (
            builder.pos_scale,
            builder.pos_offset,
            builder.inv_span,
            builder.lo,
            float(builder.cell),
            float(builder.pad),
            np.ascontiguousarray(builder.max_ij, dtype=np.int64),
            int(builder.nx),
            builder.raster,
            np.ascontiguousarray(builder.corner_offsets, dtype=np.int64),
            int(builder.centre),
            np.ascontiguousarray(builder.threat_xy),
            np.ascontiguousarray(builder.threat_r),
            np.ascontiguousarray(builder.threat_rows),
            builder.threat_scale,
            int(builder.T),
            builder.low.astype(np.float64),
            builder.high.astype(np.float64),
        )
    return c
