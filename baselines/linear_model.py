"""The paper's linear tool transform model (Sec. 4.2, Eqs. 6-10 and 27): orientation constraint.

Corrections that meet an orientation constraint share one rotation difference while their
translation differences spread along a line.  The model's data are the corrections'
differences ``p_t = t_b − t_a`` (world frame) and ``p_q = r_a⁻¹ ⊗ r_b`` (see
:meth:`tooltransfer_env.learners.PaperTransform.differences`).

Choices where the paper is ambiguous:

* Eq. 6: θ_u is the leading eigenvector of the covariance of the *centred* translations
  (PCA, as the text says); the printed ``Σ = SᵀS / |S|`` omits the centring.  When the
  sampled translations coincide (variance below 1e-12 m²) there is no direction; the model
  is then the point θ_μ, its reconstruction error the distance to θ_μ and Δ_linear = 0.
  Its sign is fixed so that its largest component is positive (deterministic diagnostics).
* Eq. 7: q̄ is the Markley average (Eq. 9) of the *sample's* rotation differences, and the
  rotational term uses ``|q̄ · p_q|`` so that q and −q (the same rotation) score the same.
* Eq. 10: with θ̂_μ refitted on the inliers, z̄ = 0 and t̄ = θ̂_μ; it is computed as written.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tooltransfer_env import geometry as geo
from tooltransfer_env.geometry import Array

SAMPLE_SIZE = 2
"""n for the linear model (Sec. 4.2.1)."""
THRESHOLD = 0.01
"""ε for the linear model (Sec. 4.2.1); Eq. 7's error, dominated by metres off the line."""
ROTATION_WEIGHT = 1.0
"""γ in Eq. 7."""
_MIN_VARIANCE = 1e-12  # m²: below this the sampled translations have no principal direction


@dataclass(frozen=True)
class LinearParameters:
    """θ of Eq. 6 plus the average rotation q̄ that Eq. 7 compares against."""

    mean: Array
    """θ_μ: mean translation difference (m)."""
    direction: Array | None
    """θ_u: unit first principal direction, or None if the translations coincide."""
    rotation: Array
    """q̄: Markley average of the rotation differences (Eq. 9)."""


class LinearModel:
    """RANSAC model over K corrections for Eqs. 6-7, with sampling (Eqs. 9-10) and Eq. 27.

    Args:
        translations: ``(K, 3)`` translation differences p_t.
        rotations: ``(K, 4)`` rotation differences p_q (unit quaternions).
        rotation_weight: γ in Eq. 7.
    """

    sample_size = SAMPLE_SIZE
    threshold = THRESHOLD

    def __init__(
        self, translations: Array, rotations: Array, rotation_weight: float = ROTATION_WEIGHT
    ) -> None:
        self.translations = translations
        self.rotations = rotations
        self.rotation_weight = rotation_weight

    def fit(self, indices: NDArray[np.intp]) -> LinearParameters:
        """Eq. 6 (PCA) on the corrections ``indices``, and their average rotation."""
        translations = self.translations[indices]
        mean = translations.mean(axis=0)
        centred = translations - mean
        values, vectors = np.linalg.eigh(centred.T @ centred / len(indices))
        direction = None
        if values[-1] > _MIN_VARIANCE:
            direction = vectors[:, -1]
            direction = direction * np.sign(direction[np.argmax(np.abs(direction))])
        return LinearParameters(mean, direction, geo.average_quaternions(self.rotations[indices]))

    def errors(self, parameters: LinearParameters) -> Array:
        """Eq. 7: distance from the line (m) plus γ (1 − |q̄ · p_q|)², for every correction."""
        offset = self.translations - parameters.mean
        if parameters.direction is not None:
            offset = offset - np.outer(offset @ parameters.direction, parameters.direction)
        agreement = np.abs(self.rotations @ parameters.rotation)
        return np.linalg.norm(offset, axis=1) + self.rotation_weight * (1.0 - agreement) ** 2

    def projections(self, parameters: LinearParameters, indices: NDArray[np.intp]) -> Array:
        """The z of Eqs. 10 and 27: inlier coordinates along θ_u (zeros without a line)."""
        if parameters.direction is None:
            return np.zeros(len(indices))
        return (self.translations[indices] - parameters.mean) @ parameters.direction

    def sample(
        self, parameters: LinearParameters, inliers: NDArray[np.intp]
    ) -> tuple[Array, Array]:
        """Eqs. 8-10: the transform ``(t̄, q̄)`` sampled from the fitted model."""
        rotation = geo.average_quaternions(self.rotations[inliers])
        translation = parameters.mean.copy()
        if parameters.direction is not None:
            translation += self.projections(parameters, inliers).mean() * parameters.direction
        return translation, rotation

    def spread(self, parameters: LinearParameters, inliers: NDArray[np.intp]) -> float:
        """Eq. 27: Δ_linear, the range (m) of the inliers' projections z."""
        return float(np.ptp(self.projections(parameters, inliers)))
