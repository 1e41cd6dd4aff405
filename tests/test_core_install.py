"""A core install (no extras) runs what the README says it runs, and every other command names its
extra in one line.

The core install is simulated in one subprocess: a filter on Python's path finder hides every
installed module that is not in the closure of pyproject.toml's core ``dependencies`` (their own
requirements, walked through the installed metadata), the standard library or our packages. So a
new import of an extra's library on a core path (``yaml`` in ``bench --params`` before it became a
core dependency, ``torch`` in ``train --device``) fails here as it would in a fresh venv.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Runs in the subprocess: hide what a core install lacks, then run each CLI call in-process and
# print {name: [exit status, stderr lines]} as JSON.
DRIVER = r"""
import contextlib, importlib.machinery, importlib.metadata as md, io, json, re, sys, time, tomllib

core = tomllib.loads(open("pyproject.toml", "rb").read().decode())["project"]["dependencies"]

def name_of(req):
    return re.match(r"[A-Za-z0-9._-]+", req).group(0).lower().replace("_", "-")

seen, todo = set(), [name_of(r) for r in core]
while todo:
    n = todo.pop()
    if n in seen:
        continue
    seen.add(n)
    try:
        reqs = md.requires(n) or []
    except md.PackageNotFoundError:
        continue
    todo += [name_of(r) for r in reqs if "extra ==" not in r]
allowed = {"uavplan_env", "optimizers", "baselines", "tests", "pip", "setuptools", "pkg_resources",
           "_distutils_hack", "_virtualenv"}
for n in seen:
    try:
        files = md.distribution(n).files or []
    except md.PackageNotFoundError:
        continue
    for f in files:
        top = f.parts[0]
        if top.endswith((".dist-info", ".egg-info", ".pth")) or top in ("..", "__pycache__"):
            continue
        allowed.add(top.split(".")[0])

class CoreOnly(importlib.machinery.PathFinder):
    @classmethod
    def find_spec(cls, name, path=None, target=None):
        spec = super().find_spec(name, path, target)
        where = str(getattr(spec, "origin", None) or list(getattr(spec, "submodule_search_locations", None) or [""])[0])
        if spec is not None and "-packages" in where and name.partition(".")[0] not in allowed:
            return None  # an installed distribution outside the core closure
        return spec

sys.meta_path = [CoreOnly if f is importlib.machinery.PathFinder else f for f in sys.meta_path]
for m in [m for m in sys.modules if "-packages" in str(getattr(sys.modules[m], "__file__", "") or "")
          and m.partition(".")[0] not in allowed]:
    del sys.modules[m]

from baselines.cli import main

out = {}
for name, argv in json.loads(sys.argv[1]).items():
    err, t0 = io.StringIO(), time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = exc.code if isinstance(exc.code, int) else 1
        except BaseException as exc:
            status, err = -1, io.StringIO(f"{type(exc).__name__}: {exc}")
    out[name] = [status, [line for line in err.getvalue().splitlines() if line.strip()], time.perf_counter() - t0]
out["torch hidden"] = "torch" not in allowed
print(json.dumps(out))
"""


def _core(calls: dict[str, list[str]]) -> dict:
    """Run each ``uavplan`` argv of ``calls`` in one core-only subprocess -> {name: [status, stderr lines, s]}."""
    proc = subprocess.run(
        [sys.executable, "-c", DRIVER, json.dumps(calls)], cwd=ROOT, capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


SMALL = ["--runs", "1", "--iterations", "2", "--pop-size", "4", "--workers", "1", "--quiet"]


@pytest.fixture(scope="module")
def core_runs(tmp_path_factory) -> dict:
    tmp = tmp_path_factory.mktemp("core")
    return _core(
        {
            "bench functions": ["bench", "functions", "--functions", "F1", "--algorithms", "pso"]
            + SMALL
            + ["--params", "pso.vmax=3", "--out", str(tmp / "f")],
            "train ppo": ["train", "--algo", "ppo", "--out", str(tmp / "t")],
            "train mappo": ["train", "--algo", "mappo", "--out", str(tmp / "m")],
            "train rllib": ["train", "--algo", "rllib-ppo", "--out", str(tmp / "r")],
            "evaluate": ["evaluate", "--model", str(tmp / "t")],
            "plan pycma": ["plan", "--algorithm", "pycma", "--out", str(tmp / "p")],
            "plan ngopt": ["plan", "--algorithm", "ngopt", "--out", str(tmp / "p")],
            "plan rrtstar": ["plan", "--algorithm", "rrtstar", "--out", str(tmp / "p")],
            "bench functions pycma": ["bench", "functions", "--algorithms", "pycma", "--out", str(tmp / "c")],
            "bench bbob": ["bench", "bbob", "--out", str(tmp / "b")],
            "bench versus": ["bench", "versus", "--out", str(tmp / "v")],
            "plan html": ["plan", "--html", "--out", str(tmp / "p")],
        }
    )


@pytest.mark.slow
def test_every_core_bench_runs_without_extras(tmp_path) -> None:
    runs = _core(
        {
            name: ["bench", name, "--algorithms", alg] + SMALL + ["--out", str(tmp_path / name)]
            for name, alg in (("single", "pso"), ("multi", "pso"), ("ablation", "scho"))
        }
        | {"report": ["bench", "report", "--out", str(tmp_path / "single")]}
    )
    runs.pop("torch hidden")
    for name, (status, err, _) in runs.items():
        assert status == 0, (name, err)


def test_the_blocker_hides_the_extras_and_keeps_the_core(core_runs) -> None:
    assert core_runs["torch hidden"] is True


def test_bench_functions_with_yaml_params_runs_without_extras(core_runs) -> None:
    status, err, _ = core_runs["bench functions"]
    assert status == 0, err


@pytest.mark.parametrize(
    "name, extra",
    [
        ("train ppo", "rl"),
        ("train mappo", "marl"),
        ("train rllib", "ray"),
        ("evaluate", "rl"),
        ("plan pycma", "cma"),
        ("plan ngopt", "nevergrad"),
        ("plan rrtstar", "ompl"),
        ("bench functions pycma", "cma"),
        ("bench bbob", "bbob"),
        ("bench versus", "rl"),
        ("plan html", "viz"),
    ],
)
def test_commands_that_need_an_extra_name_it_in_one_line(core_runs, name: str, extra: str) -> None:
    status, err, _ = core_runs[name]
    assert status == 2, err
    assert len(err) == 1, err
    assert f"uavplan[{extra}]" in err[0], err
