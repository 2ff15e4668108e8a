"""The paper's "No TF" baseline: the source tool's trajectory, unchanged."""

from __future__ import annotations

from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import IdentityTransform, ToolTransform, check_corrections

LEARNER_NAME = "no-tf"


class NoTransform:
    """Ignores the corrections and returns the identity transform."""

    def __repr__(self) -> str:
        return "NoTransform()"

    def fit(self, corrections: CorrectionMatrix) -> ToolTransform:
        """The identity, whatever the corrections."""
        check_corrections(corrections)
        return IdentityTransform({"learner": LEARNER_NAME, "model": "identity"})
