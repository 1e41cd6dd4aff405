"""The wheel ships what an installed package reads: the built-in scenarios, the hyperparameter
YAML and the best-known costs (``baselines.planners.best_known`` finds them installed)."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory) -> list[str]:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out), str(ROOT)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    (whl,) = out.glob("uavplan-*.whl")
    with zipfile.ZipFile(whl) as z:
        return z.namelist()


def test_the_wheel_holds_every_best_known_entry(wheel_names) -> None:
    stored = sorted(p.name for p in (ROOT / "docs" / "data" / "best-known").glob("*.json"))
    assert stored, "docs/data/best-known holds entries"
    shipped = sorted(
        Path(n).name for n in wheel_names if n.split("/", 1)[0].endswith(".data") and "/share/uavplan/best-known/" in n
    )
    assert shipped == stored


def test_the_wheel_holds_the_package_data(wheel_names) -> None:
    tracked = subprocess.run(
        ["git", "ls-files", "uavplan_env/scenario/builtin"], cwd=ROOT, capture_output=True, text=True, check=True
    )
    builtin = {Path(p).name for p in tracked.stdout.split()}  # every built-in scenario and its data files
    assert any(n.endswith(".toml") for n in builtin)
    assert {Path(n).name for n in wheel_names if n.startswith("uavplan_env/scenario/builtin/")} == builtin
    assert any(n.startswith("baselines/hyperparams/") and n.endswith(".yml") for n in wheel_names)


def test_an_installed_package_reads_the_shipped_entries(tmp_path, monkeypatch) -> None:
    """Outside a source tree (no docs/data beside the package) the entries come from
    ``<prefix>/share/uavplan/best-known``, where the wheel's data-files install them."""
    import json

    from baselines.planners import best_known

    shipped = tmp_path / "share" / "uavplan" / "best-known"
    shipped.mkdir(parents=True)
    (shipped / "paper-single.json").write_text(json.dumps({"total_cost": 123.5}))
    monkeypatch.setattr(best_known, "SOURCE_DIR", tmp_path / "site-packages" / "docs" / "data" / "best-known")
    monkeypatch.setattr(sys, "prefix", str(tmp_path))
    monkeypatch.setattr(best_known, "BEST_KNOWN_DIR", best_known._entries_dir())
    assert best_known.BEST_KNOWN_DIR == shipped
    assert best_known.best_known("paper-single") == 123.5
