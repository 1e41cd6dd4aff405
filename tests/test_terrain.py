"""Terrain: baseline values at known points, peaks, combination, broadcasting, user grids."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import RegularGridInterpolator

import uavplan_env as ue
from uavplan_env.scenario.terrain import baseline_height, bilinear, peaks_height

ONES = (1.0,) * 7


def test_baseline_at_known_points():
    # Z1 = sin(y + a) + b sin x + c cos(d r) + e cos y + f sin(g r), r = sqrt(x^2 + y^2)
    assert baseline_height(0.0, 0.0, ONES) == pytest.approx(math.sin(1) + 1 + 1)
    assert baseline_height(math.pi / 2, 0.0, ONES) == pytest.approx(
        math.sin(1) + 1 + math.cos(math.pi / 2) + 1 + math.sin(math.pi / 2)
    )
    # the square root (the paper's form): at (3, 4), r = 5
    want = math.sin(4 + 2) + 3 * math.sin(3) + 4 * math.cos(5 * 5) + 6 * math.cos(4) + 7 * math.sin(8 * 5)
    assert baseline_height(3.0, 4.0, (2, 3, 4, 5, 6, 7, 8)) == pytest.approx(want)


def test_peak_values_and_combination():
    peaks = np.array([[20.0, 30.0, 50.0, 5.0, 10.0]])
    assert peaks_height(20.0, 30.0, peaks) == pytest.approx(50.0)
    assert peaks_height(25.0, 40.0, peaks) == pytest.approx(50.0 * math.exp(-2.0))
    tmax = ue.Terrain(ONES, peaks, "max")
    tsum = ue.Terrain(ONES, peaks, "sum")
    b = baseline_height(20.0, 30.0, ONES)
    assert tmax(20.0, 30.0) == pytest.approx(50.0)
    assert tsum(20.0, 30.0) == pytest.approx(50.0 + b)
    # far from the peak the baseline shows through under "max"
    assert tmax(90.0, 90.0) == pytest.approx(max(baseline_height(90.0, 90.0, ONES), peaks_height(90.0, 90.0, peaks)))


def test_paper_single_terrain_at_peak_centres():
    sc = ue.load_scenario("paper-single")
    t = ue.Terrain.from_scenario(sc)
    z = t(sc.peaks[:, 0], sc.peaks[:, 1])
    # each peak centre is at least its own height (neighbours only add under "max" of the sum)
    assert np.all(z >= sc.peaks[:, 2] - 1e-12)
    assert z[3] == pytest.approx(95.0, abs=0.5)


def test_broadcasting_any_shape():
    t = ue.Terrain.from_scenario(ue.load_scenario("paper-single"))
    x = np.linspace(0, 100, 3)[:, None]
    y = np.linspace(0, 100, 4)[None, :]
    z = t.height(x, y)
    assert z.shape == (3, 4)
    assert z[1, 2] == pytest.approx(float(t.height(x[1, 0], y[0, 2])))
    assert np.shape(t.height(1.0, 2.0)) == ()
    assert t.height(np.zeros((2, 3, 5)), 1.0).shape == (2, 3, 5)


def test_cost_model_exposes_terrain_height():
    sc = ue.load_scenario("paper-single")
    cost = ue.PathCost(sc)
    xy = np.random.default_rng(0).uniform(0, 100, (2, 50))
    np.testing.assert_allclose(cost.terrain_height(*xy), ue.Terrain.from_scenario(sc)(*xy))


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 9), st.integers(2, 9), st.integers(0, 2**31 - 1))
def test_bilinear_matches_scipy(nx, ny, seed):
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(ny, nx))
    ext = (-3.0, 7.0, 1.0, 4.0)
    grid = ue.HeightGrid(z, ext)
    xs = np.linspace(ext[0], ext[1], nx)
    ys = np.linspace(ext[2], ext[3], ny)
    ref = RegularGridInterpolator((ys, xs), z, method="linear")
    px = rng.uniform(ext[0], ext[1], 200)
    py = rng.uniform(ext[2], ext[3], 200)
    np.testing.assert_allclose(bilinear(px, py, grid), ref(np.stack([py, px], -1)), rtol=1e-12, atol=1e-12)
    # nodes are reproduced exactly, and outside the extent the edge value is used
    np.testing.assert_allclose(bilinear(xs[None, :], ys[:, None], grid), z, atol=1e-12)
    assert bilinear(ext[0] - 5.0, ext[2] - 5.0, grid) == pytest.approx(z[0, 0])
    assert bilinear(ext[1] + 5.0, ext[3] + 5.0, grid) == pytest.approx(z[-1, -1])


def test_height_grid_from_npy_and_in_cost(tmp_path):
    z = np.zeros((3, 3))
    z[1, 1] = 40.0  # a pyramid in the middle of [0, 100]^2
    f = tmp_path / "h.npy"
    np.save(f, z)
    grid = ue.HeightGrid(str(f), (0.0, 100.0, 0.0, 100.0))
    assert grid.source == str(f)
    sc = ue.load_scenario("paper-single").replace(height_grid=grid, peaks=[], radars=[], nofly=[])
    t = ue.Terrain.from_scenario(sc)
    assert t(50.0, 50.0) == pytest.approx(40.0)
    assert t(25.0, 50.0) == pytest.approx(20.0)
    assert t(25.0, 25.0) == pytest.approx(10.0)
    # the fast kernel and the numpy reference see the same grid: a flight at z = 30 over the
    # middle hits the pyramid (40 + clearance), one at z = 50 clears it
    for backend in ("numpy", "numba"):
        cost = ue.PathCost(sc.replace(starts=[[0, 50, 30]], goals=[[100, 50, 30]]), backend=backend)
        straight = ue.PlanningProblem(cost.scenario, cost=cost).straight_line()
        assert cost(straight).reason[0] == "terrain"
        cost = ue.PathCost(sc.replace(starts=[[0, 50, 50]], goals=[[100, 50, 50]]), backend=backend)
        assert cost(straight + [0, 0, 20]).feasible[0]


def test_bad_grid_rejected(tmp_path):
    with pytest.raises(ue.ScenarioError, match=r"height_grid.*2-D"):
        ue.HeightGrid(np.zeros(5), (0, 1, 0, 1))
    with pytest.raises(ue.ScenarioError, match=r"grid_extent"):
        ue.HeightGrid(np.zeros((2, 2)), (0, 1, 0))
    with pytest.raises(ue.ScenarioError, match=r"cannot read"):
        ue.HeightGrid(str(tmp_path / "missing.npy"), (0, 1, 0, 1))
