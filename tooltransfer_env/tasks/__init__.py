"""Task scenes (hooking, sweeping, hammering): objects, reset, metric, tooltip waypoints.

Each task is a frozen configuration (:class:`~tooltransfer_env.tasks.base.Task`) whose
defaults are the nominal scene; ``make(name)`` gives the default configuration of a task, and
any field can be overridden with :func:`dataclasses.replace`.
"""

from __future__ import annotations

from tooltransfer_env.tasks.base import (
    REWARD_TERMS,
    SUCCESS_THRESHOLD,
    Layout,
    Metric,
    RewardWeights,
    Task,
    TaskScene,
    TeachingTolerance,
    Waypoint,
)
from tooltransfer_env.tasks.hammer import HammerLayout, HammerTask
from tooltransfer_env.tasks.hook import HookLayout, HookTask
from tooltransfer_env.tasks.sweep import SweepLayout, SweepTask
from tooltransfer_env.validation import check_choice

TASK_TYPES: dict[str, type[Task]] = {"hook": HookTask, "sweep": SweepTask, "hammer": HammerTask}
"""Task name → configuration class."""
TASKS: tuple[str, ...] = tuple(TASK_TYPES)
"""The tasks' names, in the benchmark's order: every tool has a tooltip for each."""


def names() -> tuple[str, ...]:
    """Names of the tasks (:data:`TASKS`)."""
    return TASKS


def make(task: str | Task) -> Task:
    """The default configuration of the task called ``task`` (a ``Task`` is returned as is)."""
    if isinstance(task, Task):
        return task
    return TASK_TYPES[check_choice("task", task, TASK_TYPES)]()


__all__ = [
    "REWARD_TERMS",
    "SUCCESS_THRESHOLD",
    "TASKS",
    "TASK_TYPES",
    "HammerLayout",
    "HammerTask",
    "HookLayout",
    "HookTask",
    "Layout",
    "Metric",
    "RewardWeights",
    "SweepLayout",
    "SweepTask",
    "Task",
    "TaskScene",
    "TeachingTolerance",
    "Waypoint",
    "make",
    "names",
]
