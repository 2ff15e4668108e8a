"""Best-fit against the paper's within-task figures, from a grid's ``cells.jsonl``.

Run ``python -m tooltransfer_env.benchmarks.model_choice RESULTS_DIR [RESULTS_DIR ...]``
after ``tooltransfer-bench --protocol within --out RESULTS_DIR``.  For the within-task cells
that ran ``linear``, ``rotation`` and ``best-fit`` it prints, beside the paper's Sec. 5.4.1:

* best-fit's mean performance per replacement tool (paper: 0.863 brush, 0.765 mug);
* the share of cells where the better of the two models reaches ≥ 85 % (paper: 83 %);
* how often best-fit picks the better model (paper: 72 %; cells where both models score the
  same count as picked), read from best-fit's ``diagnostics["model"]``;
* per cell: the model chosen, its inliers, both Δ, both models' scores and the transform
  error, so a cell that falls short can be explained.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

PAPER_BEST_FIT_MEAN = {"scrub-brush": 0.863, "mug": 0.765}
PAPER_SHARE_85 = 0.83
PAPER_PICKS_BETTER = 0.72
MODELS = ("linear", "rotation", "best-fit")


@dataclass(frozen=True)
class ChoiceCell:
    """One within-task cell seen by the three paper learners."""

    key: str
    replacement_tool: str
    linear: float
    rotation: float
    best_fit: float
    chosen: str
    """best-fit's model: ``linear``, ``rotation`` or ``identity``."""
    inliers: int
    delta_linear: float | None
    delta_rotation: float | None
    error_mm: float | None
    error_deg: float | None

    @property
    def picked_better(self) -> bool:
        """Whether best-fit chose a model that scores at least as well as the other one."""
        if self.linear == self.rotation:
            return True
        better = "linear" if self.linear > self.rotation else "rotation"
        return self.chosen == better


def read_cells(directories: Sequence[Path]) -> list[ChoiceCell]:
    """Within-task cells with all three paper learners, one per (cell, seed)."""
    records: dict[str, dict[str, dict]] = defaultdict(dict)
    for directory in directories:
        path = Path(directory) / "cells.jsonl"
        with path.open(encoding="utf-8") as lines:
            for number, line in enumerate(lines, 1):
                try:
                    record = json.loads(line)
                except json.JSONDecodeError as error:
                    raise ValueError(f"{path}:{number}: not a JSON line ({error})") from error
                if record.get("within") and record.get("learner") in MODELS:
                    unit = record["key"].rsplit("/", 2)[0] + "/" + str(record["seed"])
                    records[f"{directory}:{unit}"][record["learner"]] = record
    cells = []
    for key, by_learner in sorted(records.items()):
        if set(by_learner) != set(MODELS):
            continue
        best = by_learner["best-fit"]
        diagnostics = best.get("diagnostics") or {}
        cells.append(
            ChoiceCell(
                key,
                best["replacement_tool"],
                by_learner["linear"]["performance"],
                by_learner["rotation"]["performance"],
                best["performance"],
                diagnostics.get("model", "identity"),
                len(diagnostics.get("inliers") or []),
                diagnostics.get("delta_linear"),
                diagnostics.get("delta_rotation"),
                best.get("transform_error_mm"),
                best.get("transform_error_deg"),
            )
        )
    return cells


def summary(cells: Sequence[ChoiceCell]) -> str:
    """The Markdown comparison with the paper, then one line per cell."""
    lines = ["| figure | ours | paper |", "|---|---|---|"]
    for tool in sorted({cell.replacement_tool for cell in cells}):
        mine = [cell.best_fit for cell in cells if cell.replacement_tool == tool]
        paper = PAPER_BEST_FIT_MEAN.get(tool)
        lines.append(
            f"| best-fit mean, {tool} (n={len(mine)}) | {sum(mine) / len(mine):.3f} "
            f"| {paper if paper is not None else '-'} |"
        )
    share = sum(max(cell.linear, cell.rotation) >= 0.85 for cell in cells) / len(cells)
    picks = sum(cell.picked_better for cell in cells) / len(cells)
    lines += [
        f"| better model ≥ 85 % (n={len(cells)}) | {share:.0%} | {PAPER_SHARE_85:.0%} |",
        f"| best-fit picks the better model | {picks:.0%} | {PAPER_PICKS_BETTER:.0%} |",
        "",
        "| cell | linear | rotation | best-fit | chosen | inliers | Δ_linear | Δ_rotation "
        "| error mm / ° |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in cells:
        error = "-" if cell.error_mm is None else f"{cell.error_mm:.0f} / {cell.error_deg:.0f}"
        lines.append(
            f"| {cell.key.split(':', 1)[1]} | {cell.linear:.2f} | {cell.rotation:.2f} "
            f"| {cell.best_fit:.2f} | {cell.chosen}{'' if cell.picked_better else ' ✗'} "
            f"| {cell.inliers} | {_number(cell.delta_linear)} | {_number(cell.delta_rotation)} "
            f"| {error} |"
        )
    return "\n".join(lines)


def _number(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"


def main(argv: Sequence[str] | None = None) -> None:
    """Print the comparison for the result directories given."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("directories", nargs="+", type=Path, help="grid --out directories")
    args = parser.parse_args(argv)
    missing = [str(d) for d in args.directories if not (d / "cells.jsonl").is_file()]
    if missing:
        parser.error(f"no cells.jsonl in {', '.join(missing)}")
    cells = read_cells(args.directories)
    if not cells:
        parser.error("no within-task cell ran linear, rotation and best-fit")
    print(summary(cells))


if __name__ == "__main__":
    main()
