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

:func:`correction_structure` measures these for the corrected rows of each constraint type
(the benchmark grid's records keep them as ``structure_<constraint>_<field>`` columns).
:func:`fixed_point_noise_floor` says how large the fixed-point residual is expected to be from
the teacher's Eq. 3 noise alone, so that a measured residual can be read against it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.tasks.base import CONSTRAINTS


@dataclass(frozen=True)
class ConstraintStructure:
    """Spreads of the corrected rows of one constraint type (NaN where too few rows)."""

    constraint: str
    """The constraint type (:data:`tooltransfer_env.tasks.base.CONSTRAINTS`)."""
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
    result = []
    for constraint in CONSTRAINTS:
        if (constraints == constraint).any():
            rows = constraint_rows(matrix, constraint)
            result.append(_structure(constraint, matrix.original[rows], matrix.corrected[rows]))
    return tuple(result)


def constraint_rows(matrix: CorrectionMatrix, constraint: str) -> np.ndarray:
    """Indices of ``matrix``'s corrected rows labelled ``constraint``.

    Every row counts as corrected when the matrix does not say which were; a matrix without
    labels has none.
    """
    if matrix.constraints is None:
        return np.zeros(0, dtype=np.intp)
    corrected = (
        np.ones(len(matrix), bool) if matrix.corrected_mask is None else matrix.corrected_mask
    )
    return np.flatnonzero(corrected & (np.array(matrix.constraints) == constraint))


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


def _fixed_point_system(original: np.ndarray, corrected: np.ndarray):
    """``R_i u − v = −t_i`` stacked (``(3K, 6)``, ``(3K,)``) and its least-squares ``(u, v)``.

    ``(R_i, t_i)`` is row i's confirmed EE pose in its attempted EE frame.
    """
    relative = geo.relative(original, corrected)
    rotations = geo.quat_to_matrix(relative[:, 3:])
    system = np.concatenate([rotations, -np.broadcast_to(np.eye(3), rotations.shape)], axis=2)
    system = system.reshape(-1, 6)
    rhs = -relative[:, :3].reshape(-1)
    solution, *_ = np.linalg.lstsq(system, rhs, rcond=None)
    return system, rhs, solution


def _fixed_point_residual(original: np.ndarray, corrected: np.ndarray) -> float:
    """RMS (mm) of ``R_i u + t_i − v`` at the least-squares ``u``, ``v``."""
    system, rhs, solution = _fixed_point_system(original, corrected)
    residual = (system @ solution - rhs).reshape(-1, 3)
    return 1e3 * float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))


def fixed_point_noise_floor(
    original: np.ndarray, corrected: np.ndarray, position_sigma: float, rotation_sigma: float
) -> float:
    """The fixed-point residual (mm) that Eq. 3's noise alone leaves on these rows.

    The least-squares fit absorbs six of the 3K dimensions, so the expected squared residual
    is ``tr((I − H) Σ)`` (H the fit's hat matrix, Σ the rows' noise covariance, see
    :func:`_noise_covariance`); this returns ``sqrt`` of it over K, the scale of
    ``fixed_point_residual_mm``.  NaN for fewer than 3 rows.
    """
    count = len(original)
    if count < 3:
        return float("nan")
    system, covariance = _noisy_system(original, corrected, position_sigma, rotation_sigma)
    hat = system @ np.linalg.pinv(system)
    expected = np.trace((np.eye(3 * count) - hat) @ covariance)
    return 1e3 * float(np.sqrt(max(expected, 0.0) / count))


def fixed_point_centre_bound(
    original: np.ndarray, corrected: np.ndarray, position_sigma: float, rotation_sigma: float
) -> float:
    """The least RMS error (mm) with which any unbiased estimate finds the centre ``v``.

    The Cramér-Rao bound of the linearised fixed-point problem: ``(AᵀΣ⁻¹A)⁻¹``'s centre block
    (A the stacked system, Σ as in :func:`_noise_covariance`), which the weighted
    least-squares estimate attains.  It shrinks as the rows revolve farther apart and grows
    with the noise and the lever arm.  NaN for fewer than 3 rows, inf if the rows do not
    determine the centre.
    """
    if len(original) < 3:
        return float("nan")
    system, covariance = _noisy_system(original, corrected, position_sigma, rotation_sigma)
    information = system.T @ np.linalg.solve(covariance, system)
    values = np.linalg.eigvalsh(information)
    if values[0] <= 1e-12 * values[-1]:  # e.g. every row turned about one axis
        return float("inf")
    return 1e3 * float(np.sqrt(max(np.trace(np.linalg.inv(information)[3:, 3:]), 0.0)))


def _noisy_system(
    original: np.ndarray, corrected: np.ndarray, position_sigma: float, rotation_sigma: float
) -> tuple[np.ndarray, np.ndarray]:
    """The stacked fixed-point system ``(3K, 6)`` and its equations' noise covariance."""
    system, _, solution = _fixed_point_system(original, corrected)
    covariance = _noise_covariance(original, corrected, solution, position_sigma, rotation_sigma)
    return system, covariance


def _noise_covariance(
    original: np.ndarray,
    corrected: np.ndarray,
    solution: np.ndarray,
    position_sigma: float,
    rotation_sigma: float,
) -> np.ndarray:
    """Covariance ``(3K, 3K)`` of the fixed-point equations under Eq. 3's per-axis noise.

    A teacher's noise - ``σ_p`` (m) on the confirmed EE position and ``σ_r`` (rad) on each
    component of a world-frame turn about the EE, as
    :class:`tooltransfer_env.corrections.teachers.GeometricTeacher` adds it - moves row i's
    equation by
    ``R_aᵀ (δp + δω × w_i)``, ``w_i`` the fixed point's lever arm from the EE in the world.
    The rows' own geometry (rotations, the fitted point) stands in for the noise-free one.
    """
    count = len(original)
    attempted = geo.quat_to_matrix(original[:, 3:])
    lever = geo.quat_to_matrix(corrected[:, 3:]) @ solution[:3]
    covariance = np.zeros((3 * count, 3 * count))
    for row, (frame, arm) in enumerate(zip(attempted, lever, strict=True)):
        world = position_sigma**2 * np.eye(3) + rotation_sigma**2 * (
            arm @ arm * np.eye(3) - np.outer(arm, arm)
        )
        block = slice(3 * row, 3 * row + 3)
        covariance[block, block] = frame.T @ world @ frame
    return covariance
