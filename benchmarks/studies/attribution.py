"""Who did the work in a grid's successful cells: the tool, its working face, or the robot.

``python -m tooltransfer_env.benchmarks.studies.attribution results/grid`` reads the records of
a grid run and prints, per task, how many learner cells reached the paper's 85 % and, of
those, in how many the tool made most of the contact on the task's objects
(``tool_contact_share >= 0.5``) and how many count as a success of the environments
(``-v1`` and later: the tool's working face did most of the work). ``ground-truth`` is left
out: it is the upper bound, not a learner.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.grid.storage import CONFIG_FILE, read_run, unique_cells
from tooltransfer_env.provenance import command_line, header
from tooltransfer_env.tasks.base import SUCCESS_THRESHOLD, WORKING_SHARE_THRESHOLD

LEFT_OUT = ("ground-truth",)


def table(records: Sequence[CellRecord]) -> str:
    """Markdown: per task, cells at 85 %, of them the tool's and the working face's."""
    lines = [
        f"| task | cells ≥ {SUCCESS_THRESHOLD:.0%} | tool made most of the contact | "
        "env success (the working face did most of the work) |",
        "|---|---:|---:|---:|",
    ]
    for task in sorted({r.cell.demo_task for r in records}):
        done = [
            r.outcome
            for r in records
            if r.cell.demo_task == task
            and r.outcome is not None
            and r.cell.learner not in LEFT_OUT
            and r.outcome.performance >= SUCCESS_THRESHOLD
        ]
        tool = sum((o.tool_contact_share or 0.0) >= WORKING_SHARE_THRESHOLD for o in done)
        success = sum(o.success for o in done)
        lines.append(f"| {task} | {len(done)} | {tool} | {success} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="a grid run's --out directory")
    args = parser.parse_args(argv)
    if not (args.results / CONFIG_FILE).is_file():
        parser.error(f"{args.results} holds no run ({CONFIG_FILE} is missing)")
    config, records = read_run(args.results)
    command = f"{config['command']}`, then `{command_line(__spec__.name, argv)}"
    print("\n".join(header(command, config["versions"], config["commit"])))
    print(table(unique_cells(records)[0]))


if __name__ == "__main__":
    main()
