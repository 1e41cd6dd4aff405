"""The contract between the cost model and its backends: :class:`RawTerms`.

A backend (the numpy reference :func:`uavplan_env.cost.raw_numpy`, the numba kernel
:func:`uavplan_env._kernels.raw_numba`) turns control points into these raw per-UAV quantities;
:meth:`uavplan_env.cost.PathCost.assemble` turns them into terms, penalties and verdicts, the same
way whichever backend computed them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from uavplan_env.terms import PATH_CATEGORIES

__all__ = ["RawTerms"]


@dataclass
class RawTerms:
    """Raw per-UAV quantities of a population, all (pop, n_uav) float unless noted."""

    length: np.ndarray  # path length of the samples, world units
    height: np.ndarray  # variance of z over the samples (J_height before its L / L0 factor)
    curve: np.ndarray  # sum of (1 - cos theta_k) over the turns (J_curve before penalties)
    viol: np.ndarray  # (pop, n_uav, len(PATH_CATEGORIES)) bool, columns in PATH_CATEGORIES order
    depth: np.ndarray  # (pop, n_uav, len(PATH_CATEGORIES)) violation depths
    pair_viol: np.ndarray  # (pop, n_uav, n_uav) bool, upper triangle used
    pair_depth: np.ndarray  # (pop, n_uav, n_uav) separation depths, upper triangle used
    max_climb: np.ndarray  # steepest flight-path angle, rad
    max_turn: np.ndarray  # largest turning angle, rad

    @staticmethod
    def empty(P: int, U: int) -> RawTerms:
        """Zeroed arrays for ``P`` fleets of ``U`` UAVs (what a kernel writes into)."""
        nc = len(PATH_CATEGORIES)
        return RawTerms(
            np.zeros((P, U)),
            np.zeros((P, U)),
            np.zeros((P, U)),
            np.zeros((P, U, nc), bool),
            np.zeros((P, U, nc)),
            np.zeros((P, U, U), bool),
            np.zeros((P, U, U)),
            np.zeros((P, U)),
            np.zeros((P, U)),
        )

    @staticmethod
    def concat(parts: list[RawTerms]) -> RawTerms:
        """The parts' fleets one after the other (chunks of one population)."""
        return RawTerms(**{f.name: np.concatenate([getattr(r, f.name) for r in parts]) for f in fields(RawTerms)})
