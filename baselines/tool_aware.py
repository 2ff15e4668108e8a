"""A tool-aware learner: it moves the target task's working region from one tool to the other.

The corrections teach the EE-frame offset X_c of the *correction* task (:class:`RigidOffset`).
Across tasks that offset puts the wrong part of the replacement tool to work whenever the two
tools relate their working surfaces differently.  This learner also looks at the tools
(:class:`~tooltransfer_env.learners.TransferContext`):

1. **Where the source tool works.**  The contacts of the source tool's demonstration of the
   target task give a working point ``c`` (their centroid) and a working direction ``n``
   (their mean normal, tool → object), in the source gripper frame; its working frame W has
   origin ``c``, +z ``n`` and +x the tangent pointing away from the hand.
2. **Where the replacement tool could work.**  Every point ``q`` of the replacement's point
   cloud, with outward normal ``m``, is a candidate frame F(q) built the same way, if the
   space in front of it is free of the tool itself (no cloud point in a cylinder of
   :data:`FRONT_RADIUS` along ``m`` up to :data:`FRONT_DEPTH`): a surface can only act on an
   object that it can reach.
3. **Which one.**  Each candidate gives a transform ``X(q) = W ∘ F(q)⁻¹`` that puts ``q`` at
   ``c`` with its normal along ``n``.  The learner takes the candidate closest to X_c (angle
   in units of :data:`ANGLE_SCALE` plus distance in units of :data:`DISTANCE_SCALE`): the
   corrections seed the alignment, the shape decides the working surface.

Assumptions: the demonstration touches the task's objects with one working surface (a
contact-free demonstration, or one that touches with several parts, gives a poor W; with no
contacts the learner returns X_c); the replacement's working surface is one that faces the
objects freely; the surface X_c brings closest to the source's working direction is the one
that does the target task.  Failure modes: when X_c turns the replacement tool far from the
target task's working pose (tools that relate their surfaces very differently), the nearest
free surface can be the wrong one - a mug's outside wall instead of its bottom; a concave
working surface (inside a hook) is not free in front and is never chosen; rotation about
``n`` comes only from the tangent "away from the hand", which is weak for round tools.
Never reads tooltip metadata or true transforms: only the corrections and the context.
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


def working_frames(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """``(N, 7)`` frames at ``points``: +z the normal, +x the tangent pointing away from the hand.

    The hand is the gripper frame's origin; where a point lies on its own normal line through
    the hand, the tangent falls back to the gripper's +z (the approach direction).
    """
    z = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    x = points - np.sum(points * z, axis=1, keepdims=True) * z
    flat = np.linalg.norm(x, axis=1) < _TANGENT_MIN
    approach = np.array([0.0, 0.0, 1.0])
    x[flat] = approach - np.outer(z[flat] @ approach, np.ones(3)) * z[flat]
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    rotation = np.stack([x, np.cross(z, x), z], axis=2)
    quats = np.array([geo.quat_from_matrix(matrix) for matrix in rotation])
    return np.concatenate([points, quats], axis=1)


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


def _free_candidates(cloud: ToolObservation) -> np.ndarray:
    """Indices of the cloud's points that face freely (remembered: clouds repeat per tool)."""
    key = cloud.points.tobytes() + cloud.normals.tobytes()
    if key not in _free_cache:
        if len(_free_cache) >= _FREE_CACHE_SIZE:
            _free_cache.pop(next(iter(_free_cache)))
        _free_cache[key] = np.flatnonzero(free_in_front(cloud.points, cloud.normals))
    return _free_cache[key]


class ToolAwareTransfer:
    """Seeded by the corrections' rigid offset, aligned by the tools' shapes and the contacts."""

    def __init__(self) -> None:
        self._offset_learner = RigidOffset()

    def __repr__(self) -> str:
        return "ToolAwareTransfer()"

    def fit(self, corrections: CorrectionMatrix, context: TransferContext) -> ToolTransform:
        """The transform that puts the replacement's working region where the source's was."""
        corrections = check_corrections(corrections)
        seed_transform = self._offset_learner.fit(corrections)
        seed = getattr(seed_transform, "offset", geo.IDENTITY_POSE)
        seed_fitted = isinstance(seed_transform, RigidOffsetTransform)
        base = {"learner": LEARNER_NAME, "seed_offset": seed, "seed_fitted": seed_fitted}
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
        work = working_frames(contacts.points.mean(axis=0)[None], direction[None])[0]
        cloud = context.replacement
        free = _free_candidates(cloud)
        if free.size == 0:
            return RigidOffsetTransform(
                seed, {**base, "model": "seed", "reason": "no surface of the tool faces freely"}
            )
        candidates = geo.compose(
            work, geo.inverse(working_frames(cloud.points[free], cloud.normals[free]))
        )
        distance, angle = geo.pose_distance(candidates, seed)
        cost = angle / ANGLE_SCALE + distance / DISTANCE_SCALE
        best = int(np.argmin(cost))
        return RigidOffsetTransform(
            candidates[best],
            {
                **base,
                "model": "working-region",
                "offset": candidates[best],
                "work_frame": work,
                "contacts": len(contacts.points),
                "free_candidates": int(free.size),
                "chosen_point": cloud.points[free[best]],
                "chosen_normal": cloud.normals[free[best]],
                "change_from_seed_mm": float(distance[best] * 1e3),
                "change_from_seed_deg": float(np.degrees(angle[best])),
            },
        )
