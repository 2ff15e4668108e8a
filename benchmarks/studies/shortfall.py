"""Why a within-task cell fell short: which stretch of the transformed plan breaks it.

A learned transform is fitted on the corrected keyframes; Eq. 4 then moves *every* pose of
the plan by the same world-frame t̂, which is right only where the EE has the orientation
of those keyframes.  So a cell can fail on its corrected stretches (the fit is off where the
teacher corrected) or only on the rest - transit from home, moves between strokes - where
the plan turns away from that orientation.  :func:`split_execution` tells them apart in the
simulated world: it runs the plan twice more, each time with the learned transform on one
kind of stretch and the true transform on the other.  A pose belongs to the stretch of its
nearest keyframe in time (constrained or ``free``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines import load_learner
from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.skills.plan import Plan
from tooltransfer_env.tasks.base import SUCCESS_THRESHOLD
from tooltransfer_env.tools.ground_truth import true_transform


@dataclass(frozen=True)
class SplitExecution:
    """Performances of the plan with the learned transform on one kind of stretch only."""

    learned_everywhere: float
    learned_on_corrected: float
    """Learned transform near the constrained keyframes, the true one elsewhere."""
    learned_elsewhere: float
    """The true transform near the constrained keyframes, the learned one elsewhere."""

    @property
    def reason(self) -> str:
        """Which stretch breaks the cell, in words."""
        corrected = self.learned_on_corrected >= SUCCESS_THRESHOLD
        elsewhere = self.learned_elsewhere >= SUCCESS_THRESHOLD
        scores = (
            f"learned transform only near the corrected keyframes {self.learned_on_corrected:.2f}"
            f", only elsewhere {self.learned_elsewhere:.2f}"
        )
        if corrected and not elsewhere:
            return (
                f"the stretches away from the corrected keyframes break it ({scores}): Eq. 4's "
                "world-frame t̂ is right only at their orientation"
            )
        if elsewhere and not corrected:
            return f"the fit at the corrected keyframes breaks it ({scores})"
        if corrected and elsewhere:
            return f"neither stretch alone, only both together ({scores})"
        return f"both kinds of stretch break it ({scores})"


def corrected_stretch(plan: Plan) -> np.ndarray:
    """Per plan pose, whether its nearest keyframe in time is a constrained one."""
    nearest = np.argmin(np.abs(plan.times[:, None] - plan.keyframe_times[None, :]), axis=1)
    constrained = np.array([label != "free" for label in plan.constraints], dtype=bool)
    return constrained[nearest]


def split_execution(
    record: CellRecord, matrix: CorrectionMatrix, randomize: bool
) -> SplitExecution:
    """Re-run ``record``'s within-task cell with its learner's transform on one stretch only.

    The learner is refitted on the cell's saved ``matrix`` (learners are deterministic for a
    given matrix); the plan and executions are the grid's own (:mod:`worker_cache`).
    """
    cell = record.cell
    task, source, replacement, seed = (
        cell.demo_task,
        cell.source_tool,
        cell.replacement_tool,
        cell.seed,
    )
    plan = worker_cache.plan(task, source, seed, randomize)
    learned = load_learner(cell.learner).fit(matrix).apply(plan.poses.copy())
    exact = geo.compose(plan.poses, true_transform(task, source, replacement))
    near = corrected_stretch(plan)[:, None]

    def perform(poses: np.ndarray) -> float:
        mixed = plan.with_poses(poses)
        return worker_cache.execute(task, replacement, randomize, mixed, seed).performance

    return SplitExecution(
        perform(learned),
        perform(np.where(near, learned, exact)),
        perform(np.where(near, exact, learned)),
    )
