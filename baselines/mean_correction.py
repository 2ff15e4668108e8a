"""The average correction applied by Eq. 4: the paper's transform form without its models.

``t̂`` is the mean translation difference and ``r̂`` the Markley average rotation difference
of the informative corrections (:func:`.rows.informative_rows`).  No RANSAC, no model
choice: an ablation that shows what the paper's two models add over plain averaging.
"""

from __future__ import annotations

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import (
    PaperTransform,
    ToolTransform,
    check_corrections,
)

from .rows import rows_to_learn

LEARNER_NAME = "mean-correction"


class MeanCorrection:
    """Eq. 4 with the mean translation and the average rotation of the corrections.

    Args:
        use_metadata: average only keyframes marked constrained (or corrected) and
            reachable; otherwise all of them.
    """

    def __init__(self, use_metadata: bool = True) -> None:
        self.use_metadata = bool(use_metadata)

    def __repr__(self) -> str:
        return f"MeanCorrection(use_metadata={self.use_metadata})"

    def fit(self, corrections: CorrectionMatrix) -> ToolTransform:
        """Average the differences; the identity if there is nothing to average."""
        corrections = check_corrections(corrections)
        rows, context, nothing_to_learn = rows_to_learn(
            corrections, self.use_metadata, LEARNER_NAME
        )
        if nothing_to_learn is not None:
            return nothing_to_learn
        translations, rotations = PaperTransform.differences(corrections)
        t_hat = translations[rows].mean(axis=0)
        r_hat = geo.average_quaternions(rotations[rows])
        diagnostics = {"learner": LEARNER_NAME, "model": "mean", "t_hat": t_hat, "r_hat": r_hat}
        return PaperTransform(t_hat, r_hat, {**diagnostics, **context})
