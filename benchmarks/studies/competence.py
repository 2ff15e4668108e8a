"""Competence and correction structure of a teacher over the 18 within-task cells.

``python -m tooltransfer_env.benchmarks.studies.competence --seeds 0,1,2,3,4 --out /tmp/competence``
collects one correction matrix per (task, source tool, replacement tool, seed) from the teacher
(default: the benchmark's default teacher), scores the plan through its confirmed poses
(:mod:`tooltransfer_env.corrections.competence`), measures the matrix's structure
(:mod:`tooltransfer_env.corrections.structure`) and prints two markdown tables: performance per
cell and seed, and the structure of each task's constrained rows - with, for a teacher
profile, the fixed-point residual its Eq. 3 noise alone would leave on the same rows.  The
matrices are saved under ``--out`` as the grid names them
(``<task>_<source>_<replacement>_seed<seed>.npz``) for the correction figure
(:mod:`tooltransfer_env.benchmarks.studies.correction_figure`).
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from tooltransfer_env import tools
from tooltransfer_env.benchmarks.grid.intervals import SEED, bootstrap_mean
from tooltransfer_env.corrections import matrix_file_name
from tooltransfer_env.corrections.competence import competence
from tooltransfer_env.corrections.structure import (
    ConstraintStructure,
    constraint_rows,
    correction_structure,
    fixed_point_noise_floor,
)
from tooltransfer_env.corrections.teachers import (
    DEFAULT_TEACHER,
    TEACHER_PROFILES,
    load_teacher,
    teacher_settings,
)
from tooltransfer_env.selection import FIVE_SEEDS, add_cell_options, cell_selection
from tooltransfer_env.tasks import TASKS
from tooltransfer_env.tasks.base import SUCCESS_THRESHOLD

TASK_CONSTRAINT = {"hook": "orientation", "sweep": "position", "hammer": "position"}
"""The constraint type of each task's constrained keyframes (its waypoints' labels)."""


@dataclass(frozen=True)
class CellResult:
    """One cell and seed: the confirmed plan's performance and the matrix's structure."""

    task: str
    source_tool: str
    replacement_tool: str
    seed: int
    performance: float
    structure: ConstraintStructure
    noise_floor_mm: float
    """The fixed-point residual the teacher's noise alone leaves on these rows (NaN unless
    the teacher is a profile, whose noise is known)."""


def within_task_cells(task_names: Sequence[str] = TASKS) -> list[tuple[str, str, str]]:
    """The 18 (task, source tool, replacement tool) cells, or those of ``task_names``."""
    return list(itertools.product(task_names, tools.SOURCE_TOOLS, tools.REPLACEMENT_TOOLS))


def run_cell(task: str, source: str, replacement: str, seed: int, teacher: str, out: Path | None):
    """Collect, score and measure one cell (one core)."""
    with threadpool_limits(limits=1):
        result = competence(task, source, replacement, seed, teacher)
    if out is not None:
        result.matrix.save(out / matrix_file_name(task, source, replacement, seed))
    constraint = TASK_CONSTRAINT[task]
    structure = {entry.constraint: entry for entry in correction_structure(result.matrix)}
    floor = float("nan")
    if teacher in TEACHER_PROFILES:
        settings = teacher_settings(teacher)
        rows = constraint_rows(result.matrix, constraint)
        floor = fixed_point_noise_floor(
            result.matrix.original[rows],
            result.matrix.corrected[rows],
            settings.position_sigma,
            settings.rotation_sigma,
        )
    return CellResult(
        task, source, replacement, seed, result.performance, structure[constraint], floor
    )


def cell_line(result: CellResult) -> str:
    """One finished cell as a line of text (printed as the run goes)."""
    entry = result.structure
    return (
        f"{result.task} {result.source_tool} {result.replacement_tool} seed {result.seed}: "
        f"performance {result.performance:.2f}; {entry.constraint} rows: rotation spread "
        f"{entry.rotation_spread_deg:.1f}°, translation spread {entry.translation_spread_mm:.1f}"
        f" mm (orthogonal {entry.orthogonal_spread_mm:.1f}), fixed-point residual "
        f"{entry.fixed_point_residual_mm:.1f} mm (noise alone {result.noise_floor_mm:.1f})"
    )


def competence_table(results: list[CellResult], seeds: list[int]) -> str:
    """Markdown: performance per cell (rows) and seed (columns), cells ≥ 0.85 per seed."""
    by_key = {(r.task, r.source_tool, r.replacement_tool, r.seed): r for r in results}
    cells = [cell for cell in within_task_cells() if (*cell, seeds[0]) in by_key]
    lines = [
        "| task | source | replacement | " + " | ".join(f"seed {s}" for s in seeds) + " |",
        "|---|---|---|" + "---:|" * len(seeds),
    ]
    for cell in cells:
        values = " | ".join(f"{by_key[(*cell, s)].performance:.2f}" for s in seeds)
        lines.append(f"| {' | '.join(cell)} | {values} |")
    passed = [
        sum(by_key[(*cell, s)].performance >= SUCCESS_THRESHOLD for cell in cells) for s in seeds
    ]
    lines.append(
        "| **cells ≥ 0.85** | | | " + " | ".join(f"**{p}/{len(cells)}**" for p in passed) + " |"
    )
    return "\n".join(lines)


def structure_table(results: list[CellResult]) -> str:
    """Markdown: per task, the mean [min, max] structure of its constrained rows.

    The last column is the residual expected from the teacher's noise alone on the same
    rows (:func:`~tooltransfer_env.corrections.structure.fixed_point_noise_floor`).
    """
    columns = (
        ("rotation spread (°)", "rotation_spread_deg"),
        ("translation spread, 1st axis (mm)", "translation_spread_mm"),
        ("orthogonal (mm)", "orthogonal_spread_mm"),
        ("fixed-point residual (mm)", "fixed_point_residual_mm"),
    )
    lines = [
        "| task | rows | matrices | "
        + " | ".join(name for name, _ in columns)
        + " | residual from the noise alone (mm) |",
        "|---|---|---:|" + "---|" * (len(columns) + 1),
    ]
    for task in _tasks_of(results):
        mine = [r for r in results if r.task == task]
        cells = [
            _mean_range(np.array([getattr(r.structure, name) for r in mine])) for _, name in columns
        ]
        cells.append(_mean_range(np.array([r.noise_floor_mm for r in mine])))
        lines.append(f"| {task} | {TASK_CONSTRAINT[task]} | {len(mine)} | {' | '.join(cells)} |")
    return "\n".join(lines)


def structure_intervals_table(results: list[CellResult]) -> str:
    """Markdown: per task, the mean structure with its 95 % bootstrap interval over seeds.

    Seeds are the resampled unit: a seed's cells share the teacher's draws (the oracle seeds
    the teacher from the episode seed alone), so its matrices are not independent of each other.
    """
    columns = (
        ("rotation spread (°)", "rotation_spread_deg"),
        ("translation spread, 1st axis (mm)", "translation_spread_mm"),
        ("fixed-point residual (mm)", "fixed_point_residual_mm"),
    )
    lines = [
        "| task | rows | seeds | " + " | ".join(name for name, _ in columns) + " |",
        "|---|---|---:|" + "---|" * len(columns),
    ]
    for task in _tasks_of(results):
        mine = [r for r in results if r.task == task]
        seeds = [r.seed for r in mine]
        cells = [
            _interval(np.array([getattr(r.structure, name) for r in mine]), seeds)
            for _, name in columns
        ]
        lines.append(
            f"| {task} | {TASK_CONSTRAINT[task]} | {len(set(seeds))} | {' | '.join(cells)} |"
        )
    return "\n".join(lines)


def _tasks_of(results: list[CellResult]) -> list[str]:
    """The tasks that ``results`` hold, in the benchmark's order."""
    return [task for task in TASKS if any(r.task == task for r in results)]


def _interval(values: np.ndarray, seeds: list[int]) -> str:
    """``mean [low, high]`` (95 % interval, seeds resampled) to 0.1, or ``-``."""
    finite = np.isfinite(values)
    if not finite.any():
        return "-"
    interval = bootstrap_mean(
        values[finite], np.random.default_rng(SEED), clusters=np.array(seeds)[finite]
    )
    return f"{interval.mean:.1f} [{interval.low:.1f}, {interval.high:.1f}]"


def _mean_range(values: np.ndarray) -> str:
    """``mean [min, max]`` to 0.1, or ``-`` when nothing was measured."""
    if np.isnan(values).all():
        return "-"
    return f"{np.nanmean(values):.1f} [{np.nanmin(values):.1f}, {np.nanmax(values):.1f}]"


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_cell_options(parser, ("seeds", "tasks"), {"seeds": FIVE_SEEDS})
    parser.add_argument(
        "--teacher", default=DEFAULT_TEACHER, help="teacher profile or module:Class"
    )
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    parser.add_argument("--out", type=Path, default=None, help="directory to save the matrices")
    args = parser.parse_args(argv)
    try:
        selection = cell_selection(args)
    except ValueError as error:
        parser.error(str(error))
    seeds = list(selection.seeds)
    load_teacher(args.teacher)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    jobs = [(*cell, seed) for seed in seeds for cell in within_task_cells(selection.tasks)]
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(run_cell, *job, args.teacher, args.out) for job in jobs]
        results = []
        for future in tqdm(futures, desc="cells"):
            results.append(future.result())
            tqdm.write(cell_line(results[-1]))
    print(f"Competence of teacher {args.teacher!r} (performance of the confirmed plan)\n")
    print(competence_table(results, seeds))
    print(f"\nStructure of the constrained rows (mean [min, max] over {len(results)} matrices)\n")
    print(structure_table(results))
    if len(set(seeds)) > 1:
        print("\nMeans with their 95 % bootstrap intervals, seeds resampled\n")
        print(structure_intervals_table(results))


if __name__ == "__main__":
    main()
