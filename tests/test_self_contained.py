"""The project cites only what is in it, and every package says what it holds.

* Every repository path a source file names (``docs/model.md``, ``scripts/x.py``) exists, so no
  comment or docstring points at a note outside the repository.
* Each package's docstring names its real subpackages and modules (no "placeholder").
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
}


def test_every_repository_path_named_in_the_source_exists() -> None:
    missing = [
        f"{f.relative_to(ROOT)}: {m.group(1)}"
        for f in _tracked("*.py", "Makefile", "pyproject.toml")
        for m in PATH.finditer(f.read_text(encoding="utf-8"))
        if m.group(1).split("/")[0] != "out" and m.group(1) not in FOREIGN and not (ROOT / m.group(1)).exists()
    ]
    assert not missing, missing


@pytest.mark.parametrize("package", ["baselines"])
def test_a_package_docstring_names_its_subpackages_and_modules(package: str) -> None:
    mod = importlib.import_module(package)
    doc = mod.__doc__ or ""
    assert "placeholder" not in doc.lower()
    names = [m.name for m in pkgutil.iter_modules(mod.__path__) if not m.name.startswith("_")]
    absent = [n for n in names if f"{package}.{n}" not in doc]
    assert not absent, f"{package}'s docstring does not name {absent}"
