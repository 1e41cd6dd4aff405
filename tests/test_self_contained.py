"""The project cites only what is in it, and every package says what it holds.

* Every repository path a source file names (``docs/model.md``) exists, from the repository root
  or from the folder of the file naming it (a package-relative module path), so no comment or
  docstring points at a note outside the repository.
* ``baselines``' docstring describes it (it read "placeholder") and names each of its subpackages.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("uavplan_env", "optimizers", "baselines")
#: a path of the repository written in a source file: a lower-case folder, a slash, a file with a suffix
PATH = re.compile(r"(?<![\w./<-])((?:[a-z][\w-]*/)+[\w.-]+\.(?:md|py|toml|json|yml|csv|npz))\b")


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True, check=True)
    return [ROOT / p for p in out.stdout.split()]


#: paths a source file names that are not the repository's, each with why
FOREIGN = {
    "optimization/metamodel.py": "nevergrad's own module, named where the adapter works around it",
    "baselines/probe.py": "the made-up file name a test gives the source it scans",
    "mpl-data/sample_data/jacksboro_fault_dem.npz": "matplotlib's own sample data, which a script reads",
}


def _exists(ref: str, f: Path) -> bool:
    """``ref`` from the repository root, or from the folder of ``f`` or any folder above it."""
    return any((d / ref).exists() for d in [ROOT, *[p for p in f.parents if ROOT in (p, *p.parents)]])


def test_every_repository_path_named_in_the_source_exists() -> None:
    missing = [
        f"{f.relative_to(ROOT)}: {m.group(1)}"
        for f in _tracked("*.py", "Makefile", "pyproject.toml")
        for m in PATH.finditer(f.read_text(encoding="utf-8"))
        if m.group(1).split("/")[0] != "out" and m.group(1) not in FOREIGN and not _exists(m.group(1), f)
    ]
    assert not missing, missing


@pytest.mark.parametrize("package", ["baselines"])
def test_a_package_docstring_names_its_subpackages(package: str) -> None:
    mod = importlib.import_module(package)
    doc = mod.__doc__ or ""
    assert "placeholder" not in doc.lower()
    names = [m.name for m in pkgutil.iter_modules(mod.__path__) if m.ispkg and not m.name.startswith("_")]
    absent = [n for n in names if f"{package}.{n}" not in doc]
    assert not absent, f"{package}'s docstring does not name {absent}"
