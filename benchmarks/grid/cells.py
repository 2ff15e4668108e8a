"""The benchmark grid's cells: which (demo task, source, correction task, replacement) to run.

A *cell* is (demo task, source tool, correction task, replacement tool, learner, seed).  The
paper's protocols (Sec. 5.4): ``within`` - corrections on the demonstrated task itself
(3 tasks × 3 sources × 2 replacements = 18 cells per learner and seed); ``across`` -
corrections on each of the two other tasks (36); ``all`` - both (54).

Work is grouped into *units* of one correction matrix: (correction task, source,
replacement, seed).  A unit collects the corrections once, fits every learner on the same
matrix (a fair comparison) and executes each demo task of the protocol that uses it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from tooltransfer_env.corrections.matrix import matrix_file_name
from tooltransfer_env.validation import check_choice

PROTOCOLS = ("within", "across", "all", "extended")
"""Grid protocols: the paper's Sec. 5.4, and ``extended`` (its cells over generated tools)."""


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
    def matrix_file(self) -> str:
        """File name of the correction matrix the cell's learner was fitted on."""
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
    def matrix_file(self) -> str:
        """File name of the unit's correction matrix."""
        return matrix_file_name(
            self.correction_task, self.source_tool, self.replacement_tool, self.seed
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
    return [
        Unit(task, source, replacement, seed, demo_tasks_for(protocol, task, tasks), learners)
        for seed in seeds
        for task in tasks
        for source in sources
        for replacement in replacements
    ]
