"""``tooltransfer-bench``: the paper's within-task and across-task evaluation for any learner.

Runs the grid of (demo task, source tool, correction task, replacement tool, learner, seed)
cells (see :mod:`tooltransfer_env.benchmarks.grid.cells`), appending one JSON line per finished
cell to ``OUT/cells.jsonl``; rerunning the same command skips finished cells.  At the end it
writes ``OUT/report.md`` / ``report.csv`` (the paper's Figs. 8 and 10 beside ours) and PNG
plots, and prints the report.

A learner or teacher that hangs (``--timeout``) or kills its worker fails its own cells only (see
:mod:`~tooltransfer_env.benchmarks.grid.backends`); one run at a time writes into an ``--out``
directory (a lock file); Ctrl-C stops within seconds and says what was saved.

Examples::

    tooltransfer-bench                                  # the full paper grid, seed 0
    tooltransfer-bench --protocol within --learners best-fit,rigid-offset --seeds 0,1,2
    tooltransfer-bench --learners no-tf,my_package.learners:MyLearner --out results/mine
    tooltransfer-bench --protocol within --tasks hook --videos 2   # mp4s in OUT/videos/
    tooltransfer-bench --protocol extended --family-size 5   # 5 generated tools per family
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import re
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

import tooltransfer_env
from tooltransfer_env import tools
from tooltransfer_env.baselines import load_learner
from tooltransfer_env.benchmarks.grid.backends import BACKENDS, DEFAULT_TIMEOUT, run_units
from tooltransfer_env.benchmarks.grid.cells import PROTOCOLS, Unit, make_units, with_trials
from tooltransfer_env.benchmarks.grid.curves import DEFAULT_REFERENCE, level_directory, write_curves
from tooltransfer_env.benchmarks.grid.pipeline import UnitJob, import_modules
from tooltransfer_env.benchmarks.grid.storage import ResultsDir, exclusive, unique_cells
from tooltransfer_env.corrections.teachers import (
    DEFAULT_TEACHER,
    TEACHER_AXES,
    TEACHER_PROFILES,
    load_teacher,
    varied_teacher,
)
from tooltransfer_env.learners.sandbox import takes_trials
from tooltransfer_env.learners.view import DEFAULT_LEARNER_INPUTS, LEARNER_INPUTS
from tooltransfer_env.provenance import commit, versions
from tooltransfer_env.selection import add_cell_options, cell_selection, split_names
from tooltransfer_env.validation import check_choice

# The families (trimesh) and the report (matplotlib) are imported where they are used, not
# with this module: each local worker process is spawned and imports the main module again
# (``tooltransfer-bench`` is this module), and they are 3 of the 5 s such an import took.

DEFAULT_LEARNERS = ("no-tf", "linear", "rotation", "best-fit", "rigid-offset", "ground-truth")
"""Learners run when ``--learners`` is not given."""
DEFAULT_FAMILY_SIZE = 5
"""Generated tools per family in the extended protocol (``--family-size``)."""
DEFAULT_FAMILY_SEED = 0
"""Seed the extended protocol's family members are drawn with (``--family-seed``)."""


FILE_NAME_SAFE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
"""Task and tool names become parts of file names (the saved correction matrices)."""
FILE_NAME_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")
"""Characters replaced in a learner's name (e.g. ``module:Class``) to name its video folder."""


def _levels(text: str) -> tuple[str, tuple[float, ...]]:
    """``--vary AXIS=L1,L2,...``: a teacher axis and its levels, in increasing order."""
    axis, equals, values = text.partition("=")
    try:
        check_choice("varied teacher parameter", axis, TEACHER_AXES)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    try:
        levels = tuple(float(value) for value in values.split(","))
    except ValueError:
        levels = ()
    if not equals or not levels or not all(math.isfinite(v) for v in levels) or min(levels) < 0:
        raise argparse.ArgumentTypeError(
            f"write --vary as AXIS=L1,L2,... with numbers >= 0 (e.g. noise=0,3,10); got {text!r}"
        )
    if len(set(levels)) < len(levels) or list(levels) != sorted(levels):
        raise argparse.ArgumentTypeError(f"--vary levels must increase; got {values}")
    return axis, levels


def _timeout(text: str) -> float:
    try:
        seconds = float(text)
    except ValueError:
        seconds = float("nan")
    if not seconds > 0 or seconds == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0; got {text!r}")
    return seconds


def _count(text: str) -> int:
    try:
        count = int(text)
    except ValueError:
        count = -1
    if count < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0; got {text!r}")
    return count


def video_paths(units: list[Unit], count: int, directory: Path) -> dict[str, Path]:
    """Cell key → mp4 path for the first ``count`` cells of each learner, in the grid's order."""
    chosen: dict[str, Path] = {}
    taken: dict[str, int] = {}
    for cell in (cell for unit in units for cell in unit.cells()):
        if taken.get(cell.learner, 0) < count:
            taken[cell.learner] = taken.get(cell.learner, 0) + 1
            learner = FILE_NAME_UNSAFE.sub("_", cell.learner)
            name = "_".join(
                (cell.demo_task, cell.source_tool, cell.correction_task, cell.replacement_tool)
            )
            chosen[cell.key] = directory / learner / f"{name}_seed{cell.seed}.mp4"
    return chosen


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options (see ``tooltransfer-bench --help``)."""
    from tooltransfer_env.tools import families  # see the note at the imports

    parser = argparse.ArgumentParser(
        prog="tooltransfer-bench",
        description="Run the transfer-by-correction benchmark grid (Fitzgerald et al. 2019).",
    )
    parser.add_argument(
        "--version",
        action="version",
        version=f"%(prog)s {tooltransfer_env.__version__} ({versions().describe()})",
    )
    parser.add_argument(
        "--protocol",
        default="all",
        choices=PROTOCOLS,
        help="within-task, across-task, or both (default: all); extended: both, "
        "transferred to generated tools of the replacement families; multi-task: corrections "
        "on two tasks, transferred to the third",
    )
    parser.add_argument(
        "--family-size",
        type=int,
        default=DEFAULT_FAMILY_SIZE,
        help=f"extended protocol: generated tools per family (default {DEFAULT_FAMILY_SIZE})",
    )
    parser.add_argument(
        "--families",
        type=split_names,
        default=families.REPLACEMENT_FAMILIES,
        help="extended protocol: families to generate replacements from "
        f"(default: {','.join(families.REPLACEMENT_FAMILIES)})",
    )
    parser.add_argument(
        "--family-seed",
        type=int,
        default=DEFAULT_FAMILY_SEED,
        help="extended protocol: seed the family members are drawn with "
        f"(default {DEFAULT_FAMILY_SEED})",
    )
    parser.add_argument(
        "--trials",
        type=split_names,
        default=(),
        metavar="B1,B2,...",
        help="the trial-and-error track: each learner of --learners with fit_with_trials "
        "(surface-search) is run once per budget B of practice rollouts on the target task, "
        "reported in its own table (e.g. 1,3,10; default: none)",
    )
    parser.add_argument(
        "--teacher",
        default=DEFAULT_TEACHER,
        help=f"who corrects: a simulated profile ({', '.join(TEACHER_PROFILES)}) or "
        f"module:Class of a teacher (default: {DEFAULT_TEACHER})",
    )
    parser.add_argument(
        "--vary",
        type=_levels,
        default=None,
        metavar="AXIS=L1,L2,...",
        help="run the grid once per level of one parameter of the --teacher profile, each in "
        "OUT/AXIS=LEVEL/, then draw the learners against it in OUT/curves.md and curves.png; "
        + "; ".join(  # "%" doubled: argparse %-formats help
            f"{a.name} ({a.unit}): {a.description}".replace("%", "%%")
            for a in TEACHER_AXES.values()
        )
        + " (e.g. noise=0,3,10,20)",
    )
    parser.add_argument(
        "--reference",
        default=DEFAULT_REFERENCE,
        help=f"the learner paired differences are taken from (default: {DEFAULT_REFERENCE})",
    )
    parser.add_argument(
        "--learner-inputs",
        default=DEFAULT_LEARNER_INPUTS,
        choices=LEARNER_INPUTS,
        help="what learners see of the corrections: "
        + "; ".join(f"{level}: {what}" for level, what in LEARNER_INPUTS.items())
        + f" (default: {DEFAULT_LEARNER_INPUTS}); never tool or task names",
    )
    parser.add_argument(
        "--no-randomize",
        dest="randomize",
        action="store_false",
        help="the paper's fixed object placement (default: seeded randomization)",
    )
    add_cell_options(
        parser,
        ("tasks", "sources", "replacements", "learners", "seeds"),
        {"learners": DEFAULT_LEARNERS},
        {
            "tasks": "subset of tasks",
            "sources": "subset of source tools",
            "replacements": "replacement tools (any registered tool)",
            "learners": "comma-separated built-in names or module:Class "
            f"(default: {','.join(DEFAULT_LEARNERS)})",
            "seeds": "comma-separated integers >= 0 (default 0)",
        },
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="units run at once (default: the CPU count; with --backend ray and RAY_ADDRESS, "
        "the cluster's CPUs)",
    )
    parser.add_argument(
        "--backend",
        default="local",
        choices=BACKENDS,
        help="local process pool, or Ray tasks: on the running cluster at RAY_ADDRESS (e.g. "
        "RAY_ADDRESS=HEAD_IP:6379 after `ray start --head`; every node needs this package "
        "installed, results are written here) or else on a Ray instance started here",
    )
    parser.add_argument(
        "--timeout",
        type=_timeout,
        default=DEFAULT_TIMEOUT,
        help="seconds one call of a learner's fit() or apply(), or of the teacher's begin() or "
        "correct(), may take; its cells (a teacher's: its unit's) fail after that and the grid "
        f"goes on (default: {DEFAULT_TIMEOUT:g})",
    )
    parser.add_argument(
        "--videos",
        type=_count,
        default=0,
        metavar="N",
        help="record the executions of the first N cells of each learner as mp4 in "
        "OUT/videos/<learner>/ (needs the video extra; default 0)",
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
        "tools with tools.from_mesh); repeatable",
    )
    args = parser.parse_args(argv)
    try:  # the lists' form here, their names in configuration() (after --import)
        cell_selection(args, form_only=True)
    except ValueError as error:
        parser.error(str(error))
    return args


def replacement_tools(args: argparse.Namespace) -> tuple[str, ...]:
    """``--replacements``, or for the extended protocol the generated tools (registered here)."""
    from tooltransfer_env.tools import families  # see the note at the imports

    if args.protocol != "extended":
        given = [
            option
            for option, value, default in (
                ("--family-size", args.family_size, DEFAULT_FAMILY_SIZE),
                ("--families", tuple(args.families), families.REPLACEMENT_FAMILIES),
                ("--family-seed", args.family_seed, DEFAULT_FAMILY_SEED),
            )
            if value != default
        ]
        if given:
            raise ValueError(
                f"{', '.join(given)} apply only to --protocol extended (got --protocol "
                f"{args.protocol}); add --protocol extended, or name generated tools in "
                "--replacements (e.g. ruler.s0.3)"
            )
        return tuple(args.replacements)

    if tuple(args.replacements) != tools.REPLACEMENT_TOOLS:
        raise ValueError(
            "--replacements does not apply to --protocol extended, which generates its "
            f"replacements; choose their families with --families (valid: "
            f"{', '.join(families.FAMILIES)})"
        )
    if args.family_size < 1 or args.family_seed < 0:
        raise ValueError(
            f"--family-size must be >= 1 and --family-seed >= 0; got {args.family_size}, "
            f"{args.family_seed}"
        )
    for family in args.families:
        families.check_family(family)
    return tuple(
        tool.name
        for family in args.families
        for tool in families.generate(family, args.family_size, args.family_seed)
    )


def configuration(args: argparse.Namespace) -> dict[str, Any]:
    """The run's configuration, validated; stored as ``config.json`` (versions included)."""
    import_modules(args.imports)
    replacements = replacement_tools(args)
    selection = cell_selection(argparse.Namespace(**{**vars(args), "replacements": replacements}))
    for tool in (*selection.sources, *selection.replacements):
        if not FILE_NAME_SAFE.fullmatch(tool):
            raise ValueError(
                f"tool name {tool!r} cannot be part of a file name (the grid saves "
                "corrections/<task>_<source>_<replacement>_seed<N>.npz); use letters, digits, "
                "'.', '_' and '-' only"
            )
    for learner in selection.learners:
        load_learner(learner)
    learners = _with_trials(args.learners, args.trials)
    load_teacher(args.teacher)
    seeds = list(selection.seeds)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1; got {args.workers}")
    if args.videos and importlib.util.find_spec("moviepy") is None:
        raise ValueError("--videos needs moviepy: pip install 'tooltransfer_env[video]'")
    return {
        "protocol": args.protocol,
        "learners": learners,
        "trials": [int(budget) for budget in args.trials],
        "seeds": seeds,
        "teacher": args.teacher,
        "learner_inputs": args.learner_inputs,
        "randomize": args.randomize,
        "tasks": list(args.tasks),
        "sources": list(args.sources),
        "replacements": list(replacements),
        "imports": list(args.imports),
        "versions": versions().as_dict(),
        "commit": commit(),
        "command": command(args),
    }


def _with_trials(learners: Sequence[str], trials: Sequence[str]) -> list[str]:
    """The cells' learner names: each trial learner once per budget of ``trials``."""
    if not trials:
        return list(learners)
    budgets = []
    for budget in trials:
        if not budget.isdigit() or int(budget) < 1:
            raise ValueError(f"--trials takes integers >= 1; got {','.join(trials)}")
        budgets.append(int(budget))
    if len(set(budgets)) < len(budgets):
        raise ValueError(f"--trials lists a budget more than once; got {','.join(trials)}")
    searching = [name for name in learners if takes_trials(load_learner(name))]
    if not searching:
        raise ValueError(
            "--trials needs a learner with fit_with_trials(corrections, context, sandbox) in "
            f"--learners (built in: surface-search); got {','.join(learners)}"
        )
    names = [name for name in learners if name not in searching]
    return names + [with_trials(name, budget) for name in searching for budget in budgets]


def command(args: argparse.Namespace) -> str:
    """The ``tooltransfer-bench`` command that selects the same cells, every option spelled out.

    Options that change how, not what, is run (``--workers``, ``--backend``, ``--timeout``,
    ``--videos``, ``--out``) are left out.
    """
    words = ["tooltransfer-bench", "--protocol", args.protocol]
    if args.protocol == "extended":
        words += ["--families", ",".join(args.families)]
        words += ["--family-size", str(args.family_size), "--family-seed", str(args.family_seed)]
    else:
        words += ["--replacements", ",".join(args.replacements)]
    words += ["--tasks", ",".join(args.tasks), "--sources", ",".join(args.sources)]
    words += ["--learners", ",".join(args.learners), "--seeds", ",".join(args.seeds)]
    if args.trials:
        words += ["--trials", ",".join(args.trials)]
    words += ["--teacher", args.teacher, "--learner-inputs", args.learner_inputs]
    if not args.randomize:
        words.append("--no-randomize")
    for module in args.imports:
        words += ["--import", module]
    return " ".join(words)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a run; the message says what was saved."""


def run_varied(args: argparse.Namespace) -> Path:
    """``--vary``: the grid at every level of one teacher axis, then the curves; return them."""
    axis, levels = args.vary
    if args.teacher not in TEACHER_PROFILES:
        raise ValueError(
            f"--vary varies a teacher profile's parameter; --teacher must be one of "
            f"{', '.join(TEACHER_PROFILES)}; got {args.teacher!r}"
        )
    for level in levels:
        TEACHER_AXES[axis].at(TEACHER_PROFILES[args.teacher], level)  # every level, up front
    if args.reference not in args.learners:
        raise ValueError(
            f"--reference {args.reference!r} is not among --learners ({','.join(args.learners)})"
        )
    for level in levels:
        print(f"--- teacher {args.teacher}, {axis} = {level:g} {TEACHER_AXES[axis].unit}")
        level_args = argparse.Namespace(**vars(args))
        level_args.vary = None
        level_args.teacher = varied_teacher(args.teacher, axis, level)
        level_args.out = level_directory(args.out, axis, level)
        run(level_args)
    shown = f"{command(args)} --vary {axis}={','.join(f'{v:g}' for v in levels)}"
    shown += f" --reference {args.reference}"
    path = write_curves(args.out, axis, levels, TEACHER_AXES[axis].unit, args.reference, shown)
    print(path.read_text())
    print(f"curves: {path} and {path.with_suffix('.png')}")
    return path


def run(args: argparse.Namespace) -> Path:
    """Run (or finish) the grid described by ``args``; return the report's path.

    Raises:
        ValueError: bad options, or ``--out`` in use by another run, made for another
            configuration, or not writable - all before any work.
        KeyboardInterrupt: on Ctrl-C, after the workers are stopped; every finished cell is
            saved (``main`` turns it into a one-line summary).
    """
    config = configuration(args)
    with exclusive(args.out):
        return _run(args, config)


def units_of(args: argparse.Namespace, config: dict[str, Any]) -> list[Unit]:
    """The units of the grid that ``args`` and its ``configuration(args)`` describe."""
    return make_units(
        args.protocol,
        tuple(args.tasks),
        tuple(args.sources),
        tuple(config["replacements"]),
        tuple(config["learners"]),
        tuple(config["seeds"]),
    )


def _run(args: argparse.Namespace, config: dict[str, Any]) -> Path:
    results = ResultsDir(args.out, config)
    units = units_of(args, config)
    finished = results.finished_keys()
    videos = video_paths(units, args.videos, results.path / "videos")
    jobs = [
        UnitJob(
            unit,
            args.teacher,
            args.randomize,
            tuple(results.corrections_path(name) for name in unit.matrix_files),
            frozenset(finished),
            tuple(args.imports),
            videos={cell.key: videos[cell.key] for cell in unit.cells() if cell.key in videos},
            learner_inputs=args.learner_inputs,
        )
        for unit in units
        if any(cell.key not in finished for cell in unit.cells())
    ]
    total = sum(len(unit.cells()) for unit in units)
    remaining = sum(1 for job in jobs for cell in job.unit.cells() if cell.key not in finished)
    if args.workers:
        workers = f"{args.workers} {args.backend} worker(s)"
    else:
        workers = f"{args.backend} workers, one per CPU"
    print(
        f"{total} cells, {total - remaining} already finished, {remaining} to run "
        f"in {len(jobs)} units on {workers} → {results.path}",
        flush=True,
    )
    start = time.perf_counter()
    saved = 0
    try:
        with tqdm(total=remaining, unit="cell", file=sys.stderr) as progress:
            for records in run_units(args.backend, jobs, args.workers, args.timeout):
                results.append(records)
                saved += len(records)
                progress.update(len(records))
    except KeyboardInterrupt:
        raise Interrupted(
            f"interrupted: {saved} cell(s) saved by this run, {total - remaining + saved} of "
            f"{total} in {results.cells_path}; rerun the same command to run the other "
            f"{remaining - saved}"
        ) from None
    elapsed = time.perf_counter() - start
    from tooltransfer_env.benchmarks.grid.report import markdown_report, write_report

    records = results.records()
    report = write_report(records, results.path, config, args.reference)
    print(markdown_report(records, config=config, reference=args.reference))
    cells, duplicates = unique_cells(records)
    twice = f" ({duplicates} duplicate record(s) ignored)" if duplicates else ""
    print(
        f"{len(cells)} cells in {results.cells_path}{twice}; ran {remaining} in "
        f"{elapsed:.0f} s; report {report}"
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
        run_varied(args) if args.vary else run(args)
    except ValueError as error:
        sys.exit(f"tooltransfer-bench: error: {error}")
    except KeyboardInterrupt as interrupt:  # no traceback: say what was saved
        message = str(interrupt) if isinstance(interrupt, Interrupted) else "interrupted"
        print(f"\ntooltransfer-bench: {message}", file=sys.stderr)
        # Cells are fsynced and workers killed; skip the interpreter's teardown of MuJoCo,
        # NumPy, ..., which can take seconds, so Ctrl-C ends within seconds.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)


if __name__ == "__main__":
    main()
