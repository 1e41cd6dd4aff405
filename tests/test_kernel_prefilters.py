"""The numba kernel's shortcuts change no bit of the cost (uavplan_env._kernels).

The shortcuts skip work whose result is known without doing it: the terrain bound table (a sample
provably more than ``min_clearance`` above the ground adds nothing to the terrain terms), the
baseline cap (under ``combine = "max"`` a peak sum at or above the cap is the height) and the
separation prefilter (a tick interval over which two UAVs stay apart on one axis by more than the
safe separation needs no closest-approach test). The kernel
run with them (``raw_numba``) and without them (``raw_numba(..., prefilter=False)``: every height
computed in full) must agree to the bit on every output, on every built-in scenario and on grid
terrains, for populations that cross, graze and clear the terrain.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.terms import TERRAIN

pytest.importorskip("numba")
from uavplan_env import _kernels as K  # noqa: E402

RIDGES = np.random.default_rng(5).uniform(0.0, 15.0, (40, 50))


def _scenario(name: str) -> Any:
    if name.startswith("grid-"):  # a user height grid under paper-three's peaks, max and sum
        base = ue.load_scenario("paper-three")
        grid = ue.HeightGrid(RIDGES, (-10.0, 110.0, 5.0, 95.0))
        return base.replace(height_grid=grid, terrain_combine=name.split("-")[1])
    return ue.load_scenario(name)


NAMES = [*ue.list_scenarios(), "grid-max", "grid-sum"]


def _population(sc: Any, cost: Any, rng: np.random.Generator) -> np.ndarray:
    """Waypoints (pop, n_uav, K, 3): uniform over the problem box, beyond the map, grazing the
    terrain (z = ground + min_clearance + N(0, 4)) and straight fleets."""
    prob = ue.PlanningProblem(sc, cost=cost, encoding="free")
    lo, hi = prob.lower, prob.upper
    uniform = prob.decode(lo + rng.random((60, prob.dim)) * (hi - lo))
    wide = prob.decode((lo + hi) / 2 + rng.uniform(-1.6, 1.6, (20, prob.dim)) * (hi - lo) / 2)
    graze = prob.decode(lo + rng.random((60, prob.dim)) * (hi - lo)).copy()
    ground = cost.terrain_height(graze[..., 0], graze[..., 1])
    graze[..., 2] = ground + sc.min_clearance + rng.normal(0.0, 4.0, ground.shape)
    straight = np.repeat(np.asarray(prob.straight_line())[None], 2, axis=0)
    return np.concatenate([uniform, wide, graze, straight])


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    if a.dtype.kind == "f":
        return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))
    return np.array_equal(a, b)


@pytest.mark.parametrize("name", NAMES)
def test_the_shortcuts_change_no_bit(name: str) -> None:
    sc = _scenario(name)
    cost = ue.PathCost(sc, backend="numba")
    C = cost.control_points(_population(sc, cost, np.random.default_rng(sum(map(ord, name)))))
    tables = K.kernel_tables(cost.compiled, K.BOUND_AFTER_SAMPLES)  # the bound table is built
    assert tables[2].shape == (K.BOUND_CELLS, K.BOUND_CELLS) and np.isfinite(tables[2]).all()
    fast, S_fast = K.raw_numba(cost.compiled, C)
    full, S_full = K.raw_numba(cost.compiled, C, prefilter=False)
    assert _same_bits(S_fast, S_full)
    for f in fields(fast):
        assert _same_bits(getattr(fast, f.name), getattr(full, f.name)), f.name
    # the population exercises both sides: the table proves some samples clear, not all, and
    # some paths violate the terrain check
    bounds, frame = tables[2:4]
    i = ((S_full[..., 0] - frame[0]) * frame[2]).astype(np.int64)
    j = ((S_full[..., 1] - frame[1]) * frame[3]).astype(np.int64)
    inside = (i >= 0) & (i < K.BOUND_CELLS) & (j >= 0) & (j < K.BOUND_CELLS)
    top = S_full[..., 2] - sc.min_clearance
    proven = inside & (top > bounds[j.clip(0, K.BOUND_CELLS - 1), i.clip(0, K.BOUND_CELLS - 1)])
    assert 0.05 < proven.mean() < 0.99
    assert fast.viol[..., TERRAIN].any()
    if sc.n_uav > 1:
        assert fast.pair_viol.any()
        # with PathCost's active mask (an inactive UAV scored nothing, in no pair) too
        active = np.random.default_rng(3).random(C.shape[:2]) < 0.7
        active[np.arange(C.shape[0]), np.arange(C.shape[0]) % sc.n_uav] = True
        fast, S_fast = K.raw_numba(cost.compiled, C, active)
        full, S_full = K.raw_numba(cost.compiled, C, active, prefilter=False)
        for f in fields(fast):
            assert _same_bits(getattr(fast, f.name), getattr(full, f.name)), f.name


@pytest.mark.parametrize("name", NAMES)
def test_the_bound_table_bounds_the_terrain(name: str) -> None:
    sc = _scenario(name)
    cost = ue.PathCost(sc, backend="numba")
    bounds, frame = K.kernel_tables(cost.compiled, K.BOUND_AFTER_SAMPLES)[2:4]
    cells = bounds.shape[0]
    rng = np.random.default_rng(1)
    box = cost.compiled.check_box
    # random points, and the corners and centres of every cell (where a bound is tightest)
    edges_x = box[0, 0] + (box[0, 1] - box[0, 0]) * np.arange(cells + 1) / cells
    edges_y = box[1, 0] + (box[1, 1] - box[1, 0]) * np.arange(cells + 1) / cells
    cx, cy = np.meshgrid(edges_x, edges_y)
    mx, my = np.meshgrid((edges_x[:-1] + edges_x[1:]) / 2, (edges_y[:-1] + edges_y[1:]) / 2)
    x = np.concatenate([rng.uniform(box[0, 0], box[0, 1], 20000), cx.ravel(), mx.ravel()])
    y = np.concatenate([rng.uniform(box[1, 0], box[1, 1], 20000), cy.ravel(), my.ravel()])
    i = np.minimum(((x - frame[0]) * frame[2]).astype(np.int64), cells - 1)
    j = np.minimum(((y - frame[1]) * frame[3]).astype(np.int64), cells - 1)
    h = cost.terrain_height(x, y)
    assert (bounds[j, i] > h).all()
    # and it is useful: on most cells it is within the map's height of the terrain
    assert np.median(bounds[j, i] - h) < 0.1 * float(np.ptp(sc.box[2]))


def test_the_bound_table_waits_for_enough_samples() -> None:
    cost = ue.PathCost("paper-single", backend="numba")
    cs = cost.compiled
    assert K.kernel_tables(cs, 1)[2].shape == (1, 1)  # proves nothing yet
    assert K.kernel_tables(cs, K.BOUND_AFTER_SAMPLES)[2].shape == (K.BOUND_CELLS, K.BOUND_CELLS)
    assert K.kernel_tables(cs)[2].shape == (K.BOUND_CELLS, K.BOUND_CELLS)  # kept
