"""Transfer by correction (Fitzgerald et al., AAMAS 2019, Sec. 4), with typed fit results.

Two RANSAC models are fitted to the corrections - the linear model (orientation
constraint, :mod:`.linear_model`) and the rotational model (tooltip constraint,
:mod:`.rotation_model`) - and one is chosen by the best-fit metric (Eqs. 26-28).  The chosen
model's sample ``(t̂, r̂)`` is applied to every pose by Eq. 4, ``p_b = <t_a + t̂, r_a ⊗ r̂>``.

Rows: only the keyframes the teacher corrected enter either model.  The paper omits
unconstrained keyframes from the tool transform model (Sec. 4.1), and its teacher confirmed
them without a correction; as zero-difference rows they would otherwise form a consensus
set of their own (5 of 10 hook keyframes meet d = 0.5 exactly, Δ_linear = 0, and best-fit
returns the identity).  If no keyframe was corrected the result is the identity.

A correction's *difference* (the paper's p_t, p_q) is the pair that Eq. 4 needs to map
C_a onto C_b: ``p_t = t_b − t_a`` (world frame) and ``p_q = r_a⁻¹ ⊗ r_b`` (EE frame).  The
linear model works on these and returns Eq. 4's ``(t̂, r̂) = (t̄, q̄)`` (Eq. 8) directly.  The
rotational model works in each correction's original EE frame; its sample ``(t̄, q̄)`` is a
correction in that frame, so ``r̂ = q̄`` and ``t̂ = r̄_a ⊗ t̄ ⊗ r̄_a'`` with r̄_a the Markley
average of the inliers' original orientations (exact where the trajectory keeps that
orientation).

Best-fit (Eq. 26) compares Δ_linear (Eq. 27, metres) with Δ_rotation (Eq. 28, unitless) as
the paper does.  If one model cannot be fitted the other is used; if neither can, the result
is the identity.  :meth:`TransferByCorrection.fit_models` returns the typed
:class:`TransferFit`; ``fit`` turns it into the transform, with the fit as diagnostics.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Generic, TypeVar

import numpy as np
from numpy.typing import NDArray

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.geometry import Array
from tooltransfer_env.learners import (
    PaperTransform,
    ToolTransform,
    check_corrections,
    identity_fallback,
)
from tooltransfer_env.validation import check_choice

from .linear_model import LinearModel, LinearParameters
from .ransac import DegenerateSampleError, RansacFailure, RansacResult, ransac
from .rotation_model import (
    DEFAULT_MAX_RADIUS,
    DEFAULT_MIN_ROTATION,
    RotationModel,
    RotationParameters,
)
from .rows import corrected_rows, unchanged

MODELS = ("linear", "rotation", "best-fit")
"""The models :class:`TransferByCorrection` can use."""
LEARNER_NAME = "transfer-by-correction"

Parameters = TypeVar("Parameters", LinearParameters, RotationParameters)


@dataclass(frozen=True)
class ModelFit(Generic[Parameters]):
    """One model's RANSAC fit and the Eq. 4 sample drawn from it, or why there is none."""

    model: str
    """``"linear"`` or ``"rotation"``."""
    iterations: int
    """RANSAC iterations run (Eq. 5)."""
    failure: str | None = None
    """Why the model could not be fitted; None if it was."""
    parameters: Parameters | None = None
    inliers: NDArray[np.intp] | None = None
    """Inlier rows, as indices into the correction matrix."""
    delta: float | None = None
    """Δ_linear (Eq. 27, m) or Δ_rotation (Eq. 28, unitless)."""
    t_hat: Array | None = None
    """Eq. 4's t̂ (m, world frame)."""
    r_hat: Array | None = None
    """Eq. 4's r̂ (EE-frame rotation, unit quaternion)."""
    consensus_iterations: int = 0
    """Iterations whose inliers reached the fraction d."""
    mean_error: float | None = None
    """Mean error of the inliers (the model's error function)."""

    @property
    def fitted(self) -> bool:
        """Whether the model was fitted (no failure)."""
        return self.failure is None


@dataclass(frozen=True)
class TransferFit:
    """What transfer by correction found: both models' fits and the choice between them."""

    requested_model: str
    seed: int
    rows: NDArray[np.intp]
    """The corrected keyframes the models were fitted to (Sec. 4.1)."""
    row_selection: str
    linear: ModelFit[LinearParameters] | None
    rotation: ModelFit[RotationParameters] | None
    chosen: str | None
    """``"linear"``, ``"rotation"``, or None for the identity."""
    selection: str
    """Why ``chosen`` was chosen (Eq. 26, the only model that fitted, or the request)."""
    fallback_reason: str | None = None
    """Why the result is the identity; None otherwise."""

    @property
    def chosen_fit(self) -> ModelFit[Any] | None:
        """The fit of the chosen model, or None for the identity."""
        return None if self.chosen is None else getattr(self, self.chosen)

    def transform(self) -> ToolTransform:
        """Eq. 4 with the chosen model's sample, or the identity; the fit as diagnostics."""
        context = {
            "requested_model": self.requested_model,
            "seed": self.seed,
            "rows": self.rows,
            "row_selection": self.row_selection,
            "delta_linear": None if self.linear is None else self.linear.delta,
            "delta_rotation": None if self.rotation is None else self.rotation.delta,
            "iterations": {fit.model: fit.iterations for fit in self._fits()},
            "models": {fit.model: _public(fit) for fit in self._fits()},
        }
        fit = self.chosen_fit
        if fit is None:
            return identity_fallback(LEARNER_NAME, self.fallback_reason or "", **context)
        return PaperTransform(
            fit.t_hat,
            fit.r_hat,
            {
                "learner": LEARNER_NAME,
                "model": self.chosen,
                "selection": self.selection,
                "t_hat": fit.t_hat,
                "r_hat": fit.r_hat,
                "inliers": fit.inliers,
                "parameters": asdict(fit.parameters),
                **context,
            },
        )

    def _fits(self) -> list[ModelFit[Any]]:
        return [fit for fit in (self.linear, self.rotation) if fit is not None]


def _public(fit: ModelFit[Any]) -> dict[str, Any]:
    """A model's fit for the diagnostics (everything but what the top level repeats)."""
    public = asdict(fit)
    del public["t_hat"], public["r_hat"]
    return public


class TransferByCorrection:
    """The paper's learner: linear, rotational or best-fit tool transform model.

    Args:
        model: ``"linear"``, ``"rotation"`` or ``"best-fit"`` (Eq. 26).
        seed: seeds ``np.random.default_rng``, the source of every RANSAC sample.
        min_rotation: a rotational sample must revolve by at least this RMS angle (rad).
        max_radius: tooltips and centres farther than this (m) from the EE are rejected.
    """

    def __init__(
        self,
        model: str = "best-fit",
        seed: int = 0,
        min_rotation: float = DEFAULT_MIN_ROTATION,
        max_radius: float = DEFAULT_MAX_RADIUS,
    ) -> None:
        self.model = check_choice("model", model, MODELS)
        self.seed = int(seed)
        if not (0 <= min_rotation < np.pi and max_radius > 0):
            raise ValueError(
                f"min_rotation must be in [0, π) rad and max_radius > 0 m; "
                f"got {min_rotation}, {max_radius}"
            )
        self.min_rotation = float(min_rotation)
        self.max_radius = float(max_radius)

    def __repr__(self) -> str:
        return f"TransferByCorrection(model={self.model!r}, seed={self.seed})"

    def fit(self, corrections: CorrectionMatrix) -> ToolTransform:
        """Fit the configured model(s) and return Eq. 4's transform (or the identity)."""
        return self.fit_models(corrections).transform()

    def fit_models(self, corrections: CorrectionMatrix) -> TransferFit:
        """Both models' typed fits on the corrected rows, and the best-fit choice (Eq. 26)."""
        corrections = check_corrections(corrections)
        rows, row_selection = corrected_rows(corrections)
        nothing = None
        if rows.size == 0:
            nothing = (
                "no keyframe was corrected, nothing to learn (Sec. 4.1 omits uncorrected ones)"
            )
        elif unchanged(corrections):
            nothing = "no correction changed its pose; nothing to learn"
        if nothing is not None:
            return TransferFit(
                self.model, self.seed, rows, row_selection, None, None, None, "", nothing
            )
        linear_seed, rotation_seed = np.random.SeedSequence(self.seed).spawn(2)
        linear = rotation = None
        if self.model in ("linear", "best-fit"):
            linear = self._fit_linear(corrections, rows, np.random.default_rng(linear_seed))
        if self.model in ("rotation", "best-fit"):
            rotation = self._fit_rotation(corrections, rows, np.random.default_rng(rotation_seed))
        fitted = [fit for fit in (linear, rotation) if fit is not None and fit.fitted]
        failed = [fit for fit in (linear, rotation) if fit is not None and not fit.fitted]
        failures = "; ".join(f"{fit.model} model failed ({fit.failure})" for fit in failed)
        if not fitted:
            return TransferFit(
                self.model, self.seed, rows, row_selection, linear, rotation, None, "", failures
            )
        if len(fitted) == 2:
            chosen = "linear" if linear.delta < rotation.delta else "rotation"
            selection = f"Eq. 26: Δ_linear {'<' if chosen == 'linear' else '>='} Δ_rotation"
        else:
            chosen = fitted[0].model
            selection = f"{failures}; using {chosen}" if failed else "requested"
        return TransferFit(
            self.model, self.seed, rows, row_selection, linear, rotation, chosen, selection
        )

    @staticmethod
    def _fit_linear(
        corrections: CorrectionMatrix, rows: NDArray[np.intp], rng: np.random.Generator
    ) -> ModelFit[LinearParameters]:
        model = linear_model(corrections, rows)
        result = ransac(model, rows.size, rng)
        if isinstance(result, RansacFailure):
            return ModelFit("linear", result.iterations, result.reason)
        t_hat, r_hat = model.sample(result.parameters, result.inliers)
        return _model_fit(
            "linear", result, rows, model.spread(result.parameters, result.inliers), t_hat, r_hat
        )

    def _fit_rotation(
        self, corrections: CorrectionMatrix, rows: NDArray[np.intp], rng: np.random.Generator
    ) -> ModelFit[RotationParameters]:
        original = corrections.original[rows]
        model = rotation_model(corrections, rows, self.min_rotation, self.max_radius)
        result = ransac(model, rows.size, rng)
        if isinstance(result, RansacFailure):
            return ModelFit("rotation", result.iterations, result.reason)
        try:
            translation, r_hat, delta = model.sample(result.parameters, result.inliers)
        except DegenerateSampleError as error:
            return ModelFit("rotation", result.iterations, str(error))
        mean_original = geo.average_quaternions(original[result.inliers, 3:])
        t_hat = geo.rotate(mean_original, translation)
        return _model_fit("rotation", result, rows, delta, t_hat, geo.canonical(r_hat))


def linear_model(corrections: CorrectionMatrix, rows: NDArray[np.intp]) -> LinearModel:
    """The linear model (Sec. 4.2) over the corrections ``rows``, before RANSAC."""
    translations, rotations = PaperTransform.differences(corrections)
    return LinearModel(translations[rows], rotations[rows])


def rotation_model(
    corrections: CorrectionMatrix,
    rows: NDArray[np.intp],
    min_rotation: float = DEFAULT_MIN_ROTATION,
    max_radius: float = DEFAULT_MAX_RADIUS,
) -> RotationModel:
    """The rotational model (Sec. 4.3, fixed-point form) over the corrections ``rows``."""
    original = corrections.original[rows]
    origins = geo.rotate(
        geo.conjugate(original[:, 3:]), corrections.corrected[rows, :3] - original[:, :3]
    )
    _, rotations = PaperTransform.differences(corrections)
    return RotationModel(origins, rotations[rows], min_rotation, max_radius)


def _model_fit(
    name: str,
    result: RansacResult[Any],
    rows: NDArray[np.intp],
    delta: float,
    t_hat: Array,
    r_hat: Array,
) -> ModelFit[Any]:
    return ModelFit(
        name,
        result.iterations,
        parameters=result.parameters,
        inliers=rows[result.inliers],
        delta=delta,
        t_hat=t_hat,
        r_hat=r_hat,
        consensus_iterations=result.consensus_iterations,
        mean_error=result.mean_error,
    )
