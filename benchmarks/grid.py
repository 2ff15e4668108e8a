"""``tooltransfer-bench``: the paper's within-task and across-task evaluation for any learner.

Runs the grid of (demo task, source tool, correction task, replacement tool, learner, seed)
cells (see :mod:`tooltransfer_env.benchmarks.cells`), appending one JSON line per finished
cell to ``OUT/cells.jsonl``; rerunning the same command skips finished cells.  At the end it
writes ``OUT/report.md`` / ``report.csv`` (the paper's Figs. 8 and 10 beside ours) and PNG
plots, and prints the report.

Examples::

    tooltransfer-bench                                  # the full paper grid, seed 0
    tooltransfer-bench --protocol within --learners best-fit,rigid-offset --seeds 0,1,2
    tooltransfer-bench --learners no-tf,my_package.learners:MyLearner --out results/mine
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from tqdm import tqdm

from tooltransfer_env import tasks, tools
from tooltransfer_env.baselines import load_learner
from tooltransfer_env.benchmarks.backends import BACKENDS, run_units
from tooltransfer_env.benchmarks.cells import PROTOCOLS, make_units
from tooltransfer_env.benchmarks.pipeline import UnitJob, import_modules, run_unit
from tooltransfer_env.benchmarks.report import markdown_report, write_report
from tooltransfer_env.benchmarks.storage import ResultsDir
from tooltransfer_env.teachers import DEFAULT_TEACHER, TEACHER_PROFILES, load_teacher
from tooltransfer_env.validation import check_choice

DEFAULT_LEARNERS = ("no-tf", "linear", "rotation", "best-fit", "rigid-offset", "ground-truth")
"""Learners run when ``--learners`` is not given."""


def _names(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options (see ``tooltransfer-bench --help``)."""
    parser = argparse.ArgumentParser(
        prog="tooltransfer-bench",
        description="Run the transfer-by-correction benchmark grid (Fitzgerald et al. 2019).",
    )
    parser.add_argument(
        "--protocol",
        default="all",
        choices=PROTOCOLS,
        help="within-task, across-task, or both (default: all)",
    )
    parser.add_argument(
        "--learners",
        type=_names,
        default=DEFAULT_LEARNERS,
        help="comma-separated built-in names or module:Class "
        f"(default: {','.join(DEFAULT_LEARNERS)})",
    )
    parser.add_argument("--seeds", type=_names, default=("0",), help="comma-separated (default 0)")
    parser.add_argument(
        "--teacher",
        default=DEFAULT_TEACHER,
        help=f"who corrects: a simulated profile ({', '.join(TEACHER_PROFILES)}) or "
        f"module:Class of a teacher (default: {DEFAULT_TEACHER})",
    )
    parser.add_argument(
        "--no-randomize",
        dest="randomize",
        action="store_false",
        help="the paper's fixed object placement (default: seeded randomization)",
    )
    parser.add_argument("--tasks", type=_names, default=tools.TASKS, help="subset of tasks")
    parser.add_argument(
        "--sources", type=_names, default=tools.SOURCE_TOOLS, help="subset of source tools"
    )
    parser.add_argument(
        "--replacements",
        type=_names,
        default=tools.REPLACEMENT_TOOLS,
        help="replacement tools (any registered tool)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="parallel workers (default: CPU count)",
    )
    parser.add_argument(
        "--backend",
        default="local",
        choices=BACKENDS,
        help="local process pool or Ray tasks (RAY_ADDRESS or a local instance)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("results/grid"),
        help="results directory (default: results/grid)",
    )
    parser.add_argument(
        "--import",
        dest="imports",
        action="append",
        default=[],
        metavar="MODULE",
        help="import MODULE first, here and in every worker (e.g. one that registers your own "
        "tools with Tool.from_mesh); repeatable",
    )
    return parser.parse_args(argv)


def configuration(args: argparse.Namespace) -> dict[str, Any]:
    """The run's configuration, validated; stored as ``config.json`` (versions included)."""
    import_modules(args.imports)
    for task in args.tasks:
        check_choice("task", task, tasks.names())
    for tool in (*args.sources, *args.replacements):
        tools.get(tool)
    for learner in args.learners:
        load_learner(learner)
    load_teacher(args.teacher)
    try:
        seeds = [int(seed) for seed in args.seeds]
    except ValueError as error:
        raise ValueError(f"seeds must be integers; got {','.join(args.seeds)}") from error
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1; got {args.workers}")
    return {
        "protocol": args.protocol,
        "learners": list(args.learners),
        "seeds": seeds,
        "teacher": args.teacher,
        "randomize": args.randomize,
        "tasks": list(args.tasks),
        "sources": list(args.sources),
        "replacements": list(args.replacements),
        "imports": list(args.imports),
        "versions": {
            "tooltransfer_env": metadata.version("tooltransfer_env"),
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
        },
    }


def run(args: argparse.Namespace) -> Path:
    """Run (or finish) the grid described by ``args``; return the report's path."""
    config = configuration(args)
    results = ResultsDir(args.out, config)
    units = make_units(
        args.protocol,
        tuple(args.tasks),
        tuple(args.sources),
        tuple(args.replacements),
        tuple(args.learners),
        tuple(config["seeds"]),
    )
    finished = results.finished_keys()
    jobs = [
        UnitJob(
            unit,
            args.teacher,
            args.randomize,
            results.corrections_path(unit.name),
            frozenset(finished),
            tuple(args.imports),
        )
        for unit in units
        if any(cell.key not in finished for cell in unit.cells())
    ]
    total = sum(len(unit.cells()) for unit in units)
    remaining = sum(1 for job in jobs for cell in job.unit.cells() if cell.key not in finished)
    print(
        f"{total} cells, {total - remaining} already finished, {remaining} to run "
        f"in {len(jobs)} units on {args.workers} {args.backend} worker(s) → {results.path}"
    )
    start = time.perf_counter()
    with tqdm(total=remaining, unit="cell", file=sys.stderr) as progress:
        for _, records in run_units(args.backend, run_unit, jobs, args.workers):
            results.append(records)
            progress.update(len(records))
    elapsed = time.perf_counter() - start
    records = results.records()
    report = write_report(records, results.path)
    print(markdown_report(records))
    print(
        f"{len(records)} cells in {results.cells_path}; ran {remaining} in {elapsed:.0f} s; "
        f"report {report}"
    )
    return report


def main(argv: list[str] | None = None) -> None:
    """Console entry point; bad options exit with a one-line error before any work.

    The working directory is importable, as with ``python -m``, so a learner given as
    ``my_learners:MyLearner`` is found next to where the command runs.
    """
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    args = parse_args(argv)
    try:
        run(args)
    except ValueError as error:
        sys.exit(f"tooltransfer-bench: error: {error}")


if __name__ == "__main__":
    main()
