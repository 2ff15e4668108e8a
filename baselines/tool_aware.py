"""A tool-aware learner: it moves the target task's working region from one tool to the other.

The corrections teach the EE-frame offset X_c of the *correction* task (:class:`RigidOffset`).
Across tasks that offset puts the wrong part of the replacement tool to work whenever the two
tools relate their working surfaces differently.  This learner also looks at the tools
(:class:`~tooltransfer_env.learners.TransferContext`):

1. **Where the source tool works.**  The contacts of the source tool's demonstration of the
   target task give a working point ``c`` (their centroid) and a working direction ``n``
   (their mean normal, tool → object), in the source gripper frame.
2. **Where the replacement tool could work.**  Every point ``q`` of the replacement's point
   cloud, with outward normal ``m``, is a candidate if the space in front of it is free of
   the tool itself (no cloud point in a cylinder of :data:`FRONT_RADIUS` along ``m`` up to
   :data:`FRONT_DEPTH`): a surface can only act on an object that it can reach.
3. **Which one.**  Each candidate gives a transform X(q): X_c's rotation, tilted by the
   smallest rotation that turns ``m`` (as X_c holds it) onto ``n``, and the translation that
   puts ``q`` at ``c``.  The learner takes the candidate closest to X_c (tilt angle in units
   of :data:`ANGLE_SCALE` plus distance in units of :data:`DISTANCE_SCALE`): the corrections
   seed the alignment and decide the twist about ``n`` and the place along the surface; the
   shape and the contacts decide the working surface and the depth along ``n``.

Within a task (the corrections come from the target task itself) X_c already places the
target task's working region and the learner returns it: the corrections are direct evidence
there, the shape only a guess (moving a mug's wall onto the exact contact point of a brush's
bristles costs a sweep - a cell seen failing before this rule).

Assumptions: the demonstration touches the task's objects with one working surface (one that
touches with several parts gives a poor working point; with no contacts the learner returns
X_c); the replacement's working surface is one that faces the
objects freely; the surface X_c brings closest to the source's working direction is the one
that does the target task.  Failure modes: when X_c turns the replacement tool far from the
target task's working pose (tools that relate their surfaces very differently), the nearest
free surface can be the wrong one - a mug's outside wall instead of its bottom; a concave
working surface (inside a hook) is not free in front and is never chosen; rotation about
``n`` and the place along a flat face are the corrections' (a biased X_c stays biased
there).
Never reads tooltip metadata or true transforms: only the corrections and the context.

``shape-only`` (``ToolAwareTransfer(use_corrections=False)``) is the same alignment seeded by
the identity instead of X_c, within and across tasks: it never looks at the corrections, and
measures how much of the answer the context alone holds (the replacement as the gripper
holds it, its free surfaces and the source's contacts).
"""

from __future__ import annotations

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import (
    RigidOffsetTransform,
    ToolObservation,
    ToolTransform,
    TransferContext,
    check_corrections,
)

from .rigid_offset import RigidOffset

LEARNER_NAME = "tool-aware"
SHAPE_ONLY = "shape-only"
"""The name of the probe that ignores the corrections (``use_corrections=False``)."""
FRONT_RADIUS = 0.01
"""Radius (m) of the cylinder in front of a candidate point that must be free of the tool."""
FRONT_DEPTH = 0.04
"""Depth (m) of that cylinder: about the size of the objects the tools act on."""
SURFACE_SKIN = 0.003
"""Points within this distance (m) in front of a candidate count as its own surface."""
ANGLE_SCALE = np.radians(30.0)
"""Angle (rad) that costs as much as :data:`DISTANCE_SCALE` when choosing a candidate."""
DISTANCE_SCALE = 0.05
"""Distance (m) that costs as much as :data:`ANGLE_SCALE`."""
_TANGENT_MIN = 1e-6
_FREE_CACHE_SIZE = 8


def tilts(directions: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``(N, 4)`` smallest rotations taking each unit direction onto the unit ``target``.

    Opposite directions turn by 180° about an axis perpendicular to both.
    """
    dot = directions @ target
    axis = np.cross(directions, target)
    quats = np.concatenate([1.0 + dot[:, None], axis], axis=1)
    opposite = 1.0 + dot < _TANGENT_MIN
    if opposite.any():
        helper = np.eye(3)[int(np.argmin(np.abs(target)))]
        perpendicular = np.cross(target, helper)
        quats[opposite] = np.concatenate([[0.0], perpendicular / np.linalg.norm(perpendicular)])
    return quats / np.linalg.norm(quats, axis=1, keepdims=True)


def free_in_front(points: np.ndarray, normals: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Which points have no other point of the cloud in the cylinder in front of them."""
    free = np.ones(len(points), dtype=bool)
    squared = np.sum(points**2, axis=1)
    for start in range(0, len(points), chunk):
        point, normal = points[start : start + chunk], normals[start : start + chunk]
        depth = normal @ points.T - np.sum(normal * point, axis=1, keepdims=True)
        distance2 = squared[None] - 2.0 * point @ points.T + np.sum(point**2, axis=1)[:, None]
        lateral2 = np.maximum(distance2 - depth**2, 0.0)
        blocked = (depth > SURFACE_SKIN) & (depth < FRONT_DEPTH) & (lateral2 < FRONT_RADIUS**2)
        free[start : start + chunk] = ~blocked.any(axis=1)
    return free


_free_cache: dict[bytes, np.ndarray] = {}


def free_candidates(cloud: ToolObservation) -> np.ndarray:
    """Indices of the cloud's points that face freely (remembered: clouds repeat per tool)."""
    key = cloud.points.tobytes() + cloud.normals.tobytes()
    if key not in _free_cache:
        if len(_free_cache) >= _FREE_CACHE_SIZE:
            _free_cache.pop(next(iter(_free_cache)))
        _free_cache[key] = np.flatnonzero(free_in_front(cloud.points, cloud.normals))
    return _free_cache[key]


class ToolAwareTransfer:
    """Seeded by the corrections' rigid offset, aligned by the tools' shapes and the contacts.

    Args:
        use_corrections: ``False`` seeds with the identity (the replacement as the gripper
            holds it) and ignores the corrections, within a task too: the ``shape-only``
            probe of what the context alone gives.
    """

    def __init__(self, use_corrections: bool = True) -> None:
        self._offset_learner = RigidOffset()
        self.use_corrections = bool(use_corrections)

    def __repr__(self) -> str:
        return f"ToolAwareTransfer(use_corrections={self.use_corrections})"

    def fit(
        self, corrections: CorrectionMatrix, context: TransferContext | None = None
    ) -> ToolTransform:
        """The transform that puts the replacement's working region where the source's was.

        Without a context (a caller of the old ``fit(corrections)`` form) it is X_c.
        """
        corrections = check_corrections(corrections)
        if self.use_corrections:
            seed_transform = self._offset_learner.fit(corrections)
            seed = getattr(seed_transform, "offset", geo.IDENTITY_POSE)
            seed_fitted = isinstance(seed_transform, RigidOffsetTransform)
        else:
            seed, seed_fitted = geo.IDENTITY_POSE, False
        name = LEARNER_NAME if self.use_corrections else SHAPE_ONLY
        base = {"learner": name, "seed_offset": seed, "seed_fitted": seed_fitted}
        if context is None:
            return RigidOffsetTransform(
                seed, {**base, "model": "seed", "reason": "no context given: fit(corrections)"}
            )
        if context.same_task and self.use_corrections:
            return RigidOffsetTransform(
                seed, {**base, "model": "seed", "reason": "corrected on the target task itself"}
            )
        contacts = context.contacts
        if len(contacts.points) == 0:
            return RigidOffsetTransform(
                seed, {**base, "model": "seed", "reason": "the demonstration touched nothing"}
            )
        direction = contacts.normals.mean(axis=0)
        if np.linalg.norm(direction) < _TANGENT_MIN:
            return RigidOffsetTransform(
                seed, {**base, "model": "seed", "reason": "contact normals cancel out"}
            )
        point = contacts.points.mean(axis=0)
        direction /= np.linalg.norm(direction)
        cloud = context.replacement
        free = free_candidates(cloud)
        if free.size == 0:
            return RigidOffsetTransform(
                seed, {**base, "model": "seed", "reason": "no surface of the tool faces freely"}
            )
        seeded_normals = geo.rotate(seed[3:], cloud.normals[free])
        rotations = geo.multiply(tilts(seeded_normals, direction), seed[3:])
        positions = point - geo.rotate(rotations, cloud.points[free])
        candidates = np.concatenate([positions, rotations], axis=1)
        distance, angle = geo.pose_distance(candidates, seed)
        cost = angle / ANGLE_SCALE + distance / DISTANCE_SCALE
        best = int(np.argmin(cost))
        return RigidOffsetTransform(
            candidates[best],
            {
                **base,
                "model": "working-region",
                "offset": candidates[best],
                "work_point": point,
                "work_direction": direction,
                "contacts": len(contacts.points),
                "free_candidates": int(free.size),
                "chosen_point": cloud.points[free[best]],
                "chosen_normal": cloud.normals[free[best]],
                "change_from_seed_mm": float(distance[best] * 1e3),
                "change_from_seed_deg": float(np.degrees(angle[best])),
            },
        )
