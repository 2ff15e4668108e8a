"""Best-fit against the paper's within-task figures, from a grid's ``cells.jsonl``.

Run ``python -m tooltransfer_env.benchmarks.studies.model_choice [--explain] RESULTS_DIR [...]``
after ``tooltransfer-bench --protocol within --out RESULTS_DIR``.  For the within-task cells
that ran ``linear``, ``rotation`` and ``best-fit`` it prints, beside the paper's Sec. 5.4.1:

* best-fit's mean performance per replacement tool (paper: 0.863 brush, 0.765 mug);
* the share of cells where the better of the two models reaches ≥ 85 % (paper: 83 %);
* how often best-fit picks the better model (paper: 72 %; cells where both models score the
  same count as picked), read from best-fit's ``diagnostics["model"]``;
* per cell: the model chosen, its inliers, both Δ, both models' scores, the transform
  error, where best-fit's plan put the tooltip (at the corrected keyframes and at its worst,
  the records' ``tooltip_error_*``), and the Cramér-Rao bound of a centre of rotation from
  the matrix's corrected rows under the teacher's noise (read from ``corrections/``; the
  rotational model's Sec. 4.3 assumes the rows revolve about the tooltip);
* for every cell where best-fit or the rotational model falls short of 85 %, why: which
  model failed and how (with the centre bound for the rotational one), and where best-fit's
  tooltip went wrong - at the corrected keyframes, or only elsewhere on the plan, which
  Eq. 4's world-frame t̂ allows (it is right only at the corrected keyframes' orientation).
  With ``--explain`` it re-runs each such best-fit cell in the simulated world with the
  learned transform on one kind of stretch only (:mod:`.shortfall`) and says which breaks it.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tooltransfer_env.baselines.rows import corrected_rows
from tooltransfer_env.benchmarks.grid import paper as paper_figures
from tooltransfer_env.benchmarks.grid import storage
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.studies.shortfall import SplitExecution, split_execution
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.structure import fixed_point_centre_bound
from tooltransfer_env.corrections.teachers import TEACHER_PROFILES
from tooltransfer_env.tasks.base import SUCCESS_THRESHOLD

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
    tooltip_keyframes_mm: float | None = None
    """Best-fit's largest tooltip error at the constrained keyframes (mm)."""
    tooltip_max_mm: float | None = None
    """Its largest tooltip error over the plan (mm), at ``tooltip_max_at_s``."""
    tooltip_max_at_s: float | None = None
    rotation_failure: str | None = None
    """Why the rotational model did not fit (None if it did)."""
    centre_bound_mm: float | None = None
    """Cramér-Rao bound (RMS, mm) of a centre from the corrected rows (None: not known)."""
    split: SplitExecution | None = None
    """Best-fit's plan re-run with its transform on one stretch only (``--explain``)."""

    @property
    def picked_better(self) -> bool:
        """Whether best-fit chose a model that scores at least as well as the other one."""
        if self.linear == self.rotation:
            return True
        better = "linear" if self.linear > self.rotation else "rotation"
        return self.chosen == better

    @property
    def why(self) -> str:
        """Why best-fit or the rotational model fell short of 85 % (empty if neither did)."""
        reasons = []
        if self.rotation < SUCCESS_THRESHOLD:
            if self.rotation_failure is not None:
                text = f"rotation: {self.rotation_failure}"
            else:
                text = "rotation: fitted, but its transform fell short"
            if self.centre_bound_mm is not None:
                text += (
                    f"; no estimate from these rows places the centre closer than "
                    f"{self.centre_bound_mm:.0f} mm RMS (Sec. 4.3 assumes rows revolving "
                    "about the tooltip)"
                )
            reasons.append(text)
        if self.best_fit < SUCCESS_THRESHOLD:
            text = f"best-fit ({self.chosen}): {self._tooltip_reason()}"
            if self.split is not None:
                text += f"; {self.split.reason}"
            reasons.append(text)
        return "; ".join(reasons)

    def _tooltip_reason(self) -> str:
        if self.tooltip_max_mm is None:
            return "no tooltip record"
        if self.tooltip_keyframes_mm is None:
            return f"tooltip up to {self.tooltip_max_mm:.0f} mm off"
        return (
            f"tooltip {self.tooltip_keyframes_mm:.0f} mm off at the corrected keyframes, up to "
            f"{self.tooltip_max_mm:.0f} mm elsewhere on the plan (worst at t = "
            f"{self.tooltip_max_at_s:.1f} s)"
        )


def read_cells(directories: Sequence[Path], explain: bool = False) -> list[ChoiceCell]:
    """Within-task cells with all three paper learners, one per (cell, seed).

    With ``explain``, best-fit cells below 85 % whose matrix was saved are re-run
    (:func:`~tooltransfer_env.benchmarks.studies.shortfall.split_execution`).
    """
    records: dict[str, dict[str, CellRecord]] = defaultdict(dict)
    for directory in directories:
        for record in storage.unique_cells(storage.read_cells(directory))[0]:
            cell = record.cell
            if record.ok and cell.within and cell.learner in MODELS:
                unit = record.key.rsplit("/", 2)[0] + "/" + str(cell.seed)
                records[f"{directory}:{unit}"][cell.learner] = record
    cells = []
    for key, by_learner in sorted(records.items()):
        if set(by_learner) != set(MODELS):
            continue
        best = by_learner["best-fit"]
        outcome = best.outcome
        directory = Path(key.split(":", 1)[0])
        matrix = _saved_matrix(directory, best)
        split = None
        if explain and matrix is not None and outcome.performance < SUCCESS_THRESHOLD:
            split = split_execution(best, matrix, _randomized(directory))
        cells.append(
            ChoiceCell(
                key,
                best.cell.replacement_tool,
                by_learner["linear"].outcome.performance,
                by_learner["rotation"].outcome.performance,
                outcome.performance,
                outcome.diagnostics.model,
                outcome.diagnostics.inliers,
                outcome.diagnostics.delta("linear"),
                outcome.diagnostics.delta("rotation"),
                outcome.transform_error_mm,
                outcome.transform_error_deg,
                outcome.tooltip_error_keyframes_mm,
                outcome.tooltip_error_max_mm,
                outcome.tooltip_error_max_at_s,
                outcome.diagnostics.failure("rotation"),
                _centre_bound(matrix, best),
                split,
            )
        )
    return cells


def _randomized(directory: Path) -> bool:
    """Whether the grid in ``directory`` randomized its scenes (its ``config.json``)."""
    config = directory / "config.json"
    return bool(json.loads(config.read_text()).get("randomize", True)) if config.is_file() else True


def _saved_matrix(directory: Path, record: CellRecord) -> CorrectionMatrix | None:
    """The correction matrix the grid saved for ``record``'s unit, if it is there."""
    path = storage.corrections_file(directory, record.cell.matrix_file)
    return CorrectionMatrix.load(path) if path.is_file() else None


def _centre_bound(matrix: CorrectionMatrix | None, record: CellRecord) -> float | None:
    """The centre bound of the record's saved matrix under its teacher profile's noise."""
    settings = None if record.setup is None else TEACHER_PROFILES.get(record.setup.teacher)
    if settings is None or matrix is None:
        return None
    rows, _ = corrected_rows(matrix)
    bound = fixed_point_centre_bound(
        matrix.original[rows],
        matrix.corrected[rows],
        settings.position_sigma,
        settings.rotation_sigma,
    )
    return None if bound != bound else bound  # NaN: fewer than 3 rows


def summary(cells: Sequence[ChoiceCell]) -> str:
    """The Markdown comparison with the paper, then one line per cell."""
    lines = ["| figure | ours | paper |", "|---|---|---|"]
    for tool in sorted({cell.replacement_tool for cell in cells}):
        mine = [cell.best_fit for cell in cells if cell.replacement_tool == tool]
        paper = paper_figures.MEANS["within"].get(tool, {}).get("best-fit")
        lines.append(
            f"| best-fit mean, {tool} (n={len(mine)}) | {sum(mine) / len(mine):.3f} "
            f"| {paper if paper is not None else '-'} |"
        )
    share = sum(max(cell.linear, cell.rotation) >= 0.85 for cell in cells) / len(cells)
    picks = sum(cell.picked_better for cell in cells) / len(cells)
    lines += [
        f"| better model ≥ 85 % (n={len(cells)}) | {share:.0%} "
        f"| {paper_figures.SHARE_EITHER_MODEL_85:.0%} |",
        f"| best-fit picks the better model | {picks:.0%} "
        f"| {paper_figures.BEST_FIT_PICKS_BETTER:.0%} |",
        "",
        "| cell | linear | rotation | best-fit | chosen | inliers | Δ_linear | Δ_rotation "
        "| error mm / ° | tooltip mm: keyframes / worst (s) | centre bound mm |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in cells:
        error = "-" if cell.error_mm is None else f"{cell.error_mm:.0f} / {cell.error_deg:.0f}"
        tooltip = "-"
        if cell.tooltip_max_mm is not None:
            tooltip = (
                f"{_number(cell.tooltip_keyframes_mm, 0)} / {cell.tooltip_max_mm:.0f} "
                f"({cell.tooltip_max_at_s:.1f})"
            )
        lines.append(
            f"| {cell.key.split(':', 1)[1]} | {cell.linear:.2f} | {cell.rotation:.2f} "
            f"| {cell.best_fit:.2f} | {cell.chosen}{'' if cell.picked_better else ' ✗'} "
            f"| {cell.inliers} | {_number(cell.delta_linear)} | {_number(cell.delta_rotation)} "
            f"| {error} | {tooltip} | {_number(cell.centre_bound_mm, 0)} |"
        )
    short = [cell for cell in cells if cell.why]
    if short:
        lines += ["", f"Why {len(short)} of {len(cells)} cells fall short of 85 %:", ""]
        lines += [f"- {cell.key.split(':', 1)[1]}: {cell.why}" for cell in short]
    return "\n".join(lines)


def _number(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def main(argv: Sequence[str] | None = None) -> None:
    """Print the comparison for the result directories given."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("directories", nargs="+", type=Path, help="grid --out directories")
    parser.add_argument(
        "--explain",
        action="store_true",
        help="re-run each best-fit cell below 85 %% with its transform on one stretch only",
    )
    parser.add_argument(
        "--figures-only",
        action="store_true",
        help="print the comparison with the paper's figures, without the table of cells",
    )
    args = parser.parse_args(argv)
    missing = [str(d) for d in args.directories if not (d / storage.CELLS_FILE).is_file()]
    if missing:
        parser.error(f"no {storage.CELLS_FILE} in {', '.join(missing)}")
    cells = read_cells(args.directories, explain=args.explain)
    if not cells:
        parser.error("no within-task cell ran linear, rotation and best-fit")
    text = summary(cells)
    print(text.split("\n\n")[0] if args.figures_only else text)


if __name__ == "__main__":
    main()
