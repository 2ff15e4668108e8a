"""Learners against a teacher parameter, and each learner's paired difference from a reference.

``tooltransfer-bench --vary noise=0,3,10,20`` runs the grid once per level of one teacher
parameter (:data:`~tooltransfer_env.corrections.teachers.TEACHER_AXES`), each level in its own
results directory ``OUT/<axis>=<level>/``, and then :func:`write_curves` draws, per learner and
protocol (within-task, across-task):

* performance against the level, with a 95 % bootstrap interval over seeds;
* the continuous measures the same way: the learned-vs-true transform error (mm and °) and
  the tooltip's error at the corrected keyframes (mm);
* the lowest level at which the learner's mean falls below :data:`SUCCESS_THRESHOLD`;
* the paired difference from a reference learner (default ``best-fit``): per cell, the
  learner's performance minus the reference's on the same cell, averaged, with a bootstrap
  interval over seeds.  "Is mine better than best-fit on the same cells?" is this number.

Intervals resample **seeds**: a seed's cells share the teacher's draws and the scene's layout,
so they are not independent (:mod:`~tooltransfer_env.benchmarks.grid.intervals`).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tooltransfer_env.benchmarks.grid import intervals
from tooltransfer_env.benchmarks.grid.intervals import Interval, bootstrap_mean
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.grid.storage import read_run, unique_cells
from tooltransfer_env.provenance import header
from tooltransfer_env.tasks.base import SUCCESS_THRESHOLD

DEFAULT_REFERENCE = "best-fit"
"""The learner paired differences are taken from unless ``--reference`` says otherwise."""
MEASURES = {
    "performance": "performance",
    "transform_error_mm": "transform error (mm)",
    "transform_error_deg": "transform error (°)",
    "tooltip_error_keyframes_mm": "tooltip error at corrected keyframes (mm)",
}
"""What the curves show, by field of the records' :class:`~.records.Outcome`."""
PROTOCOLS = {True: "within-task", False: "across-task"}


def level_directory(out: Path, axis: str, level: float) -> Path:
    """Where a level's grid is written: ``OUT/<axis>=<level>``."""
    return Path(out) / f"{axis}={level:g}"


def _value(record: CellRecord, measure: str) -> float | None:
    if record.outcome is None:
        return 0.0 if measure == "performance" else None
    return getattr(record.outcome, measure)


def _interval(values: list[float], seeds: list[int]) -> Interval | None:
    if not values:
        return None
    rng = np.random.default_rng(intervals.SEED)
    return bootstrap_mean(values, rng, clusters=seeds)


def measure_interval(
    records: Sequence[CellRecord], learner: str, within: bool, measure: str
) -> Interval | None:
    """Mean of ``measure`` over a learner's cells of one protocol, interval over seeds."""
    pairs = [
        (value, r.cell.seed)
        for r in sorted(records, key=lambda r: r.key)
        if r.cell.learner == learner and r.within == within
        for value in [_value(r, measure)]
        if value is not None
    ]
    return _interval([v for v, _ in pairs], [s for _, s in pairs])


def paired_difference(
    records: Sequence[CellRecord],
    learner: str,
    reference: str,
    within: bool,
    resample: str = "seeds",
) -> Interval | None:
    """Mean per-cell performance of ``learner`` minus ``reference``'s, with its interval.

    Cells are paired by everything but the learner (task, tools, correction task, seed);
    a cell either learner lacks is left out.  The interval resamples ``"seeds"`` (each with
    all its cells) or, for a single seed, ``"cells"``.
    """
    by_cell: dict[tuple, dict[str, CellRecord]] = defaultdict(dict)
    for r in records:
        if r.within == within:
            cell = (r.cell.demo_task, r.cell.source_tool, r.cell.correction_task)
            by_cell[(*cell, r.cell.replacement_tool, r.cell.seed)][r.cell.learner] = r
    pairs = [
        (
            _value(both[learner], "performance") - _value(both[reference], "performance"),
            key[-1] if resample == "seeds" else index,
        )
        for index, (key, both) in enumerate(sorted(by_cell.items()))
        if learner in both and reference in both
    ]
    return _interval([d for d, _ in pairs], [s for _, s in pairs])


@dataclass(frozen=True)
class Curves:
    """Every learner's measures at every level of one teacher axis."""

    axis: str
    levels: tuple[float, ...]
    learners: tuple[str, ...]
    reference: str
    records: dict[float, list[CellRecord]]
    config: dict[str, Any]
    """The first level's configuration (every level's holds the same versions and commit)."""

    def measure(self, level: float, learner: str, within: bool, measure: str) -> Interval | None:
        """One point of a curve."""
        return measure_interval(self.records[level], learner, within, measure)

    def difference(self, level: float, learner: str, within: bool) -> Interval | None:
        """A learner's paired difference from the reference at one level."""
        return paired_difference(self.records[level], learner, self.reference, within)

    def falls_below(self, learner: str, within: bool) -> float | None:
        """The lowest level at which the learner's mean performance is below the threshold."""
        for level in self.levels:
            point = self.measure(level, learner, within, "performance")
            if point is not None and point.mean < SUCCESS_THRESHOLD:
                return level
        return None


def read_records(directory: Path) -> tuple[dict[str, Any], list[CellRecord]]:
    """A finished level's configuration and records (first of each cell key, sorted by key)."""
    config, records = read_run(directory)
    return config, unique_cells(records)[0]


def load_curves(out: Path, axis: str, levels: Sequence[float], reference: str) -> Curves:
    """The curves of a ``--vary`` run in ``out``."""
    runs = {level: read_records(level_directory(out, axis, level)) for level in levels}
    records = {level: run[1] for level, run in runs.items()}
    config = runs[levels[0]][0]
    found = {r.cell.learner for rs in records.values() for r in rs}
    learners = tuple(name for name in config["learners"] if name in found)  # the run's order
    return Curves(axis, tuple(levels), learners, reference, records, config)


def _cell(point: Interval | None, digits: int = 3) -> str:
    if point is None:
        return "–"
    return f"{point.mean:.{digits}f} [{point.low:.{digits}f}, {point.high:.{digits}f}]"


def markdown(curves: Curves, unit: str, command: str | None = None) -> str:
    """The curves as Markdown tables: one per protocol and measure, then paired differences.

    With the ``--vary`` ``command`` that ran them, the page opens with it, the versions and
    the commit.
    """
    columns = "| learner | " + " | ".join(f"{level:g} {unit}" for level in curves.levels) + " |"
    rule = "|---" * (len(curves.levels) + 1) + "|"
    lines = [f"# Learners against teacher {curves.axis}", ""]
    if command:
        lines += header(command, curves.config["versions"], curves.config["commit"])
    lines += [
        f"Means [bootstrap {intervals.LEVEL:.0%} interval, resampling seeds]. Level: "
        f"teacher {curves.axis} in {unit}.",
        "",
    ]
    for within, protocol in PROTOCOLS.items():
        for measure, title in MEASURES.items():
            lines += [f"## {protocol}: {title}", "", columns, rule]
            for learner in curves.learners:
                points = [curves.measure(lv, learner, within, measure) for lv in curves.levels]
                if all(point is None for point in points):
                    continue
                digits = 3 if measure == "performance" else 1
                lines.append(
                    f"| {learner} | " + " | ".join(_cell(p, digits) for p in points) + " |"
                )
            lines.append("")
        lines += [
            f"## {protocol}: paired difference from {curves.reference}",
            "",
            f"Per cell, the learner's performance minus {curves.reference}'s on the same cell.",
            "",
            columns,
            rule,
        ]
        for learner in curves.learners:
            if learner == curves.reference:
                continue
            points = [curves.difference(level, learner, within) for level in curves.levels]
            lines.append(f"| {learner} | " + " | ".join(_cell(p) for p in points) + " |")
        lines += ["", f"## {protocol}: lowest level below {SUCCESS_THRESHOLD:.0%}", ""]
        lines += ["| learner | level |", "|---|---|"]
        for learner in curves.learners:
            level = curves.falls_below(learner, within)
            shown = "none of the levels" if level is None else f"{level:g} {unit}"
            lines.append(f"| {learner} | {shown} |")
        lines.append("")
    return "\n".join(lines)


def plot(curves: Curves, unit: str, path: Path) -> None:
    """Per protocol, performance, transform error and paired difference against the level."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = ("performance", "transform_error_mm", "difference")
    figure, axes = plt.subplots(2, len(panels), figsize=(4.2 * len(panels), 7.0), squeeze=False)
    levels = np.array(curves.levels, dtype=float)
    for row, (within, protocol) in enumerate(PROTOCOLS.items()):
        for ax, panel in zip(axes[row], panels, strict=True):
            for index, learner in enumerate(curves.learners):
                if panel == "difference":
                    if learner == curves.reference:
                        continue
                    points = [curves.difference(lv, learner, within) for lv in curves.levels]
                else:
                    points = [curves.measure(lv, learner, within, panel) for lv in curves.levels]
                shown = [(lv, p) for lv, p in zip(levels, points, strict=True) if p is not None]
                if not shown:
                    continue
                x = np.array([lv for lv, _ in shown])
                mean = np.array([p.mean for _, p in shown])
                low = np.array([p.low for _, p in shown])
                high = np.array([p.high for _, p in shown])
                color = f"C{index % 10}"  # one colour per learner in every panel
                ax.plot(x, mean, "o-", ms=3, color=color, label=learner)
                ax.fill_between(x, low, high, color=color, alpha=0.15)
            if panel == "performance":
                ax.axhline(SUCCESS_THRESHOLD, color="grey", lw=0.8, ls=":")
                ax.set_ylim(-0.05, 1.05)
                ax.set_ylabel("performance")
            elif panel == "difference":
                ax.axhline(0.0, color="grey", lw=0.8)
                ax.set_ylabel(f"performance − {curves.reference}")
            else:
                ax.set_yscale("symlog", linthresh=10.0)
                ax.set_ylabel("transform error (mm)")
            ax.set_xlabel(f"teacher {curves.axis} ({unit})")
            ax.set_title(protocol, fontsize=9)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=6)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def write_curves(
    out: Path, axis: str, levels: Sequence[float], unit: str, reference: str, command: str
) -> Path:
    """Write ``OUT/curves.md`` and ``OUT/curves.png`` from the levels' grids; return the .md.

    ``command`` is the ``--vary`` command that ran them; the versions and commit are the
    first level's (every level's configuration holds the same ones).
    """
    curves = load_curves(out, axis, levels, reference)
    path = Path(out) / "curves.md"
    path.write_text(markdown(curves, unit, command) + "\n")
    plot(curves, unit, Path(out) / "curves.png")
    return path
