"""Fuzzing the edges (issue 18): scenario TOMLs, CLI arguments and env configs.

Every case must end in a named error (``ScenarioError``; the CLI's one line with exit 2;
``EnvConfigError``) or a valid result, within :data:`CASE_SECONDS`, and the process must stay under
:data:`PEAK_BYTES` (``resource.getrusage``: how much the case raised the peak resident size).

* scenario TOMLs: mutations of the built-ins, both of the parsed document (a value replaced by a
  hostile one: huge or non-finite numbers, 310- and 4301-digit integers, tables where lists
  belong, deep nesting, long strings, many rows; keys deleted or added) and of the TOML text
  itself (bytes inserted, deleted, replaced). A scenario that loads must score its straight path
  to a finite cost in the default (finite) penalty mode;
* CLI: ``uavplan plan`` / ``bench`` / ``train`` / ``evaluate`` with one or two hostile arguments
  on a tiny base command (a run that is valid stays small);
* env configs: ``EnvConfig(**kwargs)`` with hostile values; a valid one builds its env and takes
  one step with a random valid action to a finite observation and reward.

A few hundred cases run in the default suite; ``-m slow`` runs thousands (the numbers in
docs/model.md "Limits" come from ``pytest -m slow tests/test_fuzz.py -s``, which prints them).
"""

from __future__ import annotations

import copy
import json
import resource
import time
import tomllib
from collections import Counter
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uavplan_env as ue

CASE_SECONDS = 5.0
PEAK_BYTES = 1 << 30  # peak resident size of the test process (ru_maxrss is in KiB on Linux)
BUILTINS = ("paper-single", "paper-three", "dense-threats", "crossing-fleet", "hetero-three", "city-single")
SETTINGS = dict(deadline=None, database=None, suppress_health_check=list(HealthCheck))
OUTCOMES: Counter[str] = Counter()  # what the scenario fuzz saw (printed by the slow test)


def _maxrss() -> int:
    """The process's peak resident size so far, bytes (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _peak_ok(before: int) -> bool:
    """The case raised the process's peak resident size by less than PEAK_BYTES. A high-water mark
    that earlier tests of the same process set (torch, numba, Ray) does not count against a case,
    so the check holds in any test order; a case that stays below that earlier peak passes."""
    return _maxrss() - before < PEAK_BYTES


def _doc(name: str) -> dict:
    with (resources.files("uavplan_env.scenario") / "builtin" / f"{name}.toml").open("rb") as fh:
        return tomllib.load(fh)


DOCS = {name: _doc(name) for name in BUILTINS}


def _metric_docs() -> dict[str, dict]:
    """The metric documents the mutations also start from: jacksboro-single (its grid by absolute
    path, its units and georef) and, when rasterio is installed, a small geographic GeoTIFF site
    with every terrain.dem key (window, target CRS, cell, nodata)."""
    import tempfile

    real = _doc("jacksboro-single")
    with resources.as_file(resources.files("uavplan_env.scenario") / "builtin" / "jacksboro.grid.npy") as p:
        real["terrain"]["grid"] = str(p)
    docs = {"jacksboro-single": real}
    try:
        import rasterio
        from rasterio.transform import from_origin
    except ImportError:
        return docs
    tif = Path(tempfile.mkdtemp(prefix="fuzz-dem-")) / "site.tif"
    z = np.linspace(200.0, 600.0, 40 * 50, dtype=np.float32).reshape(40, 50)
    z[0, 0] = -9999.0  # one nodata cell: refused or filled by dem_nodata
    with rasterio.open(tif, "w", driver="GTiff", width=50, height=40, count=1, dtype="float32", crs="EPSG:4326",
                       transform=from_origin(-84.3, 36.6, 0.001, 0.001), nodata=-9999.0) as dst:  # fmt: skip
        dst.write(z, 1)
    docs["dem-site"] = {
        "name": "dem-site",
        "terrain": {
            "dem": str(tif),
            "dem_bounds": [-84.29, -84.26, 36.57, 36.595],
            "dem_crs": "EPSG:32616",
            "dem_cell": 90.0,
            "dem_nodata": "fill",
        },  # fmt: skip
        "uav": [{"start": [200.0, 200.0, 900.0], "goal": [2000.0, 2000.0, 900.0]}],
        "path": {"min_clearance": 30.0},
    }
    return docs


DOCS.update(_metric_docs())


def _lonlat_doc() -> tuple[dict, list[dict]]:
    """jacksboro-single with its start and goal as ``start_lonlat`` / ``goal_lonlat`` (the same
    points), and six of the city's footprints placed on its map (metres) as GeoJSON features in
    WGS 84 longitude, latitude; ({}, []) without pyproj."""
    try:
        import pyproj
    except ImportError:
        return {}, []
    doc = copy.deepcopy(DOCS["jacksboro-single"])
    sc = ue.load_scenario("jacksboro-single")
    to_ll = pyproj.Transformer.from_crs(sc.georef.crs, "EPSG:4326", always_xy=True)

    def lonlat(xy):
        return np.stack(to_ll.transform(xy[:, 0] + sc.georef.origin[0], xy[:, 1] + sc.georef.origin[1]), axis=-1)

    ground = ue.Terrain.from_scenario(sc)
    for key, p in (("start", sc.starts[0]), ("goal", sc.goals[0])):
        del doc["uav"][0][key]
        doc["uav"][0][f"{key}_lonlat"] = [*lonlat(p[None, :2])[0].tolist(), float(p[2] - ground.height(p[0], p[1]))]
    feats = []
    for t in DOCS["city-single"]["threats"]["building"][:6]:
        ring = lonlat(4000.0 + 20.0 * np.array(t["footprint"]))
        feats.append(
            {
                "type": "Feature",
                "properties": {"height": 20.0 * t["height"]},
                "geometry": {"type": "Polygon", "coordinates": [ring.tolist() + ring[:1].tolist()]},
            }
        )
    return doc, feats


_LONLAT_DOC, LONLAT_FEATS = _lonlat_doc()
if _LONLAT_DOC:
    DOCS["jacksboro-lonlat"] = _LONLAT_DOC

# ----------------------------------------------------------------------------- hostile values
_HUGE_INTS = st.sampled_from([10**20, -(10**20), 10**309, 9 * 10**309, 2**63, -(2**63) - 1])
_FLOATS = st.one_of(
    st.sampled_from([float("inf"), -float("inf"), float("nan"), 1e308, -1e308, 1e12, 1e9, 1e9 + 1, 5e-324, -0.0, 0.0]),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
)


def _nested(depth: int) -> list:
    v: list = []
    for _ in range(depth):
        v = [v]
    return v


_LEAVES = st.one_of(
    st.integers(-1000, 1000),
    _HUGE_INTS,
    _FLOATS,
    st.booleans(),
    st.text(max_size=20),
    st.sampled_from(["x" * 300, "y" * 20_000, "", "max", "sum", "strict", "synchronous"]),
    st.just([]),
    st.just({}),
    st.just({"a": 0, "b": 100}),
    st.just({"a": 1, "b": 2, "c": 3, "d": 4}),
    st.integers(9, 30).map(_nested),
)
_VALUES = st.recursive(
    _LEAVES,
    lambda inner: st.one_of(st.lists(inner, max_size=6), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12,
)


def _paths(doc, prefix=()):
    """Every (path, value) of a parsed TOML document, tables and arrays included."""
    yield prefix, doc
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, (*prefix, i))


def _set(doc, path, value):
    node = doc
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _delete(doc, path):
    node = doc
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]


@st.composite
def mutated_doc(draw) -> dict:
    """A built-in scenario document with one to three mutations."""
    doc = copy.deepcopy(DOCS[draw(st.sampled_from(sorted(DOCS)))])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p, _ in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        kind = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add", "grow"]))
        try:
            if kind == "replace":
                _set(doc, path, copy.deepcopy(draw(_VALUES)))  # st.just({}) is one shared object
            elif kind == "delete":
                _delete(doc, path)
            elif kind == "add":
                target = doc if len(path) == 1 else _get(doc, path[:-1])
                if isinstance(target, dict):
                    target[draw(st.text(min_size=1, max_size=10))] = copy.deepcopy(draw(_VALUES))
            else:  # many copies of a row / table: the caps on counts
                target = _get(doc, path)
                if isinstance(target, list) and target:
                    target.extend([copy.deepcopy(target[0])] * draw(st.sampled_from([1, 10, 1100, 10_001])))
        except (KeyError, IndexError, TypeError):
            pass  # the path vanished under an earlier mutation
    return doc


def _get(doc, path):
    node = doc
    for p in path:
        node = node[p]
    return node


def _to_toml(doc: dict) -> str | None:
    import tomli_w

    try:
        return tomli_w.dumps(doc)
    except (TypeError, ValueError, RecursionError):
        return None  # not expressible as TOML (e.g. a key type): no case


@st.composite
def mutated_text(draw) -> bytes:
    """The TOML text of a built-in with bytes inserted, deleted or replaced."""
    name = draw(st.sampled_from(BUILTINS))
    raw = bytearray((resources.files("uavplan_env.scenario") / "builtin" / f"{name}.toml").read_bytes())
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(raw)))
        op = draw(st.sampled_from(["insert", "delete", "replace"]))
        chunk = draw(
            st.one_of(
                st.binary(min_size=1, max_size=8),
                st.sampled_from(
                    [
                        b"[",
                        b"]",
                        b"{",
                        b"=",
                        b'"',
                        b"\n",
                        b"inf",
                        b"nan",
                        b"9" * 400,
                        b"[" * 600,
                        b"\xff",
                        b"\x00",
                        b"[[uav]]\n",
                    ]
                ),
            )
        )
        if op == "insert":
            raw[i:i] = chunk
        elif op == "delete":
            del raw[i : i + len(chunk)]
        else:
            raw[i : i + len(chunk)] = chunk
    return bytes(raw)


def _load_case(tmp_path, data: bytes) -> str:
    """Load one scenario file; the outcome's name. Fails the test on anything but the allowed ends."""
    path = tmp_path / "case.toml"
    path.write_bytes(data)
    for grid in ("city-single.grid.npy",):  # the side files the built-ins name, so their other fields are reached
        if not (tmp_path / grid).exists():
            (tmp_path / grid).write_bytes((resources.files("uavplan_env.scenario") / "builtin" / grid).read_bytes())
    rss0, t0 = _maxrss(), time.perf_counter()
    try:
        sc = ue.load_scenario(path)
    except ue.ScenarioError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and len(msg) < 2000, msg[:300]
        outcome = "ScenarioError"
    else:
        if sc.penalty_mode == "finite":  # a loaded world never overflows to a non-finite cost
            prob = ue.PlanningProblem(sc)
            total = prob(prob.encode(prob.straight_line()))
            assert np.all(np.isfinite(total)), (sc.name, total)
        outcome = "valid"
    seconds = time.perf_counter() - t0
    assert seconds < CASE_SECONDS, seconds
    assert _peak_ok(rss0)
    OUTCOMES[outcome] += 1
    return outcome


# ----------------------------------------------------------------------------- scenario TOMLs
@pytest.fixture(scope="module")
def warm_cost():
    """The cost kernels compiled before the first timed case (a first compile under load took 6.6 s:
    CASE_SECONDS bounds a case, not numba)."""
    for name in ("paper-single", "jacksboro-single", "city-single"):
        prob = ue.PlanningProblem(ue.load_scenario(name))
        prob(prob.encode(prob.straight_line()))


@settings(max_examples=200, **SETTINGS)
@given(doc=mutated_doc())
def test_fuzz_scenario_documents(warm_cost, tmp_path_factory, doc):
    text = _to_toml(doc)
    if text is not None:
        _load_case(tmp_path_factory.mktemp("doc"), text.encode("utf-8"))


@settings(max_examples=100, **SETTINGS)
@given(data=mutated_text())
def test_fuzz_scenario_text(warm_cost, tmp_path_factory, data):
    _load_case(tmp_path_factory.mktemp("txt"), data)


@pytest.mark.slow
@settings(max_examples=2000, **SETTINGS)
@given(doc=mutated_doc())
def test_fuzz_scenario_documents_slow(warm_cost, tmp_path_factory, doc):
    text = _to_toml(doc)
    if text is not None:
        _load_case(tmp_path_factory.mktemp("doc"), text.encode("utf-8"))


@pytest.mark.slow
@settings(max_examples=1000, **SETTINGS)
@given(data=mutated_text())
def test_fuzz_scenario_text_slow(warm_cost, tmp_path_factory, data):
    _load_case(tmp_path_factory.mktemp("txt"), data)


@st.composite
def mutated_geojson(draw, feats: list[dict] | None = None) -> bytes:
    """The city's buildings (or ``feats``) as a GeoJSON FeatureCollection with one to three
    mutations (or its text with bytes changed)."""
    if feats is None:
        feats = [
            {
                "type": "Feature",
                "properties": {"height": t["height"]},
                "geometry": {"type": "Polygon", "coordinates": [t["footprint"] + t["footprint"][:1]]},
            }
            for t in DOCS["city-single"]["threats"]["building"][:6]
        ]
    gj: dict = {"type": "FeatureCollection", "features": copy.deepcopy(feats)}  # mutated in place below
    if feats is LONLAT_FEATS and draw(st.booleans()):  # a crs member: the right one, a wrong one, or hostile
        gj["crs"] = draw(
            st.one_of(
                st.sampled_from(
                    [
                        {"type": "name", "properties": {"name": "urn:ogc:def:crs:OGC:1.3:CRS84"}},
                        {"type": "name", "properties": {"name": "EPSG:32616"}},
                        {"type": "name", "properties": {"name": "EPSG:4978"}},
                    ]
                ),
                _VALUES,
            )
        )
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p, _ in _paths(gj) if p]
        path = draw(st.sampled_from(paths))
        try:
            if draw(st.booleans()):
                _set(gj, path, copy.deepcopy(draw(_VALUES)))
            else:
                target = _get(gj, path)
                if isinstance(target, list) and target:
                    target.extend([copy.deepcopy(target[0])] * draw(st.sampled_from([1, 10, 1100, 10_001])))
        except (KeyError, IndexError, TypeError):
            pass
    try:
        text = json.dumps(gj, allow_nan=True).encode()
    except (TypeError, ValueError, RecursionError):
        text = b"{"
    if draw(st.booleans()):
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.binary(min_size=1, max_size=6)) + text[i:]
    return text


@settings(max_examples=60, **SETTINGS)
@given(gj=mutated_geojson())
def test_fuzz_buildings_geojson(warm_cost, tmp_path_factory, gj):
    tmp = tmp_path_factory.mktemp("gj")
    (tmp / "city.geojson").write_bytes(gj)
    doc = copy.deepcopy(DOCS["city-single"])
    doc["threats"]["buildings"] = "city.geojson"
    _load_case(tmp, _to_toml(doc).encode())


@pytest.mark.skipif(not LONLAT_FEATS, reason="needs pyproj (the geo extra)")
@settings(max_examples=40, **SETTINGS)
@given(gj=mutated_geojson(LONLAT_FEATS))
def test_fuzz_buildings_geojson_lonlat(warm_cost, tmp_path_factory, gj):
    """GeoJSON in WGS 84 longitude, latitude on a georeferenced map: projected through pyproj."""
    tmp = tmp_path_factory.mktemp("gjll")
    (tmp / "city.geojson").write_bytes(gj)
    doc = copy.deepcopy(DOCS["jacksboro-lonlat"])
    doc["threats"]["buildings"] = "city.geojson"
    _load_case(tmp, _to_toml(doc).encode())


def test_fuzz_report():
    """Runs after the slow fuzz above (file order): prints how the cases ended."""
    total = sum(OUTCOMES.values())
    print(
        f"\nscenario fuzz: {total} cases: "
        + ", ".join(f"{k} {v}" for k, v in sorted(OUTCOMES.items()))
        + "; anything else would have failed its case"
    )
    assert total == OUTCOMES["ScenarioError"] + OUTCOMES["valid"]


# ----------------------------------------------------------------------------- CLI arguments
_INT_TEXT = st.one_of(
    st.sampled_from(
        [
            "-1",
            "0",
            "1",
            "2",
            "1.5",
            "1e3",
            "True",
            "",
            " ",
            "0x10",
            "nan",
            "inf",
            "9" * 400,
            "-" + "9" * 30,
            "1_000",
            "٣",
        ]
    ),
    st.integers(-5, 40).map(str),
    st.text(max_size=6),
)
_FLOAT_TEXT = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "1e308", "100000", "0", "-1", "0.5", "abc", ""]),
    st.floats(-1e6, 1e6, allow_nan=False).map(repr),
)


def _as_int(text: str) -> int:
    """``int(text)`` as argparse would read it, or -1 (``"²".isdigit()`` is true, ``int("²")`` fails)."""
    try:
        return int(text)
    except ValueError:
        return -1


@st.composite
def plan_argv(draw, tmp) -> list[str]:
    outs = ["", str(tmp / ("n" * 300)), str(tmp) + "/a" * 2100, "/dev/null", "/proc/forbidden", str(tmp / "o")]
    scenarios = [
        "paper-single",
        "nowhere",
        "s" * 300,
        "/tmp/" + "s/" * 2100,
        "/dev/zero",
        str(tmp),
        str(tmp / "missing.toml"),
    ]
    flags = {
        "--seed": _INT_TEXT,
        "--pop-size": _INT_TEXT,
        "--iterations": _INT_TEXT,
        "--max-evals": _INT_TEXT,
        "--fps": _INT_TEXT,
        "--gif-seconds": _FLOAT_TEXT,
        "--out": st.sampled_from(outs),
        "--scenario": st.one_of(st.sampled_from(scenarios), st.text(max_size=12)),
        "--encoding": st.one_of(st.sampled_from(["free", "corridor"]), st.text(max_size=8)),
        "--algorithm": st.one_of(st.sampled_from(["sdscho", "pso", "straight", "nope"]), st.text(max_size=8)),
    }
    argv = [
        "plan",
        "--no-progress",
        "--quiet",
        "--iterations",
        "2",
        "--pop-size",
        "4",
        "--max-evals",
        "24",
        "--out",
        str(tmp / "o"),
    ]
    for flag in draw(st.lists(st.sampled_from(sorted(flags)), min_size=1, max_size=2, unique=True)):
        value = draw(flags[flag])
        if flag in ("--pop-size", "--iterations", "--max-evals") and _as_int(value) > 40:
            value = "0"  # a valid huge size is real work (the caps have their own tests); keep cases small
        argv += [flag, value]
    return argv


@st.composite
def other_argv(draw, tmp) -> list[str]:
    cases = [
        ["bench", "single", "--runs", draw(_INT_TEXT), "--iterations", "0", "--out", str(tmp / "b")],
        ["bench", "functions", "--pop-size", draw(_INT_TEXT), "--runs", "0", "--out", str(tmp / "b")],
        [
            "bench",
            "versus",
            "--agents",
            draw(
                st.one_of(
                    st.sampled_from(["math:pi", "os.path:join", "nope:x", ":", ",", "sdscho,nope"]), st.text(max_size=8)
                )
            ),
            "--runs",
            "0",
            "--out",
            str(tmp / "v"),
        ],
        ["bench", "report", "--out", draw(st.sampled_from([str(tmp / "none"), "", "/dev/null"]))],
        [
            "train",
            "--algo",
            "ppo",
            "--device",
            draw(st.sampled_from(["bogus", "cuda:x", "", "cpu:-1"])),
            "--out",
            str(tmp / "t"),
        ],
        [
            "train",
            "--algo",
            "ppo",
            "--hyperparams-file",
            draw(st.sampled_from([str(tmp), str(tmp / "no.yml"), "/dev/zero"])),
            "--out",
            str(tmp / "t"),
        ],
        [
            "evaluate",
            "--model",
            draw(st.sampled_from([str(tmp), str(tmp / "none"), "", "/dev/null"])),
            "--episodes",
            draw(_INT_TEXT),
        ],
    ]
    return draw(st.sampled_from(cases))


def _cli_case(capsys, argv: list[str]) -> int:
    from baselines.cli import main

    rss0, t0 = _maxrss(), time.perf_counter()
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert time.perf_counter() - t0 < CASE_SECONDS * 4  # a valid tiny plan renders two pictures
    assert "Traceback" not in out + err, err[-2000:]
    assert code in (0, 2), (code, err[-500:])
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err
    assert _peak_ok(rss0)
    return code


@pytest.fixture(scope="module")
def warm_plan(tmp_path_factory):
    """One valid tiny plan before the timed cases: the one-off costs of a process (matplotlib's
    import and fonts, loading the numba kernels) are not a case's own time, which the bound guards."""
    from baselines.cli import main

    out = tmp_path_factory.mktemp("warm")
    assert main(["plan", "--no-progress", "--quiet", "--iterations", "2", "--pop-size", "4", "--out", str(out)]) == 0


@settings(max_examples=40, **SETTINGS)
@given(data=st.data())
def test_fuzz_plan_arguments(warm_plan, tmp_path_factory, capsys, data):
    tmp = tmp_path_factory.mktemp("plan")
    _cli_case(capsys, data.draw(plan_argv(tmp)))


@settings(max_examples=30, **SETTINGS)
@given(data=st.data())
def test_fuzz_other_commands(tmp_path_factory, capsys, data):
    tmp = tmp_path_factory.mktemp("cli")
    assert _cli_case(capsys, data.draw(other_argv(tmp))) == 2


@pytest.mark.slow
@settings(max_examples=400, **SETTINGS)
@given(data=st.data())
def test_fuzz_plan_arguments_slow(warm_plan, tmp_path_factory, capsys, data):
    tmp = tmp_path_factory.mktemp("plan")
    _cli_case(capsys, data.draw(plan_argv(tmp)))


@pytest.mark.slow
@settings(max_examples=400, **SETTINGS)
@given(data=st.data())
def test_fuzz_other_commands_slow(tmp_path_factory, capsys, data):
    tmp = tmp_path_factory.mktemp("cli")
    assert _cli_case(capsys, data.draw(other_argv(tmp))) == 2


# ----------------------------------------------------------------------------- env configs
_ENV_FIELDS = {
    "n_waypoints": st.one_of(st.none(), st.integers(-3, 12), _HUGE_INTS, _FLOATS, st.text(max_size=3)),
    "randomize": st.one_of(st.booleans(), st.integers(-1, 2), st.text(max_size=3)),
    "difficulty": st.one_of(st.sampled_from(["easy", "medium", "hard"]), st.text(max_size=6)),
    "move_scale": st.one_of(_FLOATS, st.integers(-2, 2000), _HUGE_INTS, st.booleans()),
    "terrain_grid": st.one_of(st.integers(-3, 1003), _HUGE_INTS, _FLOATS, st.booleans()),
    "terrain_spacing": st.one_of(_FLOATS, st.integers(-1, 3), st.booleans()),
    "n_threats": st.one_of(st.integers(-2, 1002), _HUGE_INTS, _FLOATS),
    "info": st.one_of(st.sampled_from(["flat", "rich"]), st.text(max_size=5)),
    "kind": st.one_of(st.sampled_from(["mountain", "city", "suburb", "ridge"]), st.text(max_size=6), st.integers()),
    "render_mode": st.one_of(st.none(), st.sampled_from(["rgb_array", "human", "ansi"]), st.text(max_size=4)),
    "bogus": st.integers(),
}


_ENV_KWARGS = st.dictionaries(st.sampled_from(sorted(_ENV_FIELDS)), st.none(), min_size=1, max_size=3).flatmap(
    lambda d: st.fixed_dictionaries({k: _ENV_FIELDS[k] for k in d})
)


@pytest.fixture(scope="module")
def warm_env():
    """An env of each kind built and stepped once before the first timed case (compiles; CASE_SECONDS
    bounds a case, not numba)."""
    import gymnasium as gym

    for kind in ("mountain", "city"):
        env = gym.make("uavplan/UAVPath-v0", randomize=True, kind=kind)
        env.reset(seed=0)
        env.step(env.action_space.sample())
        env.close()


@settings(max_examples=60, **SETTINGS)
@given(kwargs=_ENV_KWARGS)
def test_fuzz_env_configs(warm_env, kwargs):
    _env_case(kwargs)


@pytest.mark.slow
@settings(max_examples=1000, **SETTINGS)
@given(kwargs=_ENV_KWARGS)
def test_fuzz_env_configs_slow(warm_env, kwargs):
    _env_case(kwargs)


def _env_case(kwargs: dict) -> None:
    import gymnasium as gym

    from uavplan_env.envs.config import EnvConfigError, make_config

    rss0, t0 = _maxrss(), time.perf_counter()
    try:
        make_config(None, kwargs, "uavplan/UAVPath-v0")  # what every env constructor calls
    except EnvConfigError as exc:  # UnknownArgumentError (an unknown keyword) is one too
        assert str(exc) and "\n" not in str(exc)
        return
    if kwargs.get("render_mode") == "human":
        return  # opens a window
    env = gym.make("uavplan/UAVPath-v0", **kwargs)
    try:
        env.reset(seed=0)
        action = env.action_space.sample()
        obs, reward, *_ = env.step(action)
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    finally:
        env.close()
    assert time.perf_counter() - t0 < CASE_SECONDS and _peak_ok(rss0)


# ----------------------------------------------------------------------------- issue 29: public array arguments
# Each public call below gets each hostile value in turn; it must end in a valid result or ONE error of
# the package's classes whose message names the argument (numpy's "could not convert string to float",
# "setting an array element with a sequence" and a dropped imaginary part named nothing).
_HOSTILE = {
    "str": "abc",
    "none": None,
    "ragged": [[1.0, 2.0], [3.0]],
    "complex": np.array([1 + 1j, 2, 3]),
    "complex-real": np.zeros(3, dtype=complex),
    "bool": True,
    "bools": np.ones(3, dtype=bool),
    "shape": np.zeros((2, 2, 2, 2, 2)),
    "strings": ["a", "b", "c"],
    "dict": {"a": 1},
    "object": [object(), 1, 2],
}


def _sphere(X):
    return (np.asarray(X) ** 2).sum(axis=1)


def _api_cases() -> dict[str, tuple]:
    """name -> (call(value), the argument name its error must give)."""
    import gymnasium as gym

    import optimizers
    from uavplan_env import multi_uav_v0
    from uavplan_env.envs import UAVPathVectorEnv
    from uavplan_env.envs.fleet_vector import FleetVectorEnv

    sc = ue.load_scenario("paper-single")
    w, cost, prob = ue.World(sc), ue.PathCost(sc), ue.PlanningProblem(sc)
    W0 = prob.straight_line()

    def env(name):
        e = gym.make(name)
        e.reset(seed=0)
        return e

    def vec():
        e = FleetVectorEnv(2)
        e.reset(seed=0)
        return e

    def fleet():
        e = multi_uav_v0.parallel_env()
        e.reset(seed=0)
        return e

    def told(v):
        o = optimizers.create("pso", -1.0, 1.0, dim=3, pop_size=3)
        o.ask()
        o.tell(v)

    single, oneshot, fv, pz = env("uavplan/UAVPath-v0"), env("uavplan/UAVPathOneShot-v0"), vec(), fleet()
    # valid calls first: loading the compiled kernels is not a case's own time, which the bound guards
    w.segments_free([[1, 1, 1]], [[2, 2, 2]], None), w.segment_ok([1, 1, 1], [2, 2, 2]), cost(W0)
    single.step(single.action_space.sample()), oneshot.step(oneshot.action_space.sample())
    fv.step(np.zeros((2, fv.n_uav, 3))), pz.step({a: np.zeros(3) for a in pz.agents})
    oneshot.reset(seed=0), fv.reset(seed=0), pz.reset(seed=0)
    georef = ue.load_scenario("jacksboro-single").georef
    return {
        "World.points_free": (lambda v: w.points_free(v), "P"),
        "World.clearance": (lambda v: w.clearance(v), "P"),
        "World.segments_free A": (lambda v: w.segments_free(v, [[1, 1, 1]]), "A"),
        "World.segments_free B": (lambda v: w.segments_free([[1, 1, 1]], v), "B"),
        "World.segments_free resolution": (lambda v: w.segments_free([[1, 1, 1]], [[2, 2, 2]], v), "resolution"),
        "World.segment_ok a": (lambda v: w.segment_ok(v, [1, 1, 1]), "a"),
        "World.segment_ok resolution": (lambda v: w.segment_ok([1, 1, 1], [2, 2, 2], v), "resolution"),
        "World.ground": (lambda v: w.ground(v, 1.0), "x"),
        "World margin": (lambda v: ue.World(sc, margin=v), "margin"),
        "World uav": (lambda v: ue.World(sc, uav=v), "uav"),
        "PathCost waypoints": (lambda v: cost(v), "waypoints"),
        "PathCost active": (lambda v: cost(W0, active=v), "active"),
        "PathCost.score_polylines": (lambda v: cost.score_polylines(v), "polylines"),
        "PlanningProblem X": (lambda v: prob(v), "X"),
        "PlanningProblem.decode": (lambda v: prob.decode(v), "X"),
        "PlanningProblem.encode": (lambda v: prob.encode(v), "waypoints"),
        "PlanningProblem.evaluate": (lambda v: prob.evaluate(v), "X"),
        "minimize lower": (lambda v: optimizers.minimize(_sphere, v, 1.0, dim=3, max_evals=60), "lower"),
        "minimize upper": (lambda v: optimizers.minimize(_sphere, -1.0, v, dim=3, max_evals=60), "upper"),
        "minimize pop_size": (
            lambda v: optimizers.minimize(_sphere, -1.0, 1.0, dim=3, max_evals=60, pop_size=v),
            "pop_size",
        ),
        "minimize max_evals": (lambda v: optimizers.minimize(_sphere, -1.0, 1.0, dim=3, max_evals=v), "max_evals"),
        "minimize dim": (lambda v: optimizers.minimize(_sphere, -1.0, 1.0, dim=v, max_evals=60), "dim"),
        "minimize objective": (lambda v: optimizers.minimize(lambda X: v, -1.0, 1.0, dim=3, max_evals=60), "objective"),
        "create lower": (lambda v: optimizers.create("cmaes", v, 1.0, dim=3), "lower"),
        "Optimizer.tell": (told, "fitness"),
        "UAVPath step": (lambda v: single.step(v), "action"),
        "UAVPathOneShot step": (lambda v: oneshot.step(v), "action"),
        "UAVPath reset seed": (lambda v: single.reset(seed=v), "seed"),
        "UAVPath reset options": (lambda v: single.reset(options=v), "options"),
        "UAVPathVectorEnv reset seed": (lambda v: UAVPathVectorEnv(2).reset(seed=v), "seed"),
        "FleetVectorEnv step": (lambda v: fv.step(v), "actions"),
        "FleetVectorEnv step_arrays": (lambda v: fv.step_arrays(v), "actions"),
        "FleetVectorEnv reset seed": (lambda v: fv.reset(seed=v), "seed"),
        "FleetVectorEnv reset options": (lambda v: fv.reset(options=v), "options"),
        "FleetVectorEnv num_envs": (lambda v: FleetVectorEnv(v), "num_envs"),
        "FleetParallelEnv step": (lambda v: pz.step({a: v for a in pz.agents} if pz.agents else v), "actions"),
        "FleetParallelEnv reset seed": (lambda v: pz.reset(seed=v), "seed"),
        "random_scenario kind": (lambda v: ue.random_scenario(0, "easy", kind=v), "kind"),
        "random_scenario n_uav": (lambda v: ue.random_scenario(0, "easy", v), "n_uav"),
        "random_scenario difficulty": (lambda v: ue.random_scenario(0, v), "difficulty"),
        "to_lonlat": (lambda v: ue.to_lonlat(georef, v), "xyz"),
        "from_lonlat": (lambda v: ue.from_lonlat(georef, v), "lonlatalt"),
    }


@pytest.fixture(scope="module")
def api_cases():
    return _api_cases()


_API_NAMES = [
    "World.points_free", "World.clearance", "World.segments_free A", "World.segments_free B",
    "World.segments_free resolution", "World.segment_ok a", "World.segment_ok resolution", "World.ground",
    "World margin", "World uav", "PathCost waypoints", "PathCost active", "PathCost.score_polylines",
    "PlanningProblem X", "PlanningProblem.decode", "PlanningProblem.encode", "PlanningProblem.evaluate",
    "minimize lower", "minimize upper", "minimize pop_size", "minimize max_evals", "minimize dim",
    "minimize objective", "create lower", "Optimizer.tell", "UAVPath step", "UAVPathOneShot step",
    "UAVPath reset seed", "UAVPath reset options", "UAVPathVectorEnv reset seed", "FleetVectorEnv step", "FleetVectorEnv step_arrays",
    "FleetVectorEnv reset seed", "FleetVectorEnv reset options", "FleetVectorEnv num_envs",
    "FleetParallelEnv step", "FleetParallelEnv reset seed", "random_scenario kind", "random_scenario n_uav",
    "random_scenario difficulty", "to_lonlat", "from_lonlat",
]  # fmt: skip


@pytest.mark.parametrize("name", _API_NAMES)
def test_fuzz_public_arguments_get_one_named_error(api_cases, name):
    import warnings

    from optimizers.errors import OptimizerError

    call, argument = api_cases[name]
    for kind, value in _HOSTILE.items():
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy's ComplexWarning (an imaginary part dropped) is a failure
            try:
                call(value)
            except (ue.UavplanEnvError, OptimizerError) as exc:
                msg = str(exc)
                assert argument in msg and "\n" not in msg and len(msg) < 1000, (name, kind, msg)
                assert "could not convert" not in msg and "inhomogeneous" not in msg, (name, kind, msg)
        assert time.perf_counter() - t0 < CASE_SECONDS, (name, kind)
