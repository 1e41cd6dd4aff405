"""The path cost ``f = w1*J_path + w2*J_height + w3*J_curve + J_o + J_m`` and the planning problem.

* :mod:`.path_cost` -- ``PathCost``: one batched call scores fleets ``(pop, n_uav, n_waypoints, 3)``.
* :mod:`.raw` -- ``RawTerms``, the contract between the cost and its backends.
* :mod:`.problem` -- ``PlanningProblem``: the cost over a flat, box-bounded decision vector.
* :mod:`.objectives` -- objective vectors and constraint depths (the multi-objective view).
* :mod:`.calibration` -- the reference detour paths the penalty constants are checked against.

Built on :mod:`uavplan_env.scenario` and :mod:`uavplan_env.world`; knows nothing of envs.
"""

from __future__ import annotations

from uavplan_env.cost import objectives, path_cost, problem
from uavplan_env.cost.objectives import *  # noqa: F403  (the public names: objectives.__all__)
from uavplan_env.cost.path_cost import *  # noqa: F403  (the public names: path_cost.__all__)
from uavplan_env.cost.problem import *  # noqa: F403  (the public names: problem.__all__)

__all__ = sorted({*path_cost.__all__, *problem.__all__, *objectives.__all__})
