"""Transfer by correction as published (Fitzgerald et al., AAMAS 2019, Sec. 4).

Two RANSAC models are fitted to the corrections - the linear model (orientation
constraint, :mod:`.linear_model`) and the rotational model (tooltip constraint,
:mod:`.rotation_model`) - and one is chosen by the best-fit metric (Eqs. 26-28).  The chosen
model's sample ``(t̂, r̂)`` is applied to every pose by Eq. 4, ``p_b = <t_a + t̂, r_a ⊗ r̂>``.

A correction's *difference* (the paper's p_t, p_q) is the pair that Eq. 4 needs to map
C_a onto C_b: ``p_t = t_b − t_a`` (world frame) and ``p_q = r_a⁻¹ ⊗ r_b`` (EE frame).  The
linear model works on these and returns Eq. 4's ``(t̂, r̂) = (t̄, q̄)`` (Eq. 8) directly.  The
rotational model's rays live in the original EE frame (see :mod:`.rotation_model`); its
sample ``(t̄, q̄)`` (Eqs. 22-25) is a correction in that frame, so ``r̂ = q̄`` and
``t̂ = r̄_a ⊗ t̄ ⊗ r̄_a'`` with r̄_a the Markley average of the inliers' original orientations
(exact where the trajectory keeps that orientation).  The other ambiguities are settled
in the model modules' docstrings.

Best-fit (Eq. 26) compares Δ_linear (Eq. 27, metres) with Δ_rotation (Eq. 28, unitless) as
the paper does.  If one model cannot be fitted the other is used; if neither can, or every
correction left its pose unchanged, the result is the identity with the reason in its
diagnostics.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import (
    PaperTransform,
    ToolTransform,
    check_corrections,
    identity_fallback,
)
from tooltransfer_env.validation import check_choice

from .linear_model import LinearModel
from .ransac import DegenerateSampleError, RansacFailure, ransac
from .rotation_model import DEFAULT_MAX_RADIUS, DEFAULT_MIN_RAY_ANGLE, RotationModel
from .rows import unchanged

MODELS = ("linear", "rotation", "best-fit")
"""The models :class:`TransferByCorrection` can use."""
DEFAULT_RAY_AXIS = (0.0, 0.0, 1.0)
"""The EE axis that points at the tooltip (Eq. 13): the TCP approach axis +z."""
LEARNER_NAME = "transfer-by-correction"


class TransferByCorrection:
    """The paper's learner: linear, rotational or best-fit tool transform model.

    Args:
        model: ``"linear"``, ``"rotation"`` or ``"best-fit"`` (Eq. 26).
        seed: seeds ``np.random.default_rng``, the source of every RANSAC sample.
        ray_axis: the EE-frame axis that points from the gripper at the tooltip (Eq. 13);
            the paper's robot used x, our TCP convention makes it the approach axis +z.
        min_ray_angle: rays closer than this (rad) are parallel and fix no centre.
        max_radius: centres farther than this (m) from the EE are rejected.
    """

    def __init__(
        self,
        model: str = "best-fit",
        seed: int = 0,
        ray_axis: ArrayLike = DEFAULT_RAY_AXIS,
        min_ray_angle: float = DEFAULT_MIN_RAY_ANGLE,
        max_radius: float = DEFAULT_MAX_RADIUS,
    ) -> None:
        self.model = check_choice("model", model, MODELS)
        self.seed = int(seed)
        axis = geo.as_vector(ray_axis, "ray_axis")
        if axis.shape != (3,) or np.linalg.norm(axis) < 1e-9:
            raise ValueError(f"ray_axis must be one non-zero 3-vector; got {ray_axis}")
        self.ray_axis = axis / np.linalg.norm(axis)
        if not (0 <= min_ray_angle < np.pi and max_radius > 0):
            raise ValueError("min_ray_angle must be in [0, π) rad and max_radius > 0 m")
        self.min_ray_angle = float(min_ray_angle)
        self.max_radius = float(max_radius)

    def __repr__(self) -> str:
        return f"TransferByCorrection(model={self.model!r}, seed={self.seed})"

    def fit(self, corrections: CorrectionMatrix) -> ToolTransform:
        """Fit the configured model(s) and return Eq. 4's transform (or the identity)."""
        corrections = check_corrections(corrections)
        context = {"requested_model": self.model, "seed": self.seed}
        if unchanged(corrections):
            return identity_fallback(
                LEARNER_NAME, "no correction changed its pose; nothing to learn", **context
            )
        translations, rotations = PaperTransform.differences(corrections)
        linear_seed, rotation_seed = np.random.SeedSequence(self.seed).spawn(2)
        fits: dict[str, dict[str, Any]] = {}
        if self.model in ("linear", "best-fit"):
            fits["linear"] = self._fit_linear(
                translations, rotations, np.random.default_rng(linear_seed)
            )
        if self.model in ("rotation", "best-fit"):
            fits["rotation"] = self._fit_rotation(
                corrections, rotations, np.random.default_rng(rotation_seed)
            )
        context.update(
            {
                "delta_linear": fits.get("linear", {}).get("delta"),
                "delta_rotation": fits.get("rotation", {}).get("delta"),
                "iterations": {name: fit["iterations"] for name, fit in fits.items()},
                "models": {name: _public(fit) for name, fit in fits.items()},
            }
        )
        fitted = [name for name, fit in fits.items() if "reason" not in fit]
        if not fitted:
            reasons = "; ".join(f"{name}: {fit['reason']}" for name, fit in fits.items())
            return identity_fallback(LEARNER_NAME, reasons, **context)
        if len(fitted) == 2:
            chosen = "linear" if context["delta_linear"] < context["delta_rotation"] else "rotation"
            selection = f"Eq. 26: Δ_linear {'<' if chosen == 'linear' else '>='} Δ_rotation"
        else:
            chosen = fitted[0]
            failed = [
                f"{name} model failed ({fit['reason']})"
                for name, fit in fits.items()
                if "reason" in fit
            ]
            selection = f"{'; '.join(failed)}; using {chosen}" if failed else "requested"
        fit = fits[chosen]
        return PaperTransform(
            fit["t_hat"],
            fit["r_hat"],
            {
                "learner": LEARNER_NAME,
                "model": chosen,
                "selection": selection,
                "t_hat": fit["t_hat"],
                "r_hat": fit["r_hat"],
                "inliers": fit["inliers"],
                "parameters": fit["parameters"],
                **context,
            },
        )

    @staticmethod
    def _fit_linear(
        translations: np.ndarray, rotations: np.ndarray, rng: np.random.Generator
    ) -> dict[str, Any]:
        model = LinearModel(translations, rotations)
        result = ransac(model, len(translations), rng)
        if isinstance(result, RansacFailure):
            return {"reason": result.reason, "iterations": result.iterations, "delta": None}
        t_hat, r_hat = model.sample(result.parameters, result.inliers)
        return {
            "t_hat": t_hat,
            "r_hat": r_hat,
            "inliers": result.inliers,
            "delta": model.spread(result.parameters, result.inliers),
            "iterations": result.iterations,
            "consensus_iterations": result.consensus_iterations,
            "mean_error": result.mean_error,
            "parameters": {
                "mean": result.parameters.mean,
                "direction": result.parameters.direction,
                "rotation": result.parameters.rotation,
            },
        }

    def _fit_rotation(
        self, corrections: CorrectionMatrix, rotations: np.ndarray, rng: np.random.Generator
    ) -> dict[str, Any]:
        original = corrections.original
        origins = geo.rotate(
            geo.conjugate(original[:, 3:]), corrections.corrected[:, :3] - original[:, :3]
        )
        directions = geo.rotate(rotations, self.ray_axis)
        model = RotationModel(origins, directions, self.min_ray_angle, self.max_radius)
        result = ransac(model, len(origins), rng)
        if isinstance(result, RansacFailure):
            return {"reason": result.reason, "iterations": result.iterations, "delta": None}
        try:
            translation, r_hat, delta = model.sample(
                result.parameters, result.inliers, self.ray_axis
            )
        except DegenerateSampleError as error:
            return {"reason": str(error), "iterations": result.iterations, "delta": None}
        mean_original = geo.average_quaternions(original[result.inliers, 3:])
        return {
            "t_hat": geo.rotate(mean_original, translation),
            "r_hat": geo.canonical(r_hat),
            "inliers": result.inliers,
            "delta": delta,
            "iterations": result.iterations,
            "consensus_iterations": result.consensus_iterations,
            "mean_error": result.mean_error,
            "parameters": {
                "centre": result.parameters.centre,
                "radius": result.parameters.radius,
                "ray_axis": self.ray_axis,
                "sample_translation_ee": translation,
                "mean_original_orientation": mean_original,
            },
        }


def _public(fit: dict[str, Any]) -> dict[str, Any]:
    """A model's fit for the diagnostics (everything but what the top level repeats)."""
    return {key: value for key, value in fit.items() if key not in ("t_hat", "r_hat")}
