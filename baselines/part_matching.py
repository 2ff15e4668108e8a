"""A part-matching learner: it carries the source tool's relation between its working parts over.

The paper's Fig. 11 turns on how the source tool's working parts for two tasks relate: the
paintbrush hooks and sweeps with the two faces of its bristle end and hammers with the butt
of its handle.  The corrections place the replacement's part for the *correction* task; this
learner looks for the replacement's part for the *target* task that relates to it as the
source's parts relate (:class:`~tooltransfer_env.learners.TransferContext`):

1. **The source's parts.**  The source's contacts on each task (its demonstrations, replayed)
   give a working point and direction per task, their centroid and mean normal (tool →
   object), in the source gripper frame: ``(c_t, n_t)`` for the target task and
   ``(c_c, n_c)`` for the correction task.  Their relation is the angle
   ``α = ∠(n_c, n_t)``: about 0° for one part doing both tasks (the turner's blade), 90° for a
   face and an end (the brush's bristles and its butt), 180° for opposite faces.
2. **The replacement's part for the correction task.**  The corrections' rigid offset X_c
   (:class:`RigidOffset`) puts the replacement's correction part where the source's was, so
   the replacement works that task in the direction ``m_c``, ``n_c`` carried back through
   X_c into the replacement's gripper frame.
3. **The replacement's part for the target task.**  A candidate is a point of the
   replacement's point cloud that faces freely (as for
   :class:`~tooltransfer_env.baselines.ToolAwareTransfer`), with outward normal ``m``.  The
   candidates that keep the relation, ``|∠(m, m_c) − α| ≤`` :data:`RELATION_TOLERANCE`
   (or, if none does, those that come closest), are the parts that could do the target
   task; among them the learner takes the one whose transform is nearest X_c, as
   tool-aware does: X_c's rotation tilted to turn ``m`` onto ``n_t``, translated to put the
   point at ``c_t``.  The shape decides the surface, the corrections the twist about ``n_t``
   and the place along the surface.

With several correction tasks (the multi-task protocol, :meth:`PartMatchingTransfer.fit_tasks`)
the learner works from the one whose source part is most like the target task's (smallest
``α``): the more alike two parts are, the less their relation has to carry over.  Within a
task the corrections place the target part directly and the learner returns X_c.

Assumptions: each task is done with one working part of each tool; the replacement's parts
relate as the source's do, in the angle between their working directions (a relation of
directions only: distances do not carry over between tools of different sizes); the target
part faces freely; the source's demonstrations touch the task objects (a demonstration that
touches nothing gives no part, and the learner falls back as tool-aware would).  Failure
modes: tools whose parts relate differently (the paintbrush's hammering butt is 90° from its
hooking face, the mug's hammering bottom 180° from its hooking rim: the relation picks the
mug's side wall); several surfaces keep the relation and the one nearest X_c is the wrong
one; a concave working part is never chosen.  The replacement's own contacts
(``CorrectedTask.replacement_contacts``) are not used: where the arm held a corrected pose
they come from whatever part touched the objects on the way (the mug's side on the hammer's
peg, a mug's wall on the hook's box), 12-76 mm and 70-150° off the part that did the task,
and a sweep's corrected poses touch no pom-pom at all.
Never reads tooltip metadata or true transforms: only the corrections and the context.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import (
    Contacts,
    RigidOffsetTransform,
    ToolTransform,
    TransferContext,
    check_corrections,
)

from .rigid_offset import RigidOffset
from .tool_aware import ANGLE_SCALE, DISTANCE_SCALE, free_candidates, tilts

LEARNER_NAME = "part-matching"
RELATION_TOLERANCE = np.radians(20.0)
"""How far (rad) a candidate's relation to the correction part may differ from the source's.

The source's contact normals are 0-26° from its working faces' normals (measured over the
built-in tools' demonstrations, seed 0), so relations within 20° are not told apart."""
_MIN_NORM = 1e-6


@dataclass(frozen=True)
class WorkingPart:
    """Where and in which direction a tool works a task, in its gripper frame (m)."""

    point: np.ndarray
    direction: np.ndarray


def working_part(contacts: Contacts) -> WorkingPart | None:
    """The contacts' centroid and mean normal; ``None`` if there are none or they cancel."""
    if len(contacts.points) == 0:
        return None
    direction = contacts.normals.mean(axis=0)
    norm = np.linalg.norm(direction)
    if norm < _MIN_NORM:
        return None
    return WorkingPart(contacts.points.mean(axis=0), direction / norm)


def _angles(directions: np.ndarray, direction: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip(directions @ direction, -1.0, 1.0))


@dataclass(frozen=True)
class Ranking:
    """Every candidate transform for the target task, and how it keeps the source's relation.

    Index ``i`` of each array is the replacement's free cloud point ``points[i]``.
    """

    seed: np.ndarray
    """The rigid offset of the correction task the candidates are built from."""
    seed_task: int
    relations: dict[int, float]
    """Correction task index → the source's relation angle α (rad) for it."""
    target: WorkingPart
    points: np.ndarray
    normals: np.ndarray
    candidates: np.ndarray
    """``(N, 7)`` candidate offsets, each putting its point on the target part."""
    mismatch: np.ndarray
    """``(N,)`` how far (rad) each candidate's relation is from the source's."""
    allowed: np.ndarray
    """``(N,)`` whether it keeps the relation (see :data:`RELATION_TOLERANCE`)."""
    change_m: np.ndarray
    change_rad: np.ndarray
    """``(N,)`` each candidate's distance from the seed: translation (m) and rotation (rad)."""

    @property
    def order(self) -> np.ndarray:
        """Candidate indices, best first: those keeping the relation, then nearest the seed."""
        closeness = self.change_rad / ANGLE_SCALE + self.change_m / DISTANCE_SCALE
        return np.lexsort((closeness, ~self.allowed))


@dataclass(frozen=True)
class Fallback:
    """Why no candidate can be ranked, and which correction task's offset stands instead."""

    seed_task: int
    reason: str


class PartMatchingTransfer:
    """Finds the replacement's part that relates to the corrected part as the source's do."""

    def __init__(self) -> None:
        self._offset_learner = RigidOffset()

    def __repr__(self) -> str:
        return "PartMatchingTransfer()"

    def fit(
        self, corrections: CorrectionMatrix, context: TransferContext | None = None
    ) -> ToolTransform:
        """The transform for the target task from one task's corrections."""
        return self.fit_tasks([corrections], context)

    def fit_tasks(
        self, corrections: Sequence[CorrectionMatrix], context: TransferContext | None = None
    ) -> ToolTransform:
        """The transform for the target task from several tasks' corrections.

        ``corrections[i]`` comes from the task observed in ``context.corrected_tasks[i]``.
        Without a context it is the first matrix's rigid offset.
        """
        seeds, ranking = self.rank(corrections, context)
        base = {"learner": LEARNER_NAME, "seed_offsets": seeds}
        if isinstance(ranking, Fallback):
            return RigidOffsetTransform(
                seeds[ranking.seed_task],
                {**base, "model": "seed", "seed_task": ranking.seed_task, "reason": ranking.reason},
            )
        best = int(ranking.order[0])
        return RigidOffsetTransform(ranking.candidates[best], {**base, **describe(ranking, best)})

    def rank(
        self, corrections: Sequence[CorrectionMatrix], context: TransferContext | None
    ) -> tuple[list[np.ndarray], Ranking | Fallback]:
        """Each matrix's rigid offset, and the ranked candidates (or why there are none)."""
        matrices = [check_corrections(matrix) for matrix in corrections]
        if not matrices:
            raise ValueError("fit_tasks needs at least one correction matrix")
        seeds = []
        for matrix in matrices:
            fitted = self._offset_learner.fit(matrix)
            seeds.append(getattr(fitted, "offset", geo.IDENTITY_POSE))
        if context is None:
            return seeds, Fallback(0, "no context given: fit(corrections)")
        if context.same_task:
            return seeds, Fallback(0, "corrected on the target task itself")
        if len(context.corrected_tasks) != len(matrices):
            return seeds, Fallback(
                0,
                f"the context observed {len(context.corrected_tasks)} corrected tasks for "
                f"{len(matrices)} correction matrices",
            )
        target = working_part(context.contacts)
        if target is None:
            return seeds, Fallback(0, "the target task's demonstration touched nothing")
        parts = [working_part(task.source_contacts) for task in context.corrected_tasks]
        relations = {
            index: float(_angles(part.direction[None], target.direction)[0])
            for index, part in enumerate(parts)
            if part is not None
        }
        if not relations:
            return seeds, Fallback(0, "no correction task's demonstration touched anything")
        cloud = context.replacement
        free = free_candidates(cloud)
        if free.size == 0:
            return seeds, Fallback(0, "no surface of the tool faces freely")
        normals, points = cloud.normals[free], cloud.points[free]
        seed_task = min(relations, key=relations.__getitem__)
        seed, part = seeds[seed_task], parts[seed_task]
        corrected_direction = geo.rotate(geo.conjugate(seed[3:]), part.direction)
        mismatch = np.abs(_angles(normals, corrected_direction) - relations[seed_task])
        allowed = mismatch <= max(RELATION_TOLERANCE, float(mismatch.min()))
        rotations = geo.multiply(tilts(geo.rotate(seed[3:], normals), target.direction), seed[3:])
        positions = target.point - geo.rotate(rotations, points)
        candidates = np.concatenate([positions, rotations], axis=1)
        distance, angle = geo.pose_distance(candidates, seed)
        return seeds, Ranking(
            seed, seed_task, relations, target, points, normals, candidates, mismatch, allowed,
            distance, angle,
        )  # fmt: skip


def describe(ranking: Ranking, index: int) -> dict[str, object]:
    """Diagnostics of choosing candidate ``index``."""
    return {
        "model": "part-relation",
        "offset": ranking.candidates[index],
        "seed_task": ranking.seed_task,
        "relations_deg": {str(i): float(np.degrees(r)) for i, r in ranking.relations.items()},
        "work_point": ranking.target.point,
        "work_direction": ranking.target.direction,
        "candidates_keeping_relation": int(ranking.allowed.sum()),
        "free_candidates": len(ranking.points),
        "relation_mismatch_deg": float(np.degrees(ranking.mismatch[index])),
        "chosen_point": ranking.points[index],
        "chosen_normal": ranking.normals[index],
        "change_from_seed_mm": float(ranking.change_m[index] * 1e3),
        "change_from_seed_deg": float(np.degrees(ranking.change_rad[index])),
    }
