"""Parity on every procedural kind and on the real built-ins (issue 24's Done-when): the numba kernel
against the numpy reference, and the cost's verdicts against ``World``'s, on random fleets of paths
that are feasible and infeasible in both terrain and buildings."""

from __future__ import annotations

import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.terms import BUILDING, CATEGORIES, CLIMB, NOFLY, OUT_OF_MAP, RADAR, TERRAIN
from uavplan_env.world import World
from uavplan_env.world.procedural import KINDS

pytest.importorskip("numba")

#: every kind (medium: buildings, threats and relief all present) and the metric built-ins
WORLDS = [*(f"kind:{k}" for k in KINDS), "jacksboro-single", "jacksboro-fleet"]


def _scenario(name: str) -> ue.Scenario:
    if name.startswith("kind:"):
        return ue.random_scenario(3, "medium", 2, kind=name[5:])
    return ue.load_scenario(name)


def _paths(sc: ue.Scenario, n_fleets: int, seed: int) -> np.ndarray:
    """(n_fleets, n_uav, n_waypoints, 3): the straight routes bent by noise of spreads from none to a
    third of the map; half of them lifted to heights drawn from the upper half of the map (over most
    ground and roofs), so every category is both violated and not."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    base = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None]  # (n_uav, n_waypoints, 3)
    span = np.ptp(sc.box, axis=1)
    spread = rng.choice([0.0, 0.003, 0.01, 0.03, 0.1, 0.3], n_fleets)[:, None, None, None]
    W = base + rng.normal(0.0, 1.0, (n_fleets, *base.shape)) * spread * span
    half = n_fleets // 2
    z0, z1 = sc.z_range
    W[half:, ..., 2] = rng.uniform(z0 + 0.5 * (z1 - z0), z1 - 0.02 * (z1 - z0), W[half:, ..., 2].shape)
    return np.clip(W, sc.box[:, 0] - 0.02 * span, sc.box[:, 1] + 0.02 * span)


@pytest.mark.parametrize("name", WORLDS)
def test_kernel_matches_the_numpy_reference(name: str) -> None:
    sc = _scenario(name)
    W = _paths(sc, 120, 1)
    a = ue.PathCost(sc, backend="numpy")(W)
    b = ue.PathCost(sc, backend="numba")(W)
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_array_equal(a.feasible, b.feasible)
    np.testing.assert_allclose(b.total, a.total, rtol=1e-9, atol=1e-9)
    for c in _present(sc):  # each obstacle category both hit and missed
        hit = np.array([CATEGORIES[c] in r.split("+") for r in a.per_uav_reason.ravel()])
        assert 0 < hit.sum() < hit.size, (CATEGORIES[c], hit.sum(), hit.size)


def _present(sc: ue.Scenario) -> list[int]:
    """The obstacle categories of ``sc``: terrain, and radar, no-fly and building where it has them."""
    have = {RADAR: len(sc.radars), NOFLY: len(sc.nofly), BUILDING: len(sc.buildings)}
    return [TERRAIN, *(c for c, n in have.items() if n)]


@pytest.mark.parametrize("name", WORLDS)
def test_cost_verdicts_agree_with_world(name: str) -> None:
    sc = _scenario(name)
    res = ue.PathCost(sc)(_paths(sc, -(-240 // sc.n_uav), 2), return_samples=True)
    w = World(sc)
    S = res.samples.transpose(1, 0, 2, 3).reshape(-1, sc.n_samples, 3)  # UAV-major
    pts = w.points_free(S.reshape(-1, 3)).flags.reshape(S.shape[0], sc.n_samples, -1).any(axis=1)
    seg = np.concatenate(
        [
            w.for_uav(u)
            .segments_free(Su[:, :-1].reshape(-1, 3), Su[:, 1:].reshape(-1, 3), resolution=None)
            .flags.reshape(Su.shape[0], sc.n_samples - 1, -1)
            .any(axis=1)
            for u, Su in enumerate(res.samples.transpose(1, 0, 2, 3))
        ]
    )
    reasons = res.per_uav_reason.T.reshape(-1)
    for c, flags in ((TERRAIN, pts), (OUT_OF_MAP, pts), (RADAR, seg), (NOFLY, seg), (BUILDING, seg), (CLIMB, seg)):
        in_cost = np.array([CATEGORIES[c] in r.split("+") for r in reasons])
        np.testing.assert_array_equal(flags[:, c], in_cost, err_msg=f"{name}: {CATEGORIES[c]}")
    for c in _present(sc):  # each obstacle category both hit and missed
        flags = pts if c == TERRAIN else seg
        assert 0 < flags[:, c].sum() < len(flags), (CATEGORIES[c], flags[:, c].sum(), len(flags))
