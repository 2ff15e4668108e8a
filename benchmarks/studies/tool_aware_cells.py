"""Where a learner that sees the tools beats or loses to `rigid-offset` across tasks, cell by cell.

Run ``python -m tooltransfer_env.benchmarks.studies.tool_aware_cells RESULTS_DIR`` after a grid that
ran both learners across tasks (``--learner part-matching`` for another learner than
``tool-aware``).  It prints one Markdown row for the tooltip-similar cells, one for the rest,
then one per (replacement tool, source tool, correction task → demo task), the largest mean
difference first: both learners' mean performance, how many cells the learner did better or
worse by more than 0.05, the median distance from the working point it chose
(``diagnostics["chosen_point"]``, TCP frame) to the true tooltip of the demo task, and both
median transform errors.  The analysis reads the true tooltips; the learner does not.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tooltransfer_env import tools
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.grid.storage import CELLS_FILE, read_cells, unique_cells

DEFAULT_LEARNER = "tool-aware"
REFERENCE = "rigid-offset"
MARGIN = 0.05
"""A cell counts as better or worse when the two performances differ by more than this."""


@dataclass(frozen=True)
class PairedCell:
    """One across-task cell as both learners saw it."""

    replacement: str
    source: str
    correction_task: str
    demo_task: str
    similar: bool
    learner: CellRecord
    rigid_offset: CellRecord


def paired_cells(directory: Path, learner: str = DEFAULT_LEARNER) -> list[PairedCell]:
    """The across-task cells in ``directory``'s ``cells.jsonl`` that both learners ran."""
    by_cell: dict[str, dict[str, CellRecord]] = defaultdict(dict)
    for record in unique_cells(read_cells(directory))[0]:
        if record.within or record.cell.learner not in (learner, REFERENCE) or not record.ok:
            continue
        cell = record.key.rsplit("/", 2)[0] + "/" + str(record.cell.seed)
        by_cell[cell][record.cell.learner] = record
    return [
        PairedCell(
            pair[learner].cell.replacement_tool,
            pair[learner].cell.source_tool,
            pair[learner].cell.correction_task,
            pair[learner].cell.demo_task,
            pair[learner].setup is not None and pair[learner].setup.tooltip_similar,
            pair[learner],
            pair[REFERENCE],
        )
        for pair in by_cell.values()
        if len(pair) == 2
    ]


def chosen_point_error_mm(record: CellRecord) -> float:
    """Distance (mm) from the learner's chosen working point to the demo task's tooltip."""
    point = record.outcome.diagnostics.chosen_point
    if point is None:
        return float("nan")
    cell = record.cell
    tooltip = tools.get(cell.replacement_tool).tooltip_in_tcp(cell.demo_task)[:3]
    return 1e3 * float(np.linalg.norm(point - tooltip))


def row(name: str, cells: Sequence[PairedCell]) -> str:
    """One Markdown row for ``cells``."""
    ours = np.array([c.learner.outcome.performance for c in cells])
    theirs = np.array([c.rigid_offset.outcome.performance for c in cells])
    difference = ours - theirs
    chosen = np.nanmedian([chosen_point_error_mm(c.learner) for c in cells])
    errors = [
        np.median([getattr(c, f).outcome.transform_error_mm for c in cells])
        for f in ("learner", "rigid_offset")
    ]
    return (
        f"| {name} | {len(cells)} | {ours.mean():.3f} | {theirs.mean():.3f} "
        f"| {(difference > MARGIN).sum()} / {(difference < -MARGIN).sum()} | {chosen:.0f} mm "
        f"| {errors[0]:.0f} / {errors[1]:.0f} mm |"
    )


def table(cells: Sequence[PairedCell], learner: str = DEFAULT_LEARNER) -> str:
    """The Markdown table: similar, not similar, then each pair by its mean difference."""
    lines = [
        f"| across-task cells | n | {learner} | rigid-offset | better / worse (±0.05) "
        "| chosen point to true tooltip | transform error / rigid-offset's |",
        "|---|---|---|---|---|---|---|",
        row("tooltip-similar", [c for c in cells if c.similar]),
        row("not similar", [c for c in cells if not c.similar]),
    ]
    groups: dict[tuple[str, str, str, str], list[PairedCell]] = defaultdict(list)
    for cell in cells:
        key = (cell.replacement, cell.source, cell.correction_task, cell.demo_task)
        groups[key].append(cell)

    def gap(item: tuple[tuple[str, str, str, str], list[PairedCell]]) -> float:
        group = item[1]
        ours = [c.learner.outcome.performance for c in group]
        return -abs(np.mean(ours) - np.mean([c.rigid_offset.outcome.performance for c in group]))

    for (replacement, source, first, second), group in sorted(groups.items(), key=gap):
        lines.append(row(f"{source} → {replacement}, {first}→{second}", group))
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Print the table for a results directory."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("directory", type=Path, help="a grid --out directory")
    parser.add_argument(
        "--learner",
        default=DEFAULT_LEARNER,
        help=f"the learner compared with rigid-offset (default: {DEFAULT_LEARNER})",
    )
    args = parser.parse_args(argv)
    if not (args.directory / CELLS_FILE).is_file():
        parser.error(f"no {CELLS_FILE} in {args.directory}")
    cells = paired_cells(args.directory, args.learner)
    if not cells:
        ran = sorted({r.cell.learner for r in unique_cells(read_cells(args.directory))[0]})
        parser.error(
            f"no across-task cell ran both {args.learner} and {REFERENCE}; "
            f"the learners in {args.directory}: {', '.join(ran) or 'none'}"
        )
    print(table(cells, args.learner))


if __name__ == "__main__":
    main()
