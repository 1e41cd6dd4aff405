"""The path cost ``f = w1*J_path + w2*J_height + w3*J_curve + J_o + J_m`` and the planning problem.

* :mod:`.path_cost` -- ``PathCost``: one batched call scores fleets ``(pop, n_uav, n_waypoints, 3)``.
* :mod:`.raw` -- ``RawTerms``, the contract between the cost and its backends.
* :mod:`.problem` -- ``PlanningProblem``: the cost over a flat, box-bounded decision vector.
* :mod:`.calibration` -- the reference detour paths the penalty constants are checked against.

Built on :mod:`uavplan_env.scenario` and :mod:`uavplan_env.world`; knows nothing of envs.
"""

from __future__ import annotations

from uavplan_env.cost.path_cost import (
    CATEGORIES,
    CHUNK_PATHS,
    TERMS,
    CostResult,
    PathCost,
    RawTerms,
    arc_length_samples,
    clock_positions,
    numba_available,
    raw_from_samples,
    raw_numpy,
    sample_terms,
    segment_terms,
    separation_terms,
    turn_terms,
)
from uavplan_env.cost.problem import DEFAULT_ENCODING, ENCODINGS, PlanningProblem

__all__ = [
    "CATEGORIES",
    "CHUNK_PATHS",
    "CostResult",
    "DEFAULT_ENCODING",
    "ENCODINGS",
    "PathCost",
    "PlanningProblem",
    "RawTerms",
    "TERMS",
    "arc_length_samples",
    "clock_positions",
    "numba_available",
    "raw_from_samples",
    "raw_numpy",
    "sample_terms",
    "segment_terms",
    "separation_terms",
    "turn_terms",
]
