"""Which corrections carry information about the tool transform, and whether any does."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import IdentityTransform, identity_fallback


def unchanged(corrections: CorrectionMatrix) -> bool:
    """Whether every corrected pose equals its original (the teacher changed nothing)."""
    return not corrections.changed_rows().any()


def corrected_rows(corrections: CorrectionMatrix) -> tuple[NDArray[np.intp], str]:
    """Indices of the keyframes the teacher corrected, and how they were known.

    The paper omits unconstrained keyframes from the tool transform model (Sec. 4.1); the
    robot knows which poses were confirmed without a correction.  ``corrected_mask`` says so
    where the matrix has it; otherwise a row counts as corrected if its pose changed
    (:meth:`CorrectionMatrix.corrected_rows`).
    """
    how = "corrected_mask" if corrections.corrected_mask is not None else "pose changed"
    return np.flatnonzero(corrections.corrected_rows()), f"corrected keyframes ({how})"


def informative_rows(
    corrections: CorrectionMatrix, use_metadata: bool = True
) -> tuple[NDArray[np.intp], str]:
    """Indices of the corrections to learn from, and how they were chosen.

    With ``use_metadata`` the rows are the keyframes labelled constrained (``constraints``
    not ``"free"``) or, without labels, the ones the teacher changed (``corrected_mask``);
    keyframes flagged unreachable (their confirmed pose is a compromise) are dropped.
    Without metadata, or with ``use_metadata=False``, every row is used.
    """
    keep = np.ones(len(corrections), dtype=bool)
    how = ["all keyframes"]
    if use_metadata and corrections.constraints is not None:
        keep = np.array([label != "free" for label in corrections.constraints])
        how = ["constrained keyframes"]
    elif use_metadata and corrections.corrected_mask is not None:
        keep = corrections.corrected_mask.copy()
        how = ["corrected keyframes"]
    if use_metadata and corrections.reachable is not None:
        keep &= corrections.reachable
        how.append("reachable")
    return np.flatnonzero(keep), ", ".join(how)


def rows_to_learn(
    corrections: CorrectionMatrix, use_metadata: bool, learner: str
) -> tuple[NDArray[np.intp], dict[str, Any], IdentityTransform | None]:
    """The rows ``learner`` fits, their diagnostics, and the identity when it has none.

    The third item is None when there is something to fit; otherwise it is the identity
    transform whose diagnostics say why (no correction changed a pose, or no row selected).
    """
    rows, selection = informative_rows(corrections, use_metadata)
    context: dict[str, Any] = {"rows": rows, "selection": selection}
    if unchanged(corrections):
        reason = "no correction changed its pose; nothing to learn"
    elif rows.size == 0:
        reason = f"no rows selected ({selection})"
    else:
        return rows, context, None
    return rows, context, identity_fallback(learner, reason, **context)
