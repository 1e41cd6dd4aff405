"""The planning problem as a box-constrained minimisation over a flat decision vector.

Two waypoint encodings (``PlanningProblem(sc, encoding=...)``):

* ``"free"`` (default): ``X[p]`` is the C-order flattening of the waypoints
  (n_uav, n_waypoints, 3), i.e. ``dim = n_uav * n_waypoints * 3`` with x, y, z innermost. Bounds:
  the map box.
* ``"corridor"``: waypoint k of UAV u sits at the fixed fraction ``g_k`` (the spline's Greville
  abscissa) of its start-goal axis, moved sideways by a lateral offset ``o_k`` (horizontal,
  perpendicular to the axis; positive to the left of the direction of flight) and flown at the
  altitude ``z_k``. ``X[p]`` holds ``(o_1, z_1, ..., o_n, z_n)`` per UAV, C-order:
  ``dim = n_uav * n_waypoints * 2``. Bounds: each offset's range is where its lateral line
  crosses the map (so every waypoint is inside the map by construction), ``z`` the map's z
  range. All-zero offsets at the straight line's altitudes fly exactly the straight path.
  It halves the dimension and cannot reorder waypoints along the route (no loops by
  construction); it cannot fly a route that doubles back along its own axis.

Which is the default was decided by measurement (docs/model.md, "Waypoint encodings").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from uavplan_env._arrays import float_array
from uavplan_env.cost import objectives as mo
from uavplan_env.cost.path_cost import CostResult, PathCost
from uavplan_env.errors import ArgumentError
from uavplan_env.scenario import Scenario, load_scenario
from uavplan_env.world import spline

__all__ = ["DEFAULT_ENCODING", "ENCODINGS", "PlanningProblem"]

ENCODINGS = ("free", "corridor")
DEFAULT_ENCODING = "corridor"


class PlanningProblem:
    """``PlanningProblem(sc, encoding="free")``: ``dim``, ``lower``/``upper`` (dim,),
    ``decode``/``encode``, ``objective(X) -> (pop,)`` (what the optimizers minimise:
    ``CostResult.total``), ``evaluate(X) -> CostResult``, ``straight_line() -> (n_uav,
    n_waypoints, 3)``. ``encoding``: "free" | "corridor" (module docstring).

    Multi-objective view (:mod:`uavplan_env.cost.objectives`): ``objectives(X) -> (pop, k)`` in
    the order ``objective_names`` (``objectives=`` a set name such as "default" or "paper", or a
    list of names), ``constraints(X) -> (pop, m)`` violation depths per ``constraint_names``
    (``G <= 0`` feasible, pymoo's convention), ``evaluate_objectives(X)`` both from one cost call,
    ``objective_weights`` (k,) with ``weighted_sum(F) == total`` on feasible paths,
    ``reference_point`` (k,) for the hypervolume; ``band``: the exposure band, world units (None: 10 % of the map's horizontal span)."""

    def __init__(
        self,
        scenario: Scenario | str,
        cost: PathCost | None = None,
        backend: str = "auto",
        encoding: str = DEFAULT_ENCODING,
        objectives: str | tuple[str, ...] | list[str] | None = None,
        band: float | None = None,
    ):
        if encoding not in ENCODINGS:
            raise ValueError(f"encoding: got {encoding!r}; allowed: " + " | ".join(repr(e) for e in ENCODINGS))
        self.scenario = load_scenario(scenario)
        self.cost = cost if cost is not None else PathCost(self.scenario, backend=backend)
        self.encoding = encoding
        sc = self.scenario
        self.n_uav = sc.n_uav
        self.n_waypoints = sc.n_waypoints
        self.shape = (sc.n_uav, sc.n_waypoints, 3)
        box = sc.box
        # (n_uav, n_waypoints, 3): the points at the Greville fractions of each start-goal axis,
        # computed once (decode reads them on every objective call)
        g = spline.greville(sc.n_waypoints + 2)[1:-1]
        self._stations = sc.starts[:, None, :] + g[None, :, None] * (sc.goals - sc.starts)[:, None, :]
        self._stations.setflags(write=False)
        if encoding == "free":
            self.var_shape = self.shape
            lo, hi = box[:, 0], box[:, 1]
        else:
            self.var_shape = (sc.n_uav, sc.n_waypoints, 2)
            axis = sc.goals - sc.starts
            side = np.stack([-axis[:, 1], axis[:, 0]], axis=1)  # left of the direction of flight
            norm = np.linalg.norm(side, axis=1, keepdims=True)
            # a vertical start-goal axis has no horizontal direction: offsets then move along x
            self._side = np.where(norm > 0, side / np.where(norm > 0, norm, 1.0), [[1.0, 0.0]])
            lo = np.empty(self.var_shape)
            hi = np.empty(self.var_shape)
            lo[..., 0], hi[..., 0] = self._offset_range(box)
            lo[..., 1], hi[..., 1] = box[2, 0], box[2, 1]
        self.objective_names = mo.resolve_objectives(objectives, sc.n_uav)
        self.constraint_names = mo.constraint_names(sc.n_uav)
        self.band = mo.resolve_band(band, sc)
        self.objective_weights = mo.objective_weights(sc.weights, self.objective_names)
        self.reference_point = mo.reference_point(self.cost, self.objective_names, self.band)
        self.dim = int(np.prod(self.var_shape))
        lo = np.broadcast_to(lo, self.var_shape).reshape(-1).copy()
        hi = np.broadcast_to(hi, self.var_shape).reshape(-1).copy()
        lo.setflags(write=False)
        hi.setflags(write=False)
        self.lower, self.upper = lo, hi

    def _offset_range(self, box: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n_uav, n_waypoints) lowest and highest lateral offsets that keep each station's
        waypoint inside the map's x-y rectangle (the station itself is inside: the map is convex)."""
        q = self._stations[..., :2]  # (U, K, 2)
        n = self._side[:, None, :]  # (U, 1, 2)
        safe = np.where(n != 0, n, 1.0)
        a = (box[:2, 0] - q) / safe
        b = (box[:2, 1] - q) / safe
        lo = np.where(n != 0, np.minimum(a, b), -np.inf).max(axis=-1)
        hi = np.where(n != 0, np.maximum(a, b), np.inf).min(axis=-1)
        return np.minimum(lo, 0.0), np.maximum(hi, 0.0)

    def decode(self, X: ArrayLike) -> np.ndarray:
        """(pop, dim) or (dim,) -> (pop, n_uav, n_waypoints, 3) waypoints."""
        X = float_array(X, "X", f"decision vectors (pop, {self.dim}) or ({self.dim},) of real numbers")
        if X.ndim == 1:
            X = X[None]
        if X.ndim != 2 or X.shape[1] != self.dim:
            raise ArgumentError(f"X: expected shape (pop, {self.dim}) or ({self.dim},), got {X.shape}")
        V = X.reshape((X.shape[0],) + self.var_shape)
        if self.encoding == "free":
            return V
        W = np.empty((X.shape[0],) + self.shape)
        W[..., :2] = self._stations[None, ..., :2] + V[..., 0:1] * self._side[None, :, None, :]
        W[..., 2] = V[..., 1]
        return W

    def encode(self, waypoints: ArrayLike) -> np.ndarray:
        """(pop, n_uav, n_waypoints, 3) or (n_uav, n_waypoints, 3) -> (pop, dim). For "corridor"
        this is the projection onto the encoding: the lateral offset and the altitude of each
        waypoint (its position along the axis is fixed by the encoding)."""
        W = float_array(waypoints, "waypoints", f"(pop, {self.shape[0]}, {self.shape[1]}, 3) real coordinates")
        if W.ndim == 3:
            W = W[None]
        if W.ndim != 4 or W.shape[1:] != self.shape:
            raise ArgumentError(f"waypoints: expected shape (pop, {self.shape[0]}, {self.shape[1]}, 3), got {W.shape}")
        if self.encoding == "free":
            return W.reshape(W.shape[0], self.dim).copy()
        V = np.empty((W.shape[0],) + self.var_shape)
        rel = W[..., :2] - self._stations[None, ..., :2]
        V[..., 0] = np.einsum("puwk,uk->puw", rel, self._side)
        V[..., 1] = W[..., 2]
        return V.reshape(W.shape[0], self.dim)

    def evaluate(self, X: ArrayLike, return_samples: bool = False) -> CostResult:
        """Full cost result of decision vectors ``X`` (pop, dim)."""
        return self.cost(self.decode(X), return_samples=return_samples)

    def objective(self, X: ArrayLike) -> np.ndarray:
        """(pop, dim) -> (pop,) float64 total cost (finite in the default penalty mode)."""
        return self.evaluate(X).total

    __call__ = objective

    def evaluate_objectives(self, X: ArrayLike) -> mo.Objectives:
        """Objectives ``F`` (pop, k) and constraints ``G`` (pop, m) of ``X`` (pop, dim), one cost call."""
        return mo.evaluate_objectives(self.cost, self.decode(X), self.objective_names, self.band)

    def objectives(self, X: ArrayLike) -> np.ndarray:
        """(pop, dim) -> (pop, k) objective vectors in ``objective_names`` order (all minimised)."""
        return self.evaluate_objectives(X).F

    def constraints(self, X: ArrayLike) -> np.ndarray:
        """(pop, dim) -> (pop, m) violation depths in ``constraint_names`` order; ``<= 0`` is feasible."""
        return self.evaluate_objectives(X).G

    def weighted_sum(self, F: ArrayLike) -> np.ndarray:
        """(pop, k) -> (pop,) the scalar cost's weighting of objective vectors: ``total`` of a feasible path."""
        return mo.weighted_sum(np.asarray(F, dtype=np.float64), self.objective_weights, self.objective_names)

    def straight_line(self) -> np.ndarray:
        """(n_uav, n_waypoints, 3): waypoints on each start-goal segment at the spline's Greville
        abscissae, so the smoothed path is exactly the straight segment at constant speed."""
        return self._stations.copy()
