"""A robust rigid EE-frame offset: the relation of two rigidly held tools (beyond the paper).

If the replacement tool is held rigidly, moving the gripper by a fixed offset X in its own
frame makes the new tooltip take the old tooltip's pose: ``C_b = C_a ∘ X`` for every
correction.  Each correction gives one estimate ``X_i = C_a⁻¹ ∘ C_b``; RANSAC over these
(each row is a hypothesis: every row up to :data:`MAX_HYPOTHESES` rows, a seeded sample of
that many beyond, so the fit stays linear in K) keeps the largest set of estimates within a
position and an angle tolerance of one hypothesis, and the estimate is the
mean translation plus the Markley average rotation of that set, refined until the set is
stable.  Unlike the paper's Eq. 4 the offset turns with the gripper, so one X serves every
orientation along a trajectory.
"""

from __future__ import annotations

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import (
    RigidOffsetTransform,
    ToolTransform,
    check_corrections,
    identity_fallback,
)

from .rows import rows_to_learn

LEARNER_NAME = "rigid-offset"
DEFAULT_POSITION_TOLERANCE = 0.03
"""Largest position difference (m) of an inlier estimate: ~3.4σ of 8 mm per-axis noise."""
DEFAULT_ANGLE_TOLERANCE = np.radians(15.0)
"""Largest angle (rad) of an inlier estimate: ~3.4σ of 4° per-axis rotation noise."""
MAX_HYPOTHESES = 64
"""Most rows tried as hypotheses: with half the rows inliers, 64 random ones all miss with
probability 0.5⁶⁴."""
_REFINEMENTS = 5


class RigidOffset:
    """Robust estimate of X with ``C_b ≈ C_a ∘ X`` from the corrections alone.

    Args:
        position_tolerance: inlier position tolerance (m).
        angle_tolerance: inlier angle tolerance (rad).
        min_inlier_fraction: the inliers must be at least this fraction of the rows used,
            otherwise the corrections disagree and the result is the identity.
        use_metadata: learn only from keyframes the metadata marks as constrained (or
            corrected) and reachable; see :func:`.rows.informative_rows`.
        seed: seeds the sample of hypotheses when there are more than MAX_HYPOTHESES rows.
    """

    def __init__(
        self,
        position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
        angle_tolerance: float = DEFAULT_ANGLE_TOLERANCE,
        min_inlier_fraction: float = 0.5,
        use_metadata: bool = True,
        seed: int = 0,
    ) -> None:
        if not (position_tolerance > 0 and angle_tolerance > 0 and 0 < min_inlier_fraction <= 1):
            raise ValueError(
                "position_tolerance and angle_tolerance must be > 0 and "
                f"min_inlier_fraction in (0, 1]; got {position_tolerance}, {angle_tolerance}, "
                f"{min_inlier_fraction}"
            )
        self.position_tolerance = float(position_tolerance)
        self.angle_tolerance = float(angle_tolerance)
        self.min_inlier_fraction = float(min_inlier_fraction)
        self.use_metadata = bool(use_metadata)
        self.seed = int(seed)

    def __repr__(self) -> str:
        return (
            f"RigidOffset(position_tolerance={self.position_tolerance}, "
            f"angle_tolerance={self.angle_tolerance:.4f}, use_metadata={self.use_metadata})"
        )

    def fit(self, corrections: CorrectionMatrix) -> ToolTransform:
        """Estimate X robustly; the identity (with the reason) if the corrections disagree."""
        corrections = check_corrections(corrections)
        rows, context, nothing_to_learn = rows_to_learn(
            corrections, self.use_metadata, LEARNER_NAME
        )
        if nothing_to_learn is not None:
            return nothing_to_learn
        estimates = RigidOffsetTransform.offsets(corrections)[rows]
        hypotheses = self._hypotheses(len(estimates))
        inliers = self._largest_agreement(estimates, hypotheses)
        offset = self._average(estimates[inliers])
        for _ in range(_REFINEMENTS):
            within = np.flatnonzero(self._close(estimates, offset))
            if within.size == 0 or np.array_equal(within, inliers):
                break
            inliers, offset = within, self._average(estimates[within])
        if inliers.size < self.min_inlier_fraction * rows.size:
            return identity_fallback(
                LEARNER_NAME,
                f"corrections disagree: largest consistent set {inliers.size} of {rows.size}",
                **context,
            )
        position_error, angle_error = geo.pose_distance(estimates[inliers], offset)
        return RigidOffsetTransform(
            offset,
            {
                "learner": LEARNER_NAME,
                "model": "rigid-offset",
                "offset": offset,
                "inliers": rows[inliers],
                "hypotheses": hypotheses.size,
                "residual_position_rms": float(np.sqrt(np.mean(position_error**2))),
                "residual_angle_rms": float(np.sqrt(np.mean(angle_error**2))),
                **context,
            },
        )

    def _close(self, estimates: np.ndarray, offset: np.ndarray) -> np.ndarray:
        position, angle = geo.pose_distance(estimates, offset)
        return (position < self.position_tolerance) & (angle < self.angle_tolerance)

    def _hypotheses(self, count: int) -> np.ndarray:
        """Rows tried as hypotheses: all of them, or a seeded sample of MAX_HYPOTHESES."""
        if count <= MAX_HYPOTHESES:
            return np.arange(count)
        rng = np.random.default_rng(self.seed)
        return np.sort(rng.choice(count, MAX_HYPOTHESES, replace=False))

    def _largest_agreement(self, estimates: np.ndarray, hypotheses: np.ndarray) -> np.ndarray:
        """Inliers of the hypothesis that agrees with most rows (ties: the tighter one)."""
        chosen = estimates[hypotheses]
        position = np.linalg.norm(chosen[:, None, :3] - estimates[None, :, :3], axis=2)
        angle = 2.0 * np.arccos(np.clip(np.abs(chosen[:, 3:] @ estimates[:, 3:].T), 0.0, 1.0))
        close = (position < self.position_tolerance) & (angle < self.angle_tolerance)
        spread = np.where(
            close, position / self.position_tolerance + angle / self.angle_tolerance, 0.0
        ).sum(axis=1)
        best = min(range(len(hypotheses)), key=lambda row: (-close[row].sum(), spread[row]))
        return np.flatnonzero(close[best])

    @staticmethod
    def _average(estimates: np.ndarray) -> np.ndarray:
        return geo.make_pose(
            estimates[:, :3].mean(axis=0), geo.average_quaternions(estimates[:, 3:])
        )
