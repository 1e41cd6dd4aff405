"""``import uavplan_env`` is light: it loads no env module, no PettingZoo, no numba and no torch,
yet every public name and the PettingZoo ids work on first use (each check in a fresh process,
since this test session has long imported everything)."""

from __future__ import annotations

import subprocess
import sys

import pytest


def _run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    return out.stdout.strip()


def test_import_loads_no_env_module_no_pettingzoo_no_numba_no_torch() -> None:
    out = _run(
        "import sys, uavplan_env\n"
        "heavy = ('pettingzoo', 'numba', 'torch', 'matplotlib', 'uavplan_env.envs', 'uavplan_env.cost')\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy or m in heavy))"
    )
    assert out == "[]"


def test_public_names_load_on_first_use() -> None:
    out = _run(
        "import uavplan_env as ue\n"
        "from uavplan_env import PathCost, ScenarioError\n"
        "print(PathCost is ue.PathCost, issubclass(ScenarioError, Exception), sorted(ue.__all__) == ue.__all__)"
    )
    assert out == "True True True"


@pytest.mark.parametrize("order", ["uavplan_env first", "pettingzoo first"])
def test_fleet_ids_reach_pettingzoo_in_either_import_order(order: str) -> None:
    first, second = ("uavplan_env", "pettingzoo") if order == "uavplan_env first" else ("pettingzoo", "uavplan_env")
    out = _run(
        f"import {first}, {second}\n"
        "import pettingzoo\n"
        "env = pettingzoo.make('parallel', 'uavplan/MultiUAVPath-v0')\n"
        "print(type(env).__name__, 'uavplan/MultiUAVPathOneShot-v0' in pettingzoo.aec_registry)"
    )
    assert out == "FleetParallelEnv True"


def test_unknown_attribute_is_an_attribute_error() -> None:
    import uavplan_env

    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        uavplan_env.nope  # noqa: B018


# The layering of docs/architecture.md: a subpackage imports only the subpackages below it (and the
# shared top-level modules: errors, terms, _backend, _kernels), in every import of every module,
# function-level imports included.
_BELOW = {
    "scenario": set(),
    "world": {"scenario"},
    "cost": {"scenario", "world"},
    "render": {"scenario", "world", "cost"},
    "flight": {"scenario", "world", "cost"},
    "envs": {"scenario", "world", "cost", "render", "flight"},
}


def _imported_subpackages(path) -> set[str]:
    import ast

    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + (
                [f"{node.module}.{a.name}" for a in node.names] if node.module == "uavplan_env" else []
            )
        for name in names:
            parts = name.split(".")
            if parts[0] == "uavplan_env" and len(parts) > 1:
                found.add(parts[1])
    return found


@pytest.mark.parametrize("package", sorted(_BELOW))
def test_subpackages_import_only_the_layers_below(package: str) -> None:
    from pathlib import Path

    import uavplan_env

    root = Path(uavplan_env.__file__).parent
    others = set(_BELOW) | {"torchrl", "multi_uav_v0", "registration"}
    for path in sorted((root / package).glob("*.py")):
        upward = (_imported_subpackages(path) & others) - _BELOW[package] - {package}
        assert not upward, f"{path.relative_to(root)} imports {sorted(upward)} (above {package!r})"
