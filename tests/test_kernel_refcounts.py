"""The cost kernel's reference-count calls per path stay few (scripts/refcounts.py under gdb).

numba's ``NRT_incref`` / ``NRT_decref`` are a call and an atomic each; passing the
CompiledScenario or a tuple of arrays into an inlined stage puts hundreds of them on every path
(439 per paper-single path before issue 28's change, 72 after; docs/performance.md). A slow test:
the kernel is compiled into a fresh cache under gdb (about a minute)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))


@pytest.mark.skipif(shutil.which("gdb") is None, reason="needs gdb")
def test_few_reference_count_calls_per_path() -> None:
    pytest.importorskip("numba")
    import refcounts

    sites = refcounts.measure("paper-single", 8)
    assert sites, "no reference-count call counted at all: the breakpoints did not fire"
    assert refcounts.per_path(sites, 8) <= 100
