"""Buildings (issue 24): the TOML/GeoJSON fields and their errors, the exact prism tests of World and
of both cost backends against shapely, hand-computed depths, and the kernel's building grid changing
no bit."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import uavplan_env as ue
from uavplan_env import cost
from uavplan_env.scenario import fields as F
from uavplan_env.terms import BUILDING, CATEGORIES
from uavplan_env.world import World, building_hits

FLAT = ue.HeightGrid(np.zeros((2, 2)), (0.0, 100.0, 0.0, 100.0))
BOX = [[40.0, 40.0], [50.0, 40.0], [50.0, 60.0], [40.0, 60.0]]


def _flat(buildings: Any, **kw: Any) -> ue.Scenario:
    base: dict[str, Any] = dict(
        starts=[[5.0, 50.0, 10.0]],
        goals=[[95.0, 50.0, 10.0]],
        height_grid=FLAT,
        min_clearance=1.0,
        n_waypoints=4,
        n_samples=51,
    )
    base.update(kw)
    return ue.Scenario(buildings=buildings, **base)


def _random_city(seed: int, n: int = 40) -> ue.Scenario:
    """Rotated, non-convex (a notch) footprints over paper-single's ground, one with a courtyard."""
    rng = np.random.default_rng(seed)
    tables = []
    for _ in range(n):
        c = rng.uniform(15, 85, 2)
        w, h = rng.uniform(1.5, 5, 2)
        a = rng.uniform(0, np.pi)
        R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        fp = np.array([[-w, -h], [w, -h], [w, h], [0, 0.3 * h], [-w, h]]) @ R.T + c
        tables.append({"footprint": fp.tolist(), "height": float(rng.uniform(10, 60))})
    tables.append(
        {"footprint": [[8, 60], [30, 60], [30, 80], [8, 80]], "height": 40.0, "holes": [[[14, 65], [25, 65], [25, 75]]]}
    )
    return ue.load_scenario("paper-single").replace(buildings=tables)


# ---------------------------------------------------------------------- the fields
def test_toml_round_trip_and_geojson(tmp_path: Path) -> None:
    sc = _random_city(1)
    p = ue.save_scenario(sc, tmp_path / "city.toml")
    assert "[[threats.building]]" in p.read_text()
    back = ue.load_scenario(p)
    assert back == sc and len(back.buildings) == 41
    np.testing.assert_array_equal(back.building_roofs, sc.building_roofs)
    # the same buildings from a GeoJSON file (one as a MultiPolygon of two), plus one inline
    feats = [
        {
            "type": "Feature",
            "properties": {"height": float(h)},
            "geometry": {"type": "Polygon", "coordinates": [np.vstack([r, r[:1]]).tolist() for r in rings]},
        }
        for rings, h in zip(sc.buildings.footprints, sc.buildings.heights, strict=True)
    ]
    (tmp_path / "city.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    doc = sc.to_dict()
    doc["threats"]["buildings"] = "city.geojson"
    doc["threats"]["building"] = [{"footprint": [[90, 90], [95, 90], [95, 95]], "height": 5.0}]
    import tomli_w

    (tmp_path / "geo.toml").write_text(tomli_w.dumps(doc))
    geo = ue.load_scenario(tmp_path / "geo.toml")
    assert len(geo.buildings) == 42
    for a, b in zip(geo.buildings.footprints[:41], sc.buildings.footprints, strict=True):
        assert all(np.array_equal(r, s) for r, s in zip(a, b, strict=True))
    # saved inline: the copy needs no side file
    again = ue.load_scenario(ue.save_scenario(geo, tmp_path / "out" / "geo.toml"))
    assert again == geo


def test_roof_is_height_above_the_lowest_corner() -> None:
    sc = ue.load_scenario("paper-single").replace(
        buildings=[{"footprint": [[15, 15], [25, 15], [20, 25]], "height": 7.0}]
    )
    g = ue.PathCost(sc).terrain_height(np.array([15.0, 25.0, 20.0]), np.array([15.0, 15.0, 25.0]))
    assert sc.building_roofs[0] == pytest.approx(7.0 + g.min(), rel=1e-15)


@pytest.mark.parametrize(
    "table, match",
    [
        ({"footprint": [[0, 0], [1, 1]], "height": 3}, r"buildings\[0\]\.footprint \(TOML threats\.building\[0\]"),
        ({"footprint": [[0, 0], [1, 1], [1, 0], [0, 1]], "height": 3}, "Self-intersection"),
        ({"footprint": [[0, 0], [1, 0], [2, 0]], "height": 3}, "footprint.*allowed: a simple polygon"),
        ({"footprint": [[0, 0], [1, 0], [1, 1]], "height": -3}, r"buildings\[0\]\.height.*allowed: \(0\.0"),
        ({"footprint": [[0, 0], [1, 0], [1, 1]], "height": 0}, r"buildings\[0\]\.height"),
        ({"footprint": [[0, 0], [1, 0], [1, "a"]], "height": 1}, r"footprint\[2\]"),
        ({"footprint": [[0, 0], [1, 0], [1, 1]]}, "missing 'height'"),
        ({"footprint": [[0, 0], [1, 0], [1, 1]], "height": 1, "roof": 2}, "unknown key"),
        ({"footprint": [[0, 0], [9, 0], [9, 9]], "height": 1, "holes": [[[20, 20], [21, 20], [21, 21]]]}, "Hole"),
    ],
)
def test_bad_buildings_are_one_error(table: dict, match: str) -> None:
    with pytest.raises(ue.ScenarioError, match=match):
        _flat([table])


def test_limits_and_inside_endpoints(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    tri = {"footprint": [[0, 0], [1, 0], [1, 1]], "height": 1.0}
    monkeypatch.setitem(F.LIMITS, "buildings", 3)
    with pytest.raises(ue.ScenarioError, match=r"buildings \(TOML threats.building\): 4 buildings; allowed: at most 3"):
        _flat([tri] * 4)
    many = {"footprint": [[np.cos(a), np.sin(a)] for a in np.linspace(0, 6, 1100)], "height": 1.0}
    with pytest.raises(ue.ScenarioError, match="1100 vertices"):
        _flat([many])
    with pytest.raises(ue.ScenarioError, match=r"starts\[0\].*inside building 0"):
        _flat([{"footprint": [[0, 40], [10, 40], [10, 60], [0, 60]], "height": 10.0}])
    with pytest.raises(ue.ScenarioError, match=r"goals\[0\].*inside building 1"):
        _flat([tri, {"footprint": [[90, 40], [99, 40], [99, 60]], "height": 10.0}])
    assert _flat([{"footprint": [[0, 40], [10, 40], [10, 60], [0, 60]], "height": 9.0}])  # start above the roof
    # GeoJSON: not JSON, not a FeatureCollection, a bad geometry, no height, too large
    bad = {
        "x.geojson": "{not json",
        "y.geojson": json.dumps({"type": "Feature"}),
        "z.geojson": json.dumps({"type": "FeatureCollection", "features": [{"geometry": {"type": "Point"}}]}),
        "h.geojson": json.dumps(
            {
                "type": "FeatureCollection",
                "features": [{"properties": {}, "geometry": {"type": "Polygon", "coordinates": [BOX]}}],
            }
        ),
    }
    msgs = [
        "not readable JSON",
        "not a GeoJSON FeatureCollection",
        "geometry 'Point'",
        r"feature\[0\]\.properties\.height: missing",
    ]
    for (name, text), msg in zip(bad.items(), msgs, strict=True):
        (tmp_path / name).write_text(text)
        doc = {"map": {"x": [0, 100], "y": [0, 100], "z": [0, 100]}, "threats": {"buildings": name}}
        doc["uav"] = [{"start": [5, 5, 10], "goal": [95, 95, 10]}]
        with pytest.raises(ue.ScenarioError, match=f"threats.buildings.*{msg}"):
            ue.scenario.spec.scenario_from_dict(doc, base_dir=tmp_path)
    monkeypatch.setitem(F.LIMITS, "geojson_bytes", 5)
    with pytest.raises(ue.ScenarioError, match=r"threats.buildings.*allowed: a file of at most 5 bytes"):
        ue.scenario.spec.scenario_from_dict(doc, base_dir=tmp_path)


# ---------------------------------------------------------------------- exact tests
def test_hand_computed_segments_and_depth() -> None:
    sc = _flat([{"footprint": BOX, "height": 30.0}])
    w = World(sc)
    v = w.segments_free(
        [[30, 50, 10], [30, 50, 31], [30, 50, 10], [45, 50, 29], [30, 30, 10]],
        [[70, 50, 10], [70, 50, 31], [45, 50, 10], [45, 50, 29], [70, 30, 10]],
        resolution=None,
    )
    assert list(v.reason) == ["building", "", "building", "building", ""]
    cs = w.compiled
    p0 = np.array([[30.0, 50, 10], [30, 50, 10], [45, 30, 20]])
    d = np.array([[40.0, 0, 0], [15, 0, 0], [0, 40, 20]])  # through 10; into 5; climbing out through the roof
    hit, inside = building_hits(cs, p0, d)
    assert hit.all()
    # the climb enters at y = 40 (z = 25) and leaves through the roof at z = 30 (y = 50): 10 x 5
    np.testing.assert_allclose(inside, [10.0, 5.0, np.hypot(10.0, 5.0)], rtol=1e-12)
    # the cost's depth is the mean over intervals of the length inside: a straight path 5 -> 95
    res = ue.PathCost(sc).score_polylines([np.array([[5.0, 50, 10], [95, 50, 10]])])
    assert res.reason[0] == "building"
    assert res.depth["building"][0, 0] == pytest.approx(10.0 / 50, rel=1e-9)
    # a path that only cuts the corner ranks better than one through the middle
    corner = ue.PathCost(sc).score_polylines([np.array([[5.0, 50, 10], [48, 62, 10], [95, 50, 10]])])
    middle = ue.PathCost(sc).score_polylines([np.array([[5.0, 50, 10], [45, 50, 10], [95, 50, 10]])])
    assert corner.reason[0] == middle.reason[0] == "building"
    assert corner.depth["building"][0, 0] < middle.depth["building"][0, 0]
    assert corner.total[0] < middle.total[0]
    assert CATEGORIES[BUILDING] == "building"


def _shapely_inside(sc: ue.Scenario, p0: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The reference: each segment clipped to z <= roof, intersected with the footprint by shapely."""
    polys = [shapely.Polygon(r[0], holes=list(r[1:]) or None) for r in sc.buildings.footprints]
    hit = np.zeros(len(p0), dtype=bool)
    inside = np.zeros(len(p0))
    for k in range(len(p0)):
        for poly, roof in zip(polys, sc.building_roofs, strict=True):
            z0, dz = p0[k, 2], d[k, 2]
            if dz == 0:
                lo, hi = (0.0, 1.0) if z0 <= roof else (1.0, 0.0)
            else:
                with np.errstate(over="ignore"):
                    tr = (roof - z0) / dz
                lo, hi = (0.0, min(1.0, tr)) if dz > 0 else (max(0.0, tr), 1.0)
            if lo > hi:
                continue
            a, b = p0[k, :2] + lo * d[k, :2], p0[k, :2] + hi * d[k, :2]
            geom = shapely.LineString([a, b]) if hi > lo and np.any(a != b) else shapely.Point(a)
            part = geom.intersection(poly)
            if not part.is_empty:
                hit[k] = True
                if geom.geom_type == "LineString":
                    inside[k] += part.length / np.linalg.norm(d[k, :2]) * np.linalg.norm(d[k])
                else:  # a vertical segment (or a point): its length below the roof
                    inside[k] += (hi - lo) * np.linalg.norm(d[k])
    return hit, inside


def test_segments_against_shapely_and_between_backends() -> None:
    sc = _random_city(2)
    rng = np.random.default_rng(3)
    p0 = rng.uniform([0, 0, 0], [100, 100, 80], (1500, 3))
    d = rng.normal(0.0, 8.0, (1500, 3))
    d[:100, 2] = 0.0  # level segments
    d[100:150, :2] = 0.0  # vertical ones
    hit, inside = building_hits(World(sc).compiled, p0, d)
    ref_hit, ref_inside = _shapely_inside(sc, p0, d)
    np.testing.assert_array_equal(hit, ref_hit)
    np.testing.assert_allclose(inside, ref_inside, rtol=1e-9, atol=1e-9)
    assert 100 < hit.sum() < 1400
    a, b = World(sc, backend="numpy"), World(sc, backend="numba")
    for q in (lambda w: w.segments_free(p0, p0 + d, resolution=None), lambda w: w.points_free(p0)):
        np.testing.assert_array_equal(q(a).flags, q(b).flags)
    np.testing.assert_array_equal(a.segments_free(p0, p0 + d, resolution=None).flags[:, BUILDING], hit)


def test_clearance_and_margin() -> None:
    sc = _random_city(4)
    w = World(sc)
    P = np.random.default_rng(5).uniform([0, 0, 0], [100, 100, 70], (4000, 3))
    c = w.clearance(P)
    v = w.points_free(P)
    assert not (v.flags[:, BUILDING] & (c > 0)).any() and (v.flags[:, BUILDING]).sum() > 50
    # outside every prism (and the other constraints far), the clearance is the shapely distance
    only = _flat([{"footprint": BOX, "height": 30.0}])
    q = np.array([[30.0, 50, 20], [45, 50, 40], [60, 70, 35], [45, 50, 20], [41, 50, 5]])
    got = World(only).clearance(q)
    np.testing.assert_allclose(got[:3], [10.0, 10.0, np.sqrt(200 + 25)], rtol=1e-12)
    np.testing.assert_allclose(got[3:], [-5.0, -1.0], rtol=1e-12)
    # a margin inflates: a point 1.5 from a wall is blocked with margin 2, free with 1
    assert World(only, margin=2.0).points_free([[38.5, 50, 10]]).reason[0] == "building"
    assert World(only, margin=1.0).points_free([[38.5, 50, 10]]).free[0]
    assert World(only, margin=2.0).points_free([[45, 50, 31.5]]).reason[0] == "building"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.tuples(st.floats(0, 100), st.floats(0, 100)), min_size=3, max_size=7),
    st.floats(1, 60),
    st.lists(st.floats(-10, 110), min_size=6, max_size=6),
)
def test_property_kernel_reference_shapely(verts: list, height: float, seg: list) -> None:
    poly = shapely.Polygon(verts)
    if not poly.is_valid or poly.area < 1e-3:
        poly = shapely.convex_hull(shapely.MultiPoint(verts))
        if poly.geom_type != "Polygon" or poly.area < 1e-3:
            return
    ring = np.asarray(poly.exterior.coords)[:-1]
    sc = ue.Scenario(
        starts=[[0.0, 0.0, 99.0]], goals=[[100.0, 100.0, 99.0]], height_grid=FLAT, min_clearance=1.0,
        buildings=[{"footprint": ring.tolist(), "height": height}], n_waypoints=2, n_samples=4,
    )  # fmt: skip
    p0 = np.array([seg[:3]])
    d = np.array(seg[3:]) - p0
    # degenerate draws whose answer is a convention, not a test: a horizontal extent of a few ulps
    # (the reference divides by it), and a segment along a wall's line (the boundary, which the
    # half-open rule and shapely's closed polygon count differently)
    h = float(np.hypot(d[0, 0], d[0, 1]))
    assume(h == 0.0 or h > 1e-6)
    for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
        e = b - a
        if np.hypot(*e) > 0.0:  # (a repeated vertex has no line)
            off = [abs(e[0] * (q[1] - a[1]) - e[1] * (q[0] - a[0])) / np.hypot(*e) for q in (p0[0], p0[0] + d[0])]
            assume(max(off) > 1e-9)
    hit, inside = building_hits(World(sc).compiled, p0, d)
    ref_hit, ref_inside = _shapely_inside(sc, p0, d)
    if abs(ref_inside[0]) > 1e-6 or not ref_hit[0]:  # touching a wall at one point: the half-open rule decides
        assert hit[0] == ref_hit[0]
    np.testing.assert_allclose(inside, ref_inside, rtol=1e-7, atol=1e-7)
    kb = World(sc, backend="numba").segments_free(p0, p0 + d, resolution=None, limits=False).flags[0, BUILDING]
    assert kb == hit[0]


# ---------------------------------------------------------------------- cost backends
@pytest.fixture(scope="module")
def kernels() -> Any:
    pytest.importorskip("numba")
    from uavplan_env import _kernels

    return _kernels


def _paths(sc: ue.Scenario, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    W = rng.uniform(sc.box[:, 0], sc.box[:, 1], size=(n, sc.n_uav, sc.n_waypoints, 3))
    W[n // 2 :, ..., 2] = rng.uniform(55.0, 100.0, W[n // 2 :, ..., 2].shape)  # half above most roofs
    t = np.linspace(0.0, 1.0, sc.n_waypoints + 2)[1:-1, None]
    W[:2] = sc.starts[:, None] + t * (sc.goals - sc.starts)[:, None]
    return W


def test_building_stage_and_backends_agree(kernels: Any) -> None:
    sc = _random_city(6)
    pc = ue.PathCost(sc, backend="numpy")
    C = pc.control_points(_paths(sc, 60, 7))
    cs = pc.compiled
    S = cost.arc_length_samples(cs, C)
    bad, depth = cost.building_terms(cs, S)
    ts = np.empty(cs.bldg_max_edges + 2)
    hid, hfr = np.empty(len(sc.buildings), dtype=np.int64), np.empty(len(sc.buildings))
    seen = np.empty(len(sc.buildings), dtype=np.int64)
    for p in range(S.shape[0]):
        got = kernels.building_terms(S[p, 0], *kernels.building_args(cs), ts, hid, hfr, seen)
        assert got[0] == bad[p, 0]
        np.testing.assert_allclose(got[1], depth[p, 0], rtol=1e-10, atol=1e-12)
    assert 5 < bad.sum() < 58
    want, _ = cost.raw_numpy(cs, C)
    got, _ = kernels.raw_numba(cs, C)
    np.testing.assert_array_equal(got.viol, want.viol)
    np.testing.assert_allclose(got.depth, want.depth, rtol=1e-9, atol=1e-9)
    # the building grid changes no bit (prefilter=False: one cell, every building box-tested)
    full, _ = kernels.raw_numba(cs, C, prefilter=False)
    for f in fields(got):
        a, b = getattr(got, f.name), getattr(full, f.name)
        assert np.array_equal(
            a.view(np.int64) if a.dtype.kind == "f" else a, b.view(np.int64) if b.dtype.kind == "f" else b
        )


def test_cost_verdicts_agree_with_world_on_buildings() -> None:
    sc = _random_city(8)
    res = ue.PathCost(sc)(_paths(sc, 400, 9), return_samples=True)
    S = res.samples[:, 0]
    seg = World(sc).segments_free(S[:, :-1].reshape(-1, 3), S[:, 1:].reshape(-1, 3), resolution=None)
    flags = seg.flags.reshape(S.shape[0], -1, len(CATEGORIES)).any(axis=1)
    in_cost = np.array(["building" in r.split("+") for r in res.reason])
    np.testing.assert_array_equal(flags[:, BUILDING], in_cost)
    assert 20 < in_cost.sum() < 380


def test_costs_without_buildings_unchanged_by_the_empty_tables() -> None:
    sc = ue.load_scenario("paper-single")
    cs = ue.PathCost(sc).compiled
    assert cs.bldg_box.shape == (0, 5) and cs.bgrid_start.tolist() == [0, 0]
