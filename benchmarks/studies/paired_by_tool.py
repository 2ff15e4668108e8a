"""A learner against a reference, per replacement tool: the paired difference with its interval.

``python -m tooltransfer_env.benchmarks.studies.paired_by_tool RESULTS_DIR --learner
part-matching --reference rigid-offset`` prints, for a finished grid run, a Markdown table
with one row per replacement tool (per family for generated tools, the extended protocol; and
one for all of them) and a column each for the
within-task, across-task and multi-task cells present: the mean over cells of the learner's
performance minus the reference's on the same cell, with a bootstrap 95 % interval that
resamples seeds (cells, with one seed), as the report's paired table does.  The table opens
with the run's command, versions and commit.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from tooltransfer_env.benchmarks.grid import report
from tooltransfer_env.benchmarks.grid.curves import paired_difference
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.grid.storage import CONFIG_FILE, read_run, unique_cells
from tooltransfer_env.provenance import header
from tooltransfer_env.tools.families import family_of

KINDS = {
    "within-task": lambda r: report.track(r) == "paper" and r.within,
    "across-task": lambda r: report.track(r) == "paper" and not r.within,
    "multi-task": lambda r: report.track(r) == "multi-task",
}
"""The cells a column pairs: the paper's two protocols and the multi-task protocol."""


def group(record: CellRecord) -> str:
    """A row of the table: the replacement tool, or its family if it is generated."""
    tool = record.cell.replacement_tool
    return family_of(tool) if report.generated(record) else tool


def table(records: Sequence[CellRecord], learner: str, reference: str) -> list[str]:
    """The Markdown table of ``learner`` minus ``reference``, per replacement tool."""
    records = unique_cells(list(records))[0]
    kinds = [kind for kind, keep in KINDS.items() if any(keep(r) for r in records)]
    tools = sorted({group(r) for r in records})
    resample = "seeds" if len({r.cell.seed for r in records}) > 1 else "cells"
    lines = [
        f"| {learner} − {reference} | " + " | ".join(kinds) + " |",
        "|---" * (len(kinds) + 1) + "|",
    ]
    for tool in [*tools, "all"]:
        chosen = [r for r in records if tool in ("all", group(r))]
        row = []
        for kind in kinds:
            # paired_difference pairs within-task cells when told ``within``; the multi-task
            # cells are never within-task.
            subset = [r for r in chosen if KINDS[kind](r)]
            difference = paired_difference(
                subset, learner, reference, kind == "within-task", resample
            )
            row.append("–" if difference is None else str(difference))
        lines.append(f"| {tool} | " + " | ".join(row) + " |")
    return lines


def main(argv: Sequence[str] | None = None) -> None:
    """Print the table for a results directory."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", type=Path, help="a finished grid run's --out directory")
    parser.add_argument("--learner", required=True, help="the learner compared")
    parser.add_argument("--reference", default="rigid-offset", help="default: rigid-offset")
    args = parser.parse_args(argv)
    if not (args.results / CONFIG_FILE).is_file():
        parser.error(f"{args.results} holds no run ({CONFIG_FILE} is missing)")
    config, records = read_run(args.results)
    learners = {r.cell.learner for r in records}
    for name in (args.learner, args.reference):
        if name not in learners:
            parser.error(f"the run has no cells of {name!r}; it ran {', '.join(sorted(learners))}")
    lines = header(config["command"], config["versions"], config["commit"])
    lines += [
        f"Per cell, {args.learner}'s performance minus {args.reference}'s on the same cell, "
        f"averaged [bootstrap 95% interval, resampling seeds; with one seed, cells].",
        "",
        *table(records, args.learner, args.reference),
    ]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
