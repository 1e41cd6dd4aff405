"""docs/results.md reports what docs/data holds: every ours/paper table is re-rendered from the
committed results.csv and must appear verbatim, and every printed command reproduces the
fingerprint stored beside its data."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from baselines.bench import paper
from baselines.bench.store import read_results
from baselines.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "results.md"
DATA = ROOT / "docs" / "data"

pytestmark = pytest.mark.skipif(not DOC.exists(), reason="docs/results.md not written yet")


MINE = ("functions", "single", "multi", "ablation", "pareto")  # docs/data also holds other benchmarks' data


def _dirs() -> list[Path]:
    if not DATA.exists():
        return []
    return sorted(
        p
        for p in DATA.iterdir()
        if (p / "bench.json").exists() and json.loads((p / "bench.json").read_text())["benchmark"] in MINE
    )


def _commands() -> list[list[str]]:
    text = DOC.read_text()
    cmds = re.findall(r"^uavplan bench (?!report)(.+)$", text, flags=re.M)
    return [shlex.split(c) for c in cmds]


def test_every_data_directory_has_a_command_that_reproduces_its_fingerprint():
    by_out = {}
    for argv in _commands():
        args = build_parser().parse_args(["bench", *argv])
        by_out[Path(args.out).name] = args
    assert _dirs(), "docs/data holds no bench results"
    for d in _dirs():
        meta = json.loads((d / "bench.json").read_text())
        assert d.name in by_out, f"docs/results.md prints no command writing {d.name}"
        args = by_out[d.name]
        assert args.bench_name == meta["benchmark"]
        plan = __import__(args.bench_module, fromlist=["plan"]).plan(args)
        fp = json.loads(json.dumps({"benchmark": args.bench_name, **plan.fingerprint}))
        assert fp == meta["fingerprint"], d.name
        assert len(read_results(d)) == len(plan.specs), f"{d.name}: the sweep is incomplete"


def test_ours_next_to_paper_tables_in_the_doc_are_rendered_from_the_data():
    text = DOC.read_text()
    found = 0
    for d in _dirs():
        meta = json.loads((d / "bench.json").read_text())
        rows = read_results(d)
        fp = meta["fingerprint"]
        if len(fp["algorithms"]) < 2 or not set(fp["algorithms"]) & set(paper.PAPER_ORDER):
            continue  # the library-only sweeps (cmaes, pycma, ngopt) have no paper column
        if d.name.startswith("planners-"):
            continue  # the classical-planner comparison (its own section), not a paper table
        if meta["benchmark"] == "functions" and not fp.get("shifted"):
            block = paper.table2_block(rows)
        elif meta["benchmark"] == "single" and "paper-single" in fp["scenarios"]:
            block = paper.table3_block(rows)
        elif meta["benchmark"] == "multi" and "paper-three" in fp["scenarios"]:
            block = paper.table4_block(rows)
        else:
            continue
        table = block[block.index("| ") :]
        assert table in text, f"docs/results.md does not show the {d.name} table rendered from its data"
        found += 1
    assert found == 3


def test_shifted_and_ablation_tables_in_the_doc_are_rendered_from_the_data():
    from baselines.bench.ablation import ablation_block
    from baselines.bench.functions import shift_block

    text = DOC.read_text()
    dirs = {d.name: d for d in _dirs()}
    if "functions" in dirs and "functions-shifted" in dirs:
        block = shift_block(read_results(dirs["functions"]), read_results(dirs["functions-shifted"]))
        assert block[block.index("| ") :] in text
    abl = [d for d in _dirs() if json.loads((d / "bench.json").read_text())["benchmark"] == "ablation"]
    assert abl
    for d in abl:
        assert ablation_block(read_results(d)) in text, d.name


def test_planning_tables_in_the_doc_are_rendered_from_the_data():
    from baselines.bench.summaries import planning_report

    text = DOC.read_text()
    for d in _dirs():
        meta = json.loads((d / "bench.json").read_text())
        if meta["benchmark"] not in ("single", "multi") or len(meta["fingerprint"]["algorithms"]) < 2:
            continue
        rendered = planning_report(d, read_results(d), meta, title="", figures=False, head=False, paper=False)
        table = re.search(r"^\| algorithm \| best \| mean .*?\n\n", rendered, flags=re.M | re.S).group(0)
        assert table.strip() in text, f"docs/results.md does not show the {d.name} table rendered from its data"


def test_budget_tables_in_the_doc_are_rendered_from_the_data():
    from baselines.bench.summaries import budget_block

    text = DOC.read_text()
    dirs = {d.name: d for d in _dirs()}
    for name, d in dirs.items():
        m = re.fullmatch(r"(functions|single|multi)-sdscho-\d+", name)
        if m:
            block = budget_block(read_results(dirs[m.group(1)]), read_results(d))
            assert block in text, name


def test_pareto_tables_in_the_doc_are_rendered_from_the_data():
    from baselines.bench.pareto_report import pareto_report

    text = DOC.read_text()
    dirs = [d for d in _dirs() if json.loads((d / "bench.json").read_text())["benchmark"] == "pareto"]
    assert dirs, "docs/data holds no bench pareto sweep"
    for d in dirs:
        meta = json.loads((d / "bench.json").read_text())
        rendered = pareto_report(d, read_results(d), {**meta, "figures": False})
        tables = re.findall(r"^\| (?:algorithm|lambda) \|.*?\n\n", rendered, flags=re.M | re.S)
        assert tables
        for table in tables:
            assert table.strip() in text, f"docs/results.md does not show a {d.name} table rendered from its data"
