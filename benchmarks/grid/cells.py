"""The benchmark grid's cells: which (demo task, source, correction task, replacement) to run.

A *cell* is (demo task, source tool, correction task, replacement tool, learner, seed).  The
paper's protocols (Sec. 5.4): ``within`` - corrections on the demonstrated task itself
(3 tasks × 3 sources × 2 replacements = 18 cells per learner and seed); ``across`` -
corrections on each of the two other tasks (36); ``all`` - both (54).  ``multi-task`` -
corrections on both other tasks at once, transferred to the third (leave one task out; 18):
the cell's correction task names them joined by ``+`` (``hook+sweep``), in task order.

Work is grouped into *units* of one correction matrix: (correction task, source,
replacement, seed).  A unit collects the corrections once, fits every learner on the same
matrix (a fair comparison) and executes each demo task of the protocol that uses it.  A
multi-task unit needs one matrix per correction task, each the matrix a single-task unit
of that task collects (the same file).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from tooltransfer_env.corrections.matrix import matrix_file_name
from tooltransfer_env.validation import check_choice

PROTOCOLS = ("within", "across", "all", "extended", "multi-task")
"""Grid protocols: the paper's Sec. 5.4, ``extended`` (its cells over generated tools) and
``multi-task`` (corrections on two tasks, transfer to the third)."""
TASK_JOINER = "+"
"""Joins a multi-task cell's correction tasks into its ``correction_task``."""
GROUND_TRUTH = "ground-truth"
"""The one learner name that gets the demo task's true transform (the upper bound)."""
TRIALS_MARK = "@trials="
"""Marks a cell of the trial-and-error track: ``NAME@trials=B``, learner ``NAME`` given a
:class:`~tooltransfer_env.learners.sandbox.Sandbox` of B practice rollouts."""


def trial_learner(name: str) -> tuple[str, int | None]:
    """A cell's learner name split into the learner and its practice budget (None: no track)."""
    base, mark, budget = name.partition(TRIALS_MARK)
    return (base, int(budget)) if mark else (name, None)


def with_trials(name: str, budget: int) -> str:
    """The cell learner name of ``name`` on the trial-and-error track with ``budget``."""
    return f"{name}{TRIALS_MARK}{budget}"


def correction_tasks_of(correction_task: str) -> tuple[str, ...]:
    """The tasks a cell's or unit's ``correction_task`` names (several for multi-task)."""
    return tuple(correction_task.split(TASK_JOINER))


@dataclass(frozen=True, order=True)
class Cell:
    """One executed transfer: a learner's transform applied to a demo task's plan."""

    demo_task: str
    source_tool: str
    correction_task: str
    replacement_tool: str
    learner: str
    seed: int

    @property
    def key(self) -> str:
        """Stable identifier used to skip finished cells on a rerun."""
        return "/".join(str(v) for v in asdict(self).values())

    @property
    def within(self) -> bool:
        """Whether the corrections came from the demonstrated task itself."""
        return self.demo_task == self.correction_task

    @property
    def multi_task(self) -> bool:
        """Whether the corrections came from several tasks (the multi-task protocol)."""
        return len(correction_tasks_of(self.correction_task)) > 1

    @property
    def matrix_file(self) -> str:
        """File name of the correction matrix the cell's learner was fitted on (single-task)."""
        return matrix_file_name(
            self.correction_task, self.source_tool, self.replacement_tool, self.seed
        )


@dataclass(frozen=True, order=True)
class Unit:
    """One correction matrix and the cells it serves."""

    correction_task: str
    source_tool: str
    replacement_tool: str
    seed: int
    demo_tasks: tuple[str, ...]
    learners: tuple[str, ...]

    @property
    def correction_tasks(self) -> tuple[str, ...]:
        """The tasks the unit's matrices are collected on (one, or several for multi-task)."""
        return correction_tasks_of(self.correction_task)

    @property
    def matrix_files(self) -> tuple[str, ...]:
        """File names of the unit's correction matrices, one per correction task."""
        return tuple(
            matrix_file_name(task, self.source_tool, self.replacement_tool, self.seed)
            for task in self.correction_tasks
        )

    def cells(self) -> list[Cell]:
        """Every cell this unit produces."""
        return [
            Cell(
                demo,
                self.source_tool,
                self.correction_task,
                self.replacement_tool,
                learner,
                self.seed,
            )
            for demo in self.demo_tasks
            for learner in self.learners
        ]


def demo_tasks_for(protocol: str, correction_task: str, tasks: tuple[str, ...]) -> tuple[str, ...]:
    """Demo tasks evaluated with corrections from ``correction_task`` under ``protocol``."""
    check_choice("protocol", protocol, PROTOCOLS)
    if protocol == "within":
        return (correction_task,)
    others = tuple(t for t in tasks if t != correction_task)
    return others if protocol == "across" else (correction_task, *others)  # all, extended


def make_units(
    protocol: str,
    tasks: tuple[str, ...],
    sources: tuple[str, ...],
    replacements: tuple[str, ...],
    learners: tuple[str, ...],
    seeds: tuple[int, ...],
) -> list[Unit]:
    """All units of a grid, in a fixed order."""
    check_choice("protocol", protocol, PROTOCOLS)
    if protocol == "multi-task":
        if len(tasks) < 3:
            raise ValueError(
                f"--protocol multi-task corrects on two tasks and transfers to a third; "
                f"got --tasks {','.join(tasks)}"
            )
        return [
            Unit(
                TASK_JOINER.join(t for t in tasks if t != target),
                source,
                replacement,
                seed,
                (target,),
                learners,
            )
            for seed in seeds
            for target in tasks
            for source in sources
            for replacement in replacements
        ]
    return [
        Unit(task, source, replacement, seed, demo_tasks_for(protocol, task, tasks), learners)
        for seed in seeds
        for task in tasks
        for source in sources
        for replacement in replacements
    ]
