"""An upper bound, NOT a learner: the true EE-frame offset between the two tools.

The true transform comes from the tools' geometry (their grasps and tooltip frames), so it
is what a perfect learner could at best recover from perfect corrections.  ``fit`` ignores
the corrections' values; its diagnostics say ``"learned": False``.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import RigidOffsetTransform, ToolTransform, check_corrections

LEARNER_NAME = "ground-truth"
_NOTE = "upper bound from the tools' true geometry; not learned from the corrections"


class GroundTruthTransform:
    """Applies the true offset X (``p_b = p_a ∘ X``); an upper bound, not learned.

    Args:
        offset: the EE-frame pose X.  None: look it up at ``fit`` time from the matrix's
            ``task``, ``source_tool`` and ``replacement_tool`` (the correction task's
            transform; for across-task cells build :meth:`for_tools` with the demo task).
        description: where the offset came from, for the diagnostics.
    """

    def __init__(self, offset: ArrayLike | None = None, description: str = "given") -> None:
        self.offset = None if offset is None else geo.as_pose(offset, "ground-truth offset")
        if self.offset is not None and self.offset.shape != (geo.POSE_SIZE,):
            raise ValueError(f"offset must be one pose of shape (7,); got {self.offset.shape}")
        self.description = description

    def __repr__(self) -> str:
        return f"GroundTruthTransform(description={self.description!r})"

    @classmethod
    def for_tools(cls, task: str, source: str, replacement: str) -> GroundTruthTransform:
        """The true transform of ``task`` from tool ``source`` to tool ``replacement``."""
        from tooltransfer_env.tools.ground_truth import true_transform  # tools sit above us

        return cls(true_transform(task, source, replacement), f"{task}: {source} -> {replacement}")

    def fit(self, corrections: CorrectionMatrix) -> ToolTransform:
        """The true offset, whatever the corrections say (their metadata names the tools)."""
        corrections = check_corrections(corrections)
        truth = self
        if truth.offset is None:
            names = (corrections.task, corrections.source_tool, corrections.replacement_tool)
            if not all(names):
                raise ValueError(
                    "GroundTruthTransform() without an offset needs the matrix's task, "
                    f"source_tool and replacement_tool; got {names}"
                )
            truth = self.for_tools(*names)
        return RigidOffsetTransform(
            truth.offset,
            {
                "learner": LEARNER_NAME,
                "model": "ground-truth",
                "learned": False,
                "note": _NOTE,
                "offset": truth.offset,
                "source": truth.description,
            },
        )
