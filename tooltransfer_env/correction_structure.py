"""The structure of a correction matrix per constraint type (the paper's Fig. 3 and 4).

The paper's two transform models exist for two structures of the corrections at one task
(a correction is the translation ``t_b − t_a`` in the world and the rotation ``r_a⁻¹ ⊗ r_b``
in the attempted EE frame, as in Eq. 4):

* orientation constraint (Fig. 3a): the rotations are shared, the translations spread along
  a line - small ``rotation_spread_deg``, large ``translation_spread_mm`` and small
  ``orthogonal_spread_mm``;
* tooltip constraint (Fig. 3b): the EE revolves about the tooltip - the rotations spread, and
  one point fixed to the tool lands on one point of the attempted EE frame in every row:
  small ``fixed_point_residual_mm`` while ``rotation_spread_deg`` is large.

:func:`correction_structure` measures these for the corrected rows of each constraint type;
:func:`structure_columns` flattens them into record columns for the benchmark grid.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.plan import CONSTRAINTS


@dataclass(frozen=True)
class ConstraintStructure:
    """Spreads of the corrected rows of one constraint type (NaN where too few rows)."""

    constraint: str
    """The constraint type (:data:`tooltransfer_env.plan.CONSTRAINTS`)."""
    rows: int
    """Number of corrected rows of that type."""
    rotation_spread_deg: float
    """RMS angle (°) of the correction rotations from their average (≥ 2 rows)."""
    translation_spread_mm: float
    """Standard deviation (mm) of the correction translations along their first principal
    axis (≥ 2 rows)."""
    orthogonal_spread_mm: float
    """RMS (mm) of the correction translations orthogonal to that axis (≥ 2 rows)."""
    fixed_point_residual_mm: float
    """RMS distance (mm), over rows, between where the best common point fixed to the
    confirmed EE frame lands in the attempted EE frame and the best common point there
    (≥ 3 rows; 0 for rows that all share one rotation, so read it with the rotation spread)."""


def correction_structure(matrix: CorrectionMatrix) -> tuple[ConstraintStructure, ...]:
    """The structure of ``matrix``'s corrected rows, one entry per constraint type present.

    Every row counts as corrected when the matrix does not say which were.

    A matrix without constraint labels has no types to split by: the result is empty.
    """
    if matrix.constraints is None:
        return ()
    constraints = np.array(matrix.constraints)
    corrected = (
        np.ones(len(matrix), bool) if matrix.corrected_mask is None else matrix.corrected_mask
    )
    result = []
    for constraint in CONSTRAINTS:
        rows = np.flatnonzero(corrected & (constraints == constraint))
        if (constraints == constraint).any():
            result.append(_structure(constraint, matrix.original[rows], matrix.corrected[rows]))
    return tuple(result)


def structure_columns(matrix: CorrectionMatrix) -> dict[str, float | None]:
    """``correction_structure`` as flat columns ``structure_<constraint>_<field>``.

    JSON-ready: None where a figure needs more rows.
    """
    columns: dict[str, float | None] = {}
    for entry in correction_structure(matrix):
        for field in fields(entry)[1:]:
            value = getattr(entry, field.name)
            columns[f"structure_{entry.constraint}_{field.name}"] = (
                None if isinstance(value, float) and np.isnan(value) else value
            )
    return columns


def _structure(constraint: str, original: np.ndarray, corrected: np.ndarray) -> ConstraintStructure:
    count = len(original)
    nan = float("nan")
    if count < 2:
        return ConstraintStructure(constraint, count, nan, nan, nan, nan)
    rotations = geo.canonical(geo.multiply(geo.conjugate(original[:, 3:]), corrected[:, 3:]))
    mean = geo.average_quaternions(rotations)
    rotation_spread = float(np.sqrt(np.mean(geo.quat_angle(rotations, mean) ** 2)))
    translations = corrected[:, :3] - original[:, :3]
    centred = translations - translations.mean(axis=0)
    variances = np.linalg.eigvalsh(centred.T @ centred / count)[::-1]
    return ConstraintStructure(
        constraint,
        count,
        float(np.degrees(rotation_spread)),
        1e3 * float(np.sqrt(max(variances[0], 0.0))),
        1e3 * float(np.sqrt(max(variances[1:].sum(), 0.0))),
        _fixed_point_residual(original, corrected) if count >= 3 else nan,
    )


def _fixed_point_residual(original: np.ndarray, corrected: np.ndarray) -> float:
    """RMS (mm) of ``R_i u + t_i − v`` at the least-squares ``u``, ``v``.

    ``(R_i, t_i)`` is row i's confirmed EE pose in its attempted EE frame.
    """
    relative = geo.relative(original, corrected)
    rotations = geo.quat_to_matrix(relative[:, 3:])
    system = np.concatenate([rotations, -np.broadcast_to(np.eye(3), rotations.shape)], axis=2)
    system = system.reshape(-1, 6)
    rhs = -relative[:, :3].reshape(-1)
    solution, *_ = np.linalg.lstsq(system, rhs, rcond=None)
    residual = (system @ solution - rhs).reshape(-1, 3)
    return 1e3 * float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
