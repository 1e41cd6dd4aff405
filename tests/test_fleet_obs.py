"""The compiled fleet observation core against the numpy ObservationBuilder, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.envs.fleet_obs import fleet_core
from uavplan_env.envs.observation import ObservationBuilder

pytest.importorskip("numba")


def _builder_reference(builder: ObservationBuilder, pos: np.ndarray, goals: np.ndarray, frac: np.ndarray, others):
    b, m = pos.shape[:2]
    return builder.build(
        pos.reshape(b * m, 3), np.tile(goals, (b, 1)), np.repeat(frac, m), pos[:, others].reshape(b * m, m - 1, 3)
    ).reshape(b, m, -1)


def _positions(sc, b: int, rng: np.random.Generator) -> np.ndarray:
    box = np.asarray(sc.box, dtype=np.float64)
    pos = box[:, 0] + rng.random((b, sc.n_uav, 3)) * (box[:, 1] - box[:, 0])
    pos[0] = box[:, 0]  # the corners and edges of the map: clamped grid points, the last raster cell
    pos[1] = box[:, 1]
    return pos


@pytest.mark.parametrize(
    ("scenario", "grid", "spacing", "threats"),
    [
        ("paper-three", 5, 0.06, 3),  # the default layout
        ("paper-three", 1, 0.06, 0),  # no local grid beyond the centre, no threats
        ("paper-three", 7, 0.2, 10),  # more threat slots than threats: empty slots read zeros
        ("city-fleet", 3, 0.03, 2),  # buildings in the raster
    ],
)
def test_fleet_core_equals_the_numpy_builder_bit_for_bit(scenario, grid, spacing, threats, monkeypatch):
    monkeypatch.delenv("UAVPLAN_NO_NUMBA", raising=False)
    sc = ue.load_scenario(scenario)
    cost = ue.PathCost(sc)
    builder = ObservationBuilder(sc, cost, grid, spacing, threats, sc.n_uav)
    m = sc.n_uav
    others = np.array([[j for j in range(m) if j != i] for i in range(m)], dtype=np.int64)
    goals = np.asarray(sc.goals, dtype=np.float64)
    rng = np.random.default_rng(7)
    pos = _positions(sc, 257, rng)
    frac = rng.integers(0, sc.n_waypoints + 1, 257) / sc.n_waypoints
    got = fleet_core(builder, pos, goals, frac, others)
    want = _builder_reference(builder, pos, goals, frac, others)
    assert got.dtype == np.float32 and got.shape == want.shape
    np.testing.assert_array_equal(got, want)


def test_fleet_core_without_numba_is_the_builder(monkeypatch):
    sc = ue.load_scenario("paper-three")
    builder = ObservationBuilder(sc, ue.PathCost(sc), 5, 0.06, 3, sc.n_uav)
    m = sc.n_uav
    others = np.array([[j for j in range(m) if j != i] for i in range(m)], dtype=np.int64)
    pos = _positions(sc, 5, np.random.default_rng(1))
    frac = np.full(5, 0.3)
    monkeypatch.setenv("UAVPLAN_NO_NUMBA", "1")
    slow = fleet_core(builder, pos, np.asarray(sc.goals, dtype=np.float64), frac, others)
    monkeypatch.delenv("UAVPLAN_NO_NUMBA")
    fast = fleet_core(builder, pos, np.asarray(sc.goals, dtype=np.float64), frac, others)
    np.testing.assert_array_equal(slow, fast)
