"""Learners that map a correction matrix to a tool transform.

Built-in learners, by the names the benchmark uses (:data:`BUILTIN_LEARNERS`):

========================  ==============================================================
``no-tf``                 :class:`NoTransform`: the untransformed trajectory (paper "No TF")
``linear``                :class:`TransferByCorrection` with the linear model (Sec. 4.2)
``rotation``              :class:`TransferByCorrection` with the rotational model (4.3)
``best-fit``              :class:`TransferByCorrection` choosing by Eq. 26 (Sec. 4.4)
``rigid-offset``          :class:`RigidOffset`: robust EE-frame offset ``C_b ≈ C_a ∘ X``
``mean-correction``       :class:`MeanCorrection`: Eq. 4 with the average correction
``tool-aware``            :class:`ToolAwareTransfer`: moves the target task's working
                          region between the tools (takes a ``TransferContext``)
``part-matching``         :class:`PartMatchingTransfer`: finds the replacement's part that
                          relates to the corrected one as the source's parts relate (takes
                          a ``TransferContext``; fits several tasks' matrices at once)
``shape-only``            :class:`ToolAwareTransfer` ignoring the corrections: the
                          replacement's nearest free surface as held, turned onto the
                          source's contacts (a probe of what the context alone gives)
``surface-search``        :class:`SurfaceSearch`: tries the replacement's surfaces on the
                          target task (the trial-and-error track, ``--trials``)
``ground-truth``          :class:`GroundTruthTransform`: the true offset - an upper bound,
                          not learned
========================  ==============================================================

:func:`load_learner` resolves one of these names or ``"module:Class"`` for a user's learner.
"""

from __future__ import annotations

from collections.abc import Callable

from tooltransfer_env.learners import Learner
from tooltransfer_env.validation import load_class_instance

from .ground_truth import GroundTruthTransform
from .mean_correction import MeanCorrection
from .no_transform import NoTransform
from .part_matching import PartMatchingTransfer
from .rigid_offset import RigidOffset
from .surface_search import SurfaceSearch
from .tool_aware import ToolAwareTransfer
from .transfer_by_correction import TransferByCorrection

__all__ = [
    "BUILTIN_LEARNERS",
    "GroundTruthTransform",
    "MeanCorrection",
    "NoTransform",
    "PartMatchingTransfer",
    "RigidOffset",
    "SurfaceSearch",
    "ToolAwareTransfer",
    "TransferByCorrection",
    "load_learner",
]


def _transfer_by_correction(model: str) -> Callable[[], Learner]:
    def factory() -> Learner:
        return TransferByCorrection(model=model)

    factory.__doc__ = f"TransferByCorrection(model={model!r})"
    return factory


def _shape_only() -> Learner:
    """The shape-only probe: ``ToolAwareTransfer(use_corrections=False)``."""
    return ToolAwareTransfer(use_corrections=False)


BUILTIN_LEARNERS: dict[str, Callable[[], Learner]] = {
    "no-tf": NoTransform,
    "linear": _transfer_by_correction("linear"),
    "rotation": _transfer_by_correction("rotation"),
    "best-fit": _transfer_by_correction("best-fit"),
    "rigid-offset": RigidOffset,
    "mean-correction": MeanCorrection,
    "tool-aware": ToolAwareTransfer,
    "part-matching": PartMatchingTransfer,
    "shape-only": _shape_only,
    "surface-search": SurfaceSearch,
    "ground-truth": GroundTruthTransform,
}
"""Learner name → factory with no arguments (seed 0 for the paper's RANSAC learners)."""


def load_learner(spec: str) -> Learner:
    """A learner from a built-in name or ``"module:Class"`` (instantiated without arguments).

    Raises:
        ValueError: unknown name, unimportable module, missing class, or an object without
            ``fit``; the message lists the built-in names.
    """
    valid = f"valid learners: {', '.join(BUILTIN_LEARNERS)}, or 'module:Class'"
    if spec in BUILTIN_LEARNERS:
        return BUILTIN_LEARNERS[spec]()
    learner = load_class_instance(spec, "learner", valid)
    if not isinstance(learner, Learner):
        raise ValueError(f"{spec!r} has no fit(corrections) method, so it is not a learner")
    return learner
