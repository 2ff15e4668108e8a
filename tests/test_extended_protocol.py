"""The extended protocol: generated replacements, and the report's intervals per family."""

import csv
import json

import numpy as np
import pytest
from cell_records import failed, scored

from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.grid import intervals
from tooltransfer_env.benchmarks.grid.intervals import bootstrap_mean
from tooltransfer_env.benchmarks.grid.report import (
    family_table,
    interval_table,
    markdown_report,
    write_report,
)


def _records(rng):
    """Cells as the grid writes them: two families of generated tools and the built-in mug."""
    records = []
    tools = ["mug.s0.0", "mug.s0.1", "mug.s0.2", "ruler.s0.0", "ruler.s0.1", "mug"]
    for tool in tools:
        quality = rng.uniform(0, 1)  # each tool has its own level: cells of a tool agree
        for demo in ("hook", "sweep", "hammer"):
            for correction in ("hook", "sweep", "hammer"):
                for learner in ("no-tf", "best-fit"):
                    score = (
                        0.0
                        if learner == "no-tf"
                        else float(np.clip(quality + rng.normal(0, 0.05), 0, 1))
                    )
                    records.append(scored(f"{demo}/hammer/{correction}/{tool}/{learner}/0", score))
    records[1] = failed(records[1].key)  # a failed cell counts as 0
    return records


def test_family_intervals_resample_tools_and_paper_tables_keep_built_in_tools():
    records = _records(np.random.default_rng(0))
    table = family_table(records, within=False)
    chosen = [r for r in records if not r.within and r.cell.replacement_tool.startswith("mug.")]
    chosen = sorted((r for r in chosen if r.cell.learner == "best-fit"), key=lambda r: r.key)
    values = [r.outcome.performance if r.ok else 0.0 for r in chosen]
    direct = bootstrap_mean(
        values, np.random.default_rng(intervals.SEED), [r.cell.replacement_tool for r in chosen]
    )
    assert table["mug"]["best-fit"] == direct
    assert direct.clusters == 3 and direct.n == 3 * 6
    assert table["all"]["best-fit"].clusters == 5
    assert set(interval_table(records, "within")) >= {"mug", "mug.s0.0"}
    report = markdown_report(records)
    assert "| mug.s0.0" not in report  # the paper's tables keep the built-in tools
    assert "## Extended protocol" in report and "| mug (3 tools, n=18) |" in report
    assert str(table["ruler"]["best-fit"]) in report
    assert "Failed cells (1)" in report


def test_report_files_carry_the_intervals(tmp_path):
    records = _records(np.random.default_rng(1))
    write_report(records, tmp_path)
    assert (tmp_path / "family_distribution.png").stat().st_size > 10_000
    rows = list(csv.DictReader(open(tmp_path / "report.csv")))
    extended = [
        r for r in rows if r["subset"] == "extended-within" and r["replacement_tool"] == "all"
    ]
    assert {r["learner"] for r in extended} == {"no-tf", "best-fit"}
    for row in rows:
        assert float(row["ci_low"]) <= float(row["mean_performance"]) <= float(row["ci_high"])
        assert row["resampled"] == ("tools" if row["subset"].startswith("extended") else "cells")


@pytest.mark.slow
def test_extended_grid_transfers_to_generated_tools(tmp_path, monkeypatch):
    monkeypatch.setenv("TOOLTRANSFER_CACHE", str(tmp_path / "cache"))
    options = ["--protocol", "extended", "--family-size", "1", "--families", "ruler"]
    options += ["--tasks", "hook,hammer", "--sources", "hammer", "--learners", "no-tf"]
    args = grid.parse_args([*options, "--out", str(tmp_path / "out"), "--workers", "1"])
    assert grid.replacement_tools(args) == ("ruler.s0.0",)
    grid.run(args)
    lines = (tmp_path / "out" / "cells.jsonl").read_text().splitlines()
    records = [json.loads(line) for line in lines]
    assert len(records) == 2 * 2  # 2 correction tasks × 2 demo tasks (within and across)
    assert {r["replacement_tool"] for r in records} == {"ruler.s0.0"}
    assert all(r["status"] == "ok" for r in records)
    assert "| ruler (1 tool, n=2) |" in (tmp_path / "out" / "report.md").read_text()
    with pytest.raises(ValueError, match="choose their families with --families"):
        grid.replacement_tools(grid.parse_args(["--protocol", "extended", "--replacements", "mug"]))
    with pytest.raises(ValueError, match="valid families: paintbrush"):
        grid.replacement_tools(grid.parse_args(["--protocol", "extended", "--families", "pot"]))
