"""A trial-and-error baseline: it tries the replacement's surfaces in turn, B rollouts at most.

For the trial-and-error track (:mod:`tooltransfer_env.learners.sandbox`), where a learner may
practise on the target task.  The candidates are :class:`~.part_matching.PartMatchingTransfer`'s
(each free surface point of the replacement, turned onto the source's working part), and the
search tries, in this order, until the budget is spent:

1. part-matching's choice (so with B = 1 it is part-matching, practised once);
2. the corrections' rigid offset X_c itself;
3. the other surfaces, best ranked first, each at least :data:`DISTINCT_ANGLE` or
   :data:`DISTINCT_DISTANCE` from every surface tried (a surface is tried once, not at each of
   its points);
4. the same surfaces turned half a turn about the working direction (the twist the
   corrections set may be the wrong one when the working surface changes).

It returns the candidate that did best in practice (success first, then performance; the
earlier on a tie).  Within a task, or without a context, it returns X_c untried: the
corrections are direct evidence there.  Failure modes: practice episodes lie elsewhere than the
scored one, so a transform that passes by a margin of millimetres in practice can fail there
and the reverse; a candidate list whose right surface ranks below B is never tried.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import RigidOffsetTransform, ToolTransform, TransferContext
from tooltransfer_env.learners.sandbox import Sandbox

from .part_matching import Fallback, PartMatchingTransfer, Ranking

LEARNER_NAME = "surface-search"
DISTINCT_ANGLE = np.radians(30.0)
"""Surfaces whose normals differ by less than this (rad) and lie within
:data:`DISTINCT_DISTANCE` are one surface to the search (tool-aware's angle scale)."""
DISTINCT_DISTANCE = 0.03
"""See :data:`DISTINCT_ANGLE` (m): about a tool face's width."""
HALF_TURN = 180.0
"""The twist (°) of each surface's second try, about the working direction."""


def distinct_surfaces(ranking: Ranking, count: int) -> list[int]:
    """Up to ``count`` candidate indices in ranking order, one per distinct surface."""
    chosen: list[int] = []
    for index in ranking.order:
        point, normal = ranking.points[index], ranking.normals[index]
        if all(
            np.linalg.norm(point - ranking.points[other]) > DISTINCT_DISTANCE
            or np.arccos(np.clip(normal @ ranking.normals[other], -1.0, 1.0)) > DISTINCT_ANGLE
            for other in chosen
        ):
            chosen.append(int(index))
            if len(chosen) == count:
                break
    return chosen


def twisted(offset: np.ndarray, point: np.ndarray, axis: np.ndarray, degrees: float) -> np.ndarray:
    """``offset`` turned by ``degrees`` about ``axis`` through ``point`` (gripper frame)."""
    turn = geo.quat_from_axis_angle(axis, np.radians(degrees))
    rotation = geo.multiply(turn, offset[3:])
    position = point + geo.rotate(turn, offset[:3] - point)
    return np.concatenate([position, rotation])


class SurfaceSearch:
    """Tries the replacement's surfaces on the target task and keeps the best."""

    def __init__(self) -> None:
        self._ranker = PartMatchingTransfer()

    def __repr__(self) -> str:
        return "SurfaceSearch()"

    def fit(
        self, corrections: CorrectionMatrix, context: TransferContext | None = None
    ) -> ToolTransform:
        """Without practice: part-matching's transform."""
        return self._ranker.fit(corrections, context)

    def fit_with_trials(
        self,
        corrections: CorrectionMatrix | Sequence[CorrectionMatrix],
        context: TransferContext | None,
        sandbox: Sandbox,
    ) -> ToolTransform:
        """The candidate that did best in at most ``sandbox.budget`` practice rollouts."""
        matrices = [corrections] if isinstance(corrections, CorrectionMatrix) else corrections
        seeds, ranking = self._ranker.rank(matrices, context)
        base = {"learner": LEARNER_NAME, "budget": sandbox.budget}
        if isinstance(ranking, Fallback):
            return RigidOffsetTransform(
                seeds[ranking.seed_task], {**base, "model": "seed", "reason": ranking.reason}
            )
        tries = self._tries(ranking, sandbox.budget)
        outcomes = []
        for offset, _ in tries:
            trial = sandbox.try_transform(RigidOffsetTransform(offset))
            outcomes.append((trial.success, trial.performance))
        best = max(range(len(tries)), key=lambda i: (outcomes[i], -i))
        offset, what = tries[best]
        return RigidOffsetTransform(
            offset,
            {
                **base,
                "model": "searched",
                "chosen": what,
                "tried": [label for _, label in tries],
                "practice_performance": [performance for _, performance in outcomes],
                "practice_success": [success for success, _ in outcomes],
            },
        )

    def _tries(self, ranking: Ranking, budget: int) -> list[tuple[np.ndarray, str]]:
        """The candidates in the order they are tried, with a label each, ``budget`` at most."""
        surfaces = distinct_surfaces(ranking, budget)
        first = [(ranking.candidates[surfaces[0]], "part-matching")]
        first.append((ranking.seed, "rigid-offset"))
        others = [(ranking.candidates[i], f"surface {n}") for n, i in enumerate(surfaces[1:], 1)]
        turned = [
            (
                twisted(
                    ranking.candidates[i], ranking.target.point, ranking.target.direction, HALF_TURN
                ),
                f"surface {n} turned {HALF_TURN:.0f}°",
            )
            for n, i in enumerate(surfaces)
        ]
        return (first + others + turned)[:budget]
