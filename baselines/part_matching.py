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
        matrices = [check_corrections(matrix) for matrix in corrections]
        if not matrices:
            raise ValueError("fit_tasks needs at least one correction matrix")
        seeds = []
        for matrix in matrices:
            fitted = self._offset_learner.fit(matrix)
            seeds.append(getattr(fitted, "offset", geo.IDENTITY_POSE))
        base = {"learner": LEARNER_NAME, "seed_offsets": seeds}

        def keep(index: int, reason: str) -> RigidOffsetTransform:
            return RigidOffsetTransform(
                seeds[index], {**base, "model": "seed", "seed_task": index, "reason": reason}
            )

        if context is None:
            return keep(0, "no context given: fit(corrections)")
        if context.same_task:
            return keep(0, "corrected on the target task itself")
        if len(context.corrected_tasks) != len(matrices):
            return keep(
                0,
                f"the context observed {len(context.corrected_tasks)} corrected tasks for "
                f"{len(matrices)} correction matrices",
            )
        target = working_part(context.contacts)
        if target is None:
            return keep(0, "the target task's demonstration touched nothing")
        parts = [working_part(task.source_contacts) for task in context.corrected_tasks]
        relations = [
            (index, part, float(_angles(part.direction[None], target.direction)[0]))
            for index, part in enumerate(parts)
            if part is not None
        ]
        if not relations:
            return keep(0, "no correction task's demonstration touched anything")
        cloud = context.replacement
        free = free_candidates(cloud)
        if free.size == 0:
            return keep(0, "no surface of the tool faces freely")
        normals = cloud.normals[free]
        seed_index, part, relation = min(relations, key=lambda item: item[2])
        seed = seeds[seed_index]
        corrected_direction = geo.rotate(geo.conjugate(seed[3:]), part.direction)
        mismatch = np.abs(_angles(normals, corrected_direction) - relation)
        allowed = mismatch <= max(RELATION_TOLERANCE, float(mismatch.min()))
        rotations = geo.multiply(tilts(geo.rotate(seed[3:], normals), target.direction), seed[3:])
        positions = target.point - geo.rotate(rotations, cloud.points[free])
        candidates = np.concatenate([positions, rotations], axis=1)
        distance, angle = geo.pose_distance(candidates, seed)
        cost = np.where(allowed, angle / ANGLE_SCALE + distance / DISTANCE_SCALE, np.inf)
        best = int(np.argmin(cost))
        return RigidOffsetTransform(
            candidates[best],
            {
                **base,
                "model": "part-relation",
                "offset": candidates[best],
                "seed_task": seed_index,
                "relations_deg": {str(i): float(np.degrees(r)) for i, _, r in relations},
                "work_point": target.point,
                "work_direction": target.direction,
                "candidates_keeping_relation": int(allowed.sum()),
                "free_candidates": int(free.size),
                "relation_mismatch_deg": float(np.degrees(mismatch[best])),
                "chosen_point": cloud.points[free[best]],
                "chosen_normal": normals[best],
                "change_from_seed_mm": float(distance[best] * 1e3),
                "change_from_seed_deg": float(np.degrees(angle[best])),
            },
        )
