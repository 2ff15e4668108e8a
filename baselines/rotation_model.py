"""The paper's rotational tool transform model (Sec. 4.3, Eqs. 11-25 and 28): tooltip constraint.

Corrections that meet a tooltip constraint revolve the EE about the tooltip, each corrected
EE pointing a reference axis ``e`` at it.  Every correction is a ray (Eq. 13) in the frame
of its *original* EE pose: it starts at ``a = r_a⁻¹ (t_b − t_a)``, where the corrected EE
sits as seen from the original one, and follows ``n = p_q ⊗ [0, e] ⊗ p_q'`` with
``p_q = r_a⁻¹ ⊗ r_b``, the corrected EE's reference axis in that frame.  A rigidly held
tool's tooltip is fixed in the EE frame, so the rays meet at one centre θ_c - the tooltip
in the original EE frame - whatever each keyframe's orientation.  Where the original
orientation is the identity this is the paper's Eq. 13 on the correction differences
(p_t, p_q) literally; Eqs. 17-25 and 28 are then applied as printed with ``e`` in place of
the paper's x axis (``[0, 1, 0, 0]``, ``[θ_r, 0, 0]`` and ``b``).

Choices where the paper is ambiguous:

* Rays in the original EE frame, as above.  In the world frame (the translation difference
  ``t_b − t_a`` with the corrected EE's world axis) the centre moves with every change of
  keyframe orientation, and orientation-constraint corrections stop giving parallel rays:
  with 2° of orientation jitter, best-fit then chose the rotational model for 17 of 30
  synthetic orientation-constraint matrices.
* ``e`` is a parameter; in our TCP convention the approach axis +z points from the gripper
  toward a tool held straight out of the fingers.
* Eqs. 12 and 15: Levenberg-Marquardt (SciPy ``least_squares(method="lm")``) minimises
  ``Σ D²``; each ray contributes the 3-vector whose norm is Eq. 15 (same objective, smooth
  for LM), started from the closed-form least-squares intersection of the lines (Traa
  2013, the paper's ref. 26).  When that intersection lies ahead of every ray (all
  d > 0) it is already the minimum - D is never below the distance to the line and equals
  it there - so LM runs only otherwise (it returned the same centre to 1e-9 m, and the
  shortcut halves the fit time).
* A sample (or refit inlier set) whose rays are all within ``min_ray_angle`` of each other
  (parallel rays), or whose centre lies farther than ``max_radius`` from the rays' origins
  (nearly parallel rays push it to infinity; no tool reaches that far), does not
  determine a centre.
* Eq. 18: a correction whose ray points away from the centre (d ≤ 0) has infinite error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from tooltransfer_env import geometry as geo
from tooltransfer_env.geometry import Array

from .ransac import DegenerateSampleError

SAMPLE_SIZE = 3
"""n for the rotational model (Sec. 4.3.1)."""
THRESHOLD = 0.25
"""ε for the rotational model (Sec. 4.3.1), on Eq. 18's (D / d)²."""
DEFAULT_MIN_RAY_ANGLE = np.radians(5.0)
"""Rays all closer than this to each other (rad) are treated as parallel: 1° of ray noise
would then move the centre by more than a fifth of the radius."""
DEFAULT_MAX_RADIUS = 0.5
"""Largest plausible distance (m) between the EE and the tooltip it revolves about."""


@dataclass(frozen=True)
class RotationParameters:
    """θ of Eq. 11."""

    centre: Array
    """θ_c: the centre of rotation (m, in the original EE frame)."""
    radius: float
    """θ_r: mean distance of the rays' origins from the centre (Eq. 17)."""


def rotation_between(u: Array, v: Array) -> Array:
    """The shortest-arc rotation taking direction ``u`` to ``v`` (Eqs. 20 and 24).

    ``normalize([‖u‖‖v‖ + u·v, u × v])``; for opposite directions (where that is zero) a
    half-turn about an axis perpendicular to ``u``.  Vectorized over leading axes.
    """
    u, v = np.broadcast_arrays(u, v)
    lengths = np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1)
    quat = np.concatenate([(lengths + np.sum(u * v, axis=-1))[..., None], np.cross(u, v)], -1)
    norm = np.linalg.norm(quat, axis=-1, keepdims=True)
    opposite = norm[..., 0] <= 1e-9 * lengths
    if np.any(opposite):
        unit = u / np.linalg.norm(u, axis=-1, keepdims=True)
        helper = np.where(np.abs(unit[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        axis = np.cross(unit, helper)
        half_turn = np.concatenate([np.zeros((*axis.shape[:-1], 1)), axis], axis=-1)
        quat = np.where(opposite[..., None], half_turn, quat)
        norm = np.linalg.norm(quat, axis=-1, keepdims=True)
    return quat / norm


class RotationModel:
    """RANSAC model over K corrections for Eqs. 11-18, with sampling (Eqs. 19-25) and Eq. 28.

    Args:
        origins: ``(K, 3)`` ray origins a_i (corrected EE positions in the original EE frame).
        directions: ``(K, 3)`` unit ray directions n_i (in the same frame).
        min_ray_angle: rays closer than this (rad) count as parallel.
        max_radius: centres farther (m) than this from the rays' origins are rejected.
    """

    sample_size = SAMPLE_SIZE
    threshold = THRESHOLD

    def __init__(
        self,
        origins: Array,
        directions: Array,
        min_ray_angle: float = DEFAULT_MIN_RAY_ANGLE,
        max_radius: float = DEFAULT_MAX_RADIUS,
    ) -> None:
        self.origins = origins
        self.directions = directions
        self.min_ray_angle = min_ray_angle
        self.max_radius = max_radius
        # I − n nᵀ per ray: the Jacobian of Eq. 15's residual where d > 0.
        self._projectors = np.eye(3) - directions[:, :, None] * directions[:, None, :]

    def fit(self, indices: NDArray[np.intp]) -> RotationParameters:
        """Eqs. 12-17: the centre (Eq. 12 with Eq. 15's D, by LM), then the radius (Eq. 17)."""
        origins, directions = self.origins[indices], self.directions[indices]
        cosines = directions @ directions.T
        widest = float(np.arccos(np.clip(cosines.min(), -1.0, 1.0)))
        if widest < self.min_ray_angle:
            raise DegenerateSampleError(
                f"parallel rays (all within {np.degrees(self.min_ray_angle):.1f}°)"
            )
        projectors = self._projectors[indices]
        try:
            start = np.linalg.solve(
                projectors.sum(axis=0), np.einsum("kij,kj->i", projectors, origins)
            )
        except np.linalg.LinAlgError as error:
            raise DegenerateSampleError("rays do not determine an intersection") from error

        def residuals(centre: Array) -> Array:
            offset = centre - origins
            along = np.einsum("ki,ki->k", offset, directions)
            return (offset - np.where(along > 0, along, 0.0)[:, None] * directions).ravel()

        def jacobian(centre: Array) -> Array:
            along = np.einsum("ki,ki->k", centre - origins, directions)
            return np.where((along > 0)[:, None, None], projectors, np.eye(3)).reshape(-1, 3)

        centre = start
        if np.any(np.einsum("ki,ki->k", start - origins, directions) <= 0):
            solution = least_squares(residuals, start, jac=jacobian, method="lm")
            if not solution.success or not np.all(np.isfinite(solution.x)):
                raise DegenerateSampleError(f"Levenberg-Marquardt failed: {solution.message}")
            centre = solution.x
        radius = float(np.mean(np.linalg.norm(origins - centre, axis=1)))
        if radius > self.max_radius:
            raise DegenerateSampleError(
                f"centre {radius:.2f} m from the rays' origins, beyond max_radius "
                f"{self.max_radius} m (nearly parallel rays)"
            )
        return RotationParameters(centre, radius)

    def distances(self, centre: Array) -> tuple[Array, Array]:
        """Eqs. 15-16 for every ray: ``(D, d)``."""
        offset = centre - self.origins
        along = np.einsum("ki,ki->k", offset, self.directions)
        perpendicular = offset - along[:, None] * self.directions
        distance = np.where(
            along > 0, np.linalg.norm(perpendicular, axis=1), np.linalg.norm(offset, axis=1)
        )
        return distance, along

    def errors(self, parameters: RotationParameters) -> Array:
        """Eq. 18, ``(D / d)²``; infinite for rays pointing away from the centre (d ≤ 0)."""
        distance, along = self.distances(parameters.centre)
        safe = np.where(along > 0, along, 1.0)
        return np.where(along > 0, (distance / safe) ** 2, np.inf)

    def sample(
        self, parameters: RotationParameters, inliers: NDArray[np.intp], axis: Array
    ) -> tuple[Array, Array, float]:
        """Eqs. 19-25 and 28 with reference axis ``axis``: ``(t̄, q̄, Δ_rotation)``.

        ``(t̄, q̄)`` is a typical correction on the fitted sphere, in the original EE frame:
        the corrected EE at t̄ pointing ``axis`` at the centre.

        Raises:
            DegenerateSampleError: if every inlier sits at the centre (no direction).
        """
        spokes = self.origins[inliers] - parameters.centre  # a of Eq. 21
        spokes = spokes[np.linalg.norm(spokes, axis=1) > 1e-12]
        if spokes.shape[0] == 0:
            raise DegenerateSampleError("every inlier lies at the centre of rotation")
        spoke_rotations = rotation_between(axis * np.linalg.norm(spokes, axis=1)[:, None], spokes)
        average = geo.average_quaternions(spoke_rotations)  # Eq. 19
        translation = parameters.centre + geo.rotate(average, parameters.radius * axis)  # Eq. 22
        rotation = rotation_between(parameters.radius * axis, parameters.centre - translation)
        unit_spokes = geo.rotate(spoke_rotations, axis)  # Eq. 28's r_p ⊗ [0, e] ⊗ r_p'
        spread = float(1.0 - np.linalg.norm(unit_spokes.mean(axis=0)))
        return translation, rotation, spread
