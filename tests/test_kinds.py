"""Procedural kinds (issue 24): ``random_scenario(..., kind=...)`` for mountain (unchanged), city,
suburb and ridge; fleets up to 32; ``kind`` through the envs; the observation's terrain is the top
of the world (max(ground, buildings)); the renderers draw buildings; the city built-ins."""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np
import pytest

import uavplan_env as ue
from uavplan_env.envs.config import EnvConfig, EnvConfigError
from uavplan_env.world.procedural import CITY_GROUND, KINDS, RIDGE_NODES, RIDGE_RELIEF, jacksboro_grid


def test_mountain_is_the_default_and_unchanged() -> None:
    h = hashlib.sha256()
    for s in range(4):
        for d in ("easy", "medium", "hard"):
            sc = ue.random_scenario(s, d, 1 + s)
            assert sc == ue.random_scenario(s, d, 1 + s, kind="mountain")
            for a in (sc.starts, sc.goals, sc.peaks, sc.radars, sc.nofly):
                h.update(a.tobytes())
            h.update(sc.name.encode())
            h.update(sc.description.encode())
    # the digest of these worlds before kinds existed (the same seeds drew the same worlds)
    assert h.hexdigest() == "2207dca032ef1af0d99158b5850972e2709259f31c5e188eda7b2a9c838d1b2a"


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("difficulty", ["easy", "medium", "hard"])
def test_every_kind_draws_valid_reproducible_worlds(kind: str, difficulty: str) -> None:
    a = ue.random_scenario(5, difficulty, 3, kind=kind)
    assert a == ue.random_scenario(5, difficulty, 3, kind=kind)  # same seed, same world
    assert a != ue.random_scenario(6, difficulty, 3, kind=kind)
    assert a.name == (f"random-{difficulty}-5" if kind == "mountain" else f"random-{kind}-{difficulty}-5")
    assert tuple(a.box.ravel()) == (0.0, 100.0, 0.0, 100.0, 0.0, 100.0)
    n = len(a.buildings)
    if kind in ("city", "suburb"):
        assert n >= 15
        bb = a.buildings.bbox()
        assert bb[:, [0, 2]].min() >= 12.0 and bb[:, [1, 3]].max() <= 88.0
        assert (a.buildings.heights > 0).all()
    else:
        assert n == 0
    if kind == "city":
        assert a.height_grid == CITY_GROUND
        assert len(a.buildings) > 2 * ue.random_scenario(5, difficulty, 3, kind="suburb").buildings.heights.max() / 10
    if kind == "ridge":  # a window of the real model, heights mapped onto [0, relief]
        z = a.height_grid.z
        assert z.shape == (RIDGE_NODES, RIDGE_NODES)
        assert z.min() == 0.0 and z.max() == pytest.approx(RIDGE_RELIEF[difficulty])
        # the window is the real model's, up to the affine height map: find it by its corner
        full = jacksboro_grid()
        want = (z - z.min()) / np.ptp(z)
        found = False
        for j in range(full.shape[0] - RIDGE_NODES + 1):
            for i in range(full.shape[1] - RIDGE_NODES + 1):
                w0 = full[j : j + RIDGE_NODES, i : i + RIDGE_NODES]
                if abs((w0[0, 0] - w0.min()) / np.ptp(w0) - want[0, 0]) < 1e-9 and np.allclose(
                    (w0 - w0.min()) / np.ptp(w0), want, atol=1e-9
                ):
                    found = True
                    break
            if found:
                break
        assert found
        w = (z - z.min()) / np.ptp(z)
        assert 0.05 < w.mean() < 0.95 and np.std(np.diff(w, axis=0)) > 0  # real relief, not a plane


def test_big_fleets_and_bad_kind() -> None:
    for kind in KINDS:
        sc = ue.random_scenario(1, "easy", 32, kind=kind)
        assert sc.n_uav == 32
    with pytest.raises(ue.ScenarioError, match=r"random_scenario: kind: got 'town'; allowed: mountain \| city"):
        ue.random_scenario(0, "easy", kind="town")


def test_kind_flows_through_the_envs() -> None:
    env = gym.make("uavplan/UAVPath-v0", randomize=True, kind="city", difficulty="medium")
    env.reset(seed=3)
    assert env.unwrapped.scenario.name.startswith("random-city-medium") and len(env.unwrapped.scenario.buildings)
    env.close()
    from uavplan_env import multi_uav_v0

    fleet = multi_uav_v0.parallel_env(randomize=True, kind="ridge")
    fleet.reset(seed=1)
    assert fleet.scenario.name.startswith("random-ridge-easy")
    with pytest.raises(EnvConfigError, match="kind must be one of"):
        EnvConfig(kind="forest")


def test_observation_terrain_is_the_top_of_the_world() -> None:
    sc = ue.load_scenario("city-single")
    cost = ue.PathCost(sc)
    rings = sc.buildings.footprints
    tall = int(np.argmax(sc.building_roofs))
    import shapely

    c = shapely.Polygon(rings[tall][0]).representative_point()
    top = cost.surface_height(np.array([c.x, 1.0]), np.array([c.y, 1.0]))
    assert top[0] == sc.building_roofs[tall] and top[1] == cost.terrain_height(1.0, 1.0)
    env = gym.make("uavplan/UAVPath-v0", scenario=sc, terrain_grid=1)
    env.reset(seed=0)
    builder = env.unwrapped._obs_builder
    h = builder.terrain_heights(np.array([[c.x, c.y, 20.0]]))
    assert h[0, 0] == pytest.approx(sc.building_roofs[tall], abs=0.5)  # bilinear on the raster
    env.close()


def test_renderers_draw_buildings(tmp_path) -> None:
    from uavplan_env.render import render_rgb

    sc = ue.load_scenario("city-single")
    bare = sc.replace(buildings=None)
    for view in ("top", "3d"):
        a, b = render_rgb(sc, view=view), render_rgb(bare, view=view)
        assert a.shape == b.shape and (a != b).any(axis=-1).mean() > 0.05
    pytest.importorskip("plotly")
    from uavplan_env.render.html import figure

    names = [t.name for t in figure(sc).data]
    assert "buildings" in names and "buildings" not in [t.name for t in figure(bare).data]


@pytest.mark.parametrize("name", ["city-single", "city-fleet"])
def test_city_builtins(name: str) -> None:
    sc = ue.load_scenario(name)
    assert len(sc.buildings) > 40 and sc.z_range == (0.0, 50.0)
    # the towers reach the ceiling: downtown can only be crossed between buildings
    assert (sc.building_roofs >= 50.0).any()
    res = ue.PathCost(sc).score_polylines([np.stack([s, g]) for s, g in zip(sc.starts, sc.goals, strict=True)])
    assert "building" in res.reason[0]
