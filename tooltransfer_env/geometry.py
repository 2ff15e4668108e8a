"""Rigid-body geometry: quaternions and poses, vectorized over leading axes.

Conventions (used everywhere in the project):

* A quaternion is ``[w, x, y, z]`` (MuJoCo order), Hamilton product, unit norm.
  Canonical form has ``w >= 0``.
* A pose is ``[x, y, z, qw, qx, qy, qz]``: a position and the orientation of a frame,
  both expressed in a parent frame.  ``compose(a, b)`` is ``a ∘ b``: ``b`` expressed in
  the frame of ``a``.
* SciPy's ``Rotation`` uses ``[x, y, z, w]``; conversions happen only in this module.

Every function accepts a single item (shape ``(4,)`` / ``(7,)``) or an array of them
(shape ``(..., 4)`` / ``(..., 7)``) and broadcasts like NumPy.  Bad input (wrong shape,
NaN/inf, zero-norm quaternions) raises ``ValueError`` saying what was wrong.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

Array = NDArray[np.float64]

POSE_SIZE = 7
QUAT_SIZE = 4
IDENTITY_QUAT: Array = np.array([1.0, 0.0, 0.0, 0.0])
IDENTITY_POSE: Array = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])

_UNIT_TOLERANCE = 1e-6
_ZERO_NORM = 1e-12


def _as_array(value: ArrayLike, size: int, what: str) -> Array:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0 or array.shape[-1] != size:
        raise ValueError(f"{what} must have shape (..., {size}); got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} contains NaN or inf: {array}")
    return array


def as_vector(value: ArrayLike, what: str = "vector") -> Array:
    """Validate an array of 3-D vectors: shape ``(..., 3)``, finite."""
    return _as_array(value, 3, what)


def as_quat(value: ArrayLike, what: str = "quaternion") -> Array:
    """Validate quaternions ``[w, x, y, z]``: shape ``(..., 4)``, finite, non-zero.

    Returns them normalized to unit length (a copy); the sign is kept.
    """
    quat = _as_array(value, QUAT_SIZE, what)
    norm = np.linalg.norm(quat, axis=-1, keepdims=True)
    if np.any(norm < _ZERO_NORM):
        raise ValueError(f"{what} has zero norm and cannot be normalized: {quat}")
    return quat / norm


def as_unit_quat(value: ArrayLike, what: str = "quaternion") -> Array:
    """Validate quaternions that must already be unit length (within 1e-6)."""
    quat = _as_array(value, QUAT_SIZE, what)
    norm = np.linalg.norm(quat, axis=-1)
    if np.any(np.abs(norm - 1.0) > _UNIT_TOLERANCE):
        raise ValueError(f"{what} is not unit length (norms {norm}); normalize it first")
    return quat


def as_pose(value: ArrayLike, what: str = "pose") -> Array:
    """Validate poses ``[x, y, z, qw, qx, qy, qz]`` and normalize their quaternions."""
    pose = _as_array(value, POSE_SIZE, what).copy()
    pose[..., 3:] = as_quat(pose[..., 3:], f"{what} quaternion")
    return pose


def make_pose(position: ArrayLike, quat: ArrayLike) -> Array:
    """Stack a position ``(..., 3)`` and a quaternion ``(..., 4)`` into poses ``(..., 7)``."""
    position = as_vector(position, "position")
    quat = as_quat(quat)
    shape = np.broadcast_shapes(position.shape[:-1], quat.shape[:-1])
    return np.concatenate(
        [np.broadcast_to(position, (*shape, 3)), np.broadcast_to(quat, (*shape, 4))], axis=-1
    )


def canonical(quat: ArrayLike) -> Array:
    """Return the unit quaternion with ``w >= 0`` that represents the same rotation."""
    quat = as_quat(quat)
    return np.where(quat[..., :1] < 0.0, -quat, quat)


def multiply(q1: ArrayLike, q2: ArrayLike) -> Array:
    """Hamilton product ``q1 ⊗ q2`` (apply ``q2`` first, then ``q1``).

    Defined for any quaternions, not only unit ones (pure quaternions ``[0, v]`` are
    used by the paper's Eqs. 13 and 22), so the inputs are not normalized.
    """
    q1 = _as_array(q1, QUAT_SIZE, "q1")
    q2 = _as_array(q2, QUAT_SIZE, "q2")
    w1, x1, y1, z1 = np.moveaxis(q1, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q2, -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


def conjugate(quat: ArrayLike) -> Array:
    """Quaternion conjugate ``[w, -x, -y, -z]``; the inverse of a unit quaternion (Eq. 14)."""
    quat = _as_array(quat, QUAT_SIZE, "quaternion")
    return quat * np.array([1.0, -1.0, -1.0, -1.0])


def rotate(quat: ArrayLike, vector: ArrayLike) -> Array:
    """Rotate vectors by unit quaternions: ``q ⊗ [0, v] ⊗ q'`` (vector part)."""
    quat = as_quat(quat)
    vector = as_vector(vector)
    w = quat[..., :1]
    u = quat[..., 1:]
    t = 2.0 * np.cross(u, vector)
    return vector + w * t + np.cross(u, t)


def compose(a: ArrayLike, b: ArrayLike) -> Array:
    """Pose composition ``a ∘ b``: the pose ``b`` (given in frame ``a``) in ``a``'s parent."""
    a = as_pose(a, "pose a")
    b = as_pose(b, "pose b")
    position = a[..., :3] + rotate(a[..., 3:], b[..., :3])
    return np.concatenate([position, multiply(a[..., 3:], b[..., 3:])], axis=-1)


def inverse(pose: ArrayLike) -> Array:
    """Return the inverse pose, so that composing a pose with it gives the identity."""
    pose = as_pose(pose)
    quat_inv = conjugate(pose[..., 3:])
    return np.concatenate([-rotate(quat_inv, pose[..., :3]), quat_inv], axis=-1)


def relative(a: ArrayLike, b: ArrayLike) -> Array:
    """The pose of ``b`` in the frame of ``a``: ``inverse(a) ∘ b``."""
    return compose(inverse(a), b)


def transform_points(pose: ArrayLike, points: ArrayLike) -> Array:
    """Map points given in the frame ``pose`` to its parent frame."""
    pose = as_pose(pose)
    return pose[..., :3] + rotate(pose[..., 3:], points)


def average_quaternions(quats: ArrayLike, weights: ArrayLike | None = None) -> Array:
    """Markley's average of unit quaternions (Markley et al. 2007; paper Eq. 9).

    The average is the eigenvector of ``M = Σ wᵢ qᵢ qᵢᵀ / Σ wᵢ`` with the largest
    eigenvalue; it is sign-invariant (``q`` and ``-q`` count the same).  Returns the
    canonical (``w >= 0``) unit quaternion.

    Args:
        quats: ``(N, 4)`` quaternions, N >= 1.
        weights: optional ``(N,)`` non-negative weights with a positive sum.
    """
    quats = as_quat(quats, "quaternions")
    if quats.ndim != 2 or quats.shape[0] == 0:
        raise ValueError(f"need an (N, 4) array with N >= 1; got shape {quats.shape}")
    if weights is None:
        weights = np.ones(quats.shape[0])
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape != (quats.shape[0],) or np.any(weights < 0) or weights.sum() <= 0:
        raise ValueError("weights must be (N,), non-negative, with a positive sum")
    matrix = (quats * weights[:, None]).T @ quats / weights.sum()
    _, eigenvectors = np.linalg.eigh(matrix)
    return canonical(eigenvectors[:, -1])


def quat_angle(q1: ArrayLike, q2: ArrayLike) -> Array:
    """Geodesic angle (rad, in ``[0, π]``) between the rotations ``q1`` and ``q2``."""
    q1 = as_quat(q1, "q1")
    q2 = as_quat(q2, "q2")
    dot = np.abs(np.sum(q1 * q2, axis=-1))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def position_distance(a: ArrayLike, b: ArrayLike) -> Array:
    """Euclidean distance (m) between the positions of poses ``a`` and ``b``."""
    a = as_pose(a, "pose a")
    b = as_pose(b, "pose b")
    return np.linalg.norm(a[..., :3] - b[..., :3], axis=-1)


def pose_distance(a: ArrayLike, b: ArrayLike) -> tuple[Array, Array]:
    """Return ``(position distance in m, geodesic angle in rad)`` between poses."""
    a = as_pose(a, "pose a")
    b = as_pose(b, "pose b")
    return position_distance(a, b), quat_angle(a[..., 3:], b[..., 3:])


def slerp(q1: ArrayLike, q2: ArrayLike, fraction: ArrayLike) -> Array:
    """Spherical linear interpolation along the short arc; ``fraction`` in ``[0, 1]``."""
    q1 = as_quat(q1, "q1")
    q2 = as_quat(q2, "q2")
    fraction = np.asarray(fraction, dtype=np.float64)[..., None]
    dot = np.sum(q1 * q2, axis=-1, keepdims=True)
    q2 = np.where(dot < 0.0, -q2, q2)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.sin(theta)
    near = sin_theta < 1e-9
    safe = np.where(near, 1.0, sin_theta)
    w1 = np.where(near, 1.0 - fraction, np.sin((1.0 - fraction) * theta) / safe)
    w2 = np.where(near, fraction, np.sin(fraction * theta) / safe)
    result = w1 * q1 + w2 * q2
    return result / np.linalg.norm(result, axis=-1, keepdims=True)


def quat_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> Array:
    """Quaternion of a rotation by ``angle`` (rad) about ``axis`` (any non-zero length)."""
    axis = as_vector(axis, "axis")
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if np.any(norm < _ZERO_NORM):
        raise ValueError("rotation axis has zero length")
    half = 0.5 * np.asarray(angle, dtype=np.float64)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis / norm], axis=-1)


def quat_to_rotvec(quat: ArrayLike) -> Array:
    """Rotation vector (axis × angle, rad) of quaternions, angle in ``[0, π]``."""
    quat = canonical(quat)
    vector = quat[..., 1:]
    sin_half = np.linalg.norm(vector, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sin_half, quat[..., :1])
    scale = np.where(sin_half < 1e-12, 2.0, angle / np.where(sin_half < 1e-12, 1.0, sin_half))
    return vector * scale


def quat_from_rotvec(rotvec: ArrayLike) -> Array:
    """Quaternion ``[w, x, y, z]`` from a rotation vector (axis × angle, rad)."""
    rotvec = as_vector(rotvec, "rotation vector")
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(half)/angle -> 1/2 as angle -> 0 (Taylor series keeps it exact for tiny angles).
    small = angle < 1e-8
    scale = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate([np.cos(half), rotvec * scale], axis=-1)


def to_scipy(quat: ArrayLike) -> Rotation:
    """SciPy ``Rotation`` from ``[w, x, y, z]`` quaternions."""
    quat = as_quat(quat)
    return Rotation.from_quat(np.roll(quat, -1, axis=-1))


def from_scipy(rotation: Rotation) -> Array:
    """Canonical ``[w, x, y, z]`` quaternions from a SciPy ``Rotation``."""
    return canonical(np.roll(rotation.as_quat(), 1, axis=-1))


def quat_to_matrix(quat: ArrayLike) -> Array:
    """3×3 rotation matrices from quaternions."""
    quat = as_quat(quat)
    w, x, y, z = np.moveaxis(quat, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def quat_from_matrix(matrix: ArrayLike) -> Array:
    """Canonical quaternions from rotation matrices ``(..., 3, 3)``."""
    matrix = np.asarray(matrix, dtype=np.float64)
    if matrix.shape[-2:] != (3, 3) or not np.all(np.isfinite(matrix)):
        raise ValueError(f"need finite (..., 3, 3) rotation matrices; got shape {matrix.shape}")
    return from_scipy(Rotation.from_matrix(matrix))


def random_quat(rng: np.random.Generator, size: int | None = None) -> Array:
    """Uniformly distributed unit quaternions drawn from ``rng`` (canonical form)."""
    shape = (QUAT_SIZE,) if size is None else (size, QUAT_SIZE)
    quat = rng.normal(size=shape)
    return canonical(quat / np.linalg.norm(quat, axis=-1, keepdims=True))


def _unit(vector: ArrayLike, what: str) -> np.ndarray:
    vector = as_vector(vector, what)
    norm = float(np.linalg.norm(vector))
    if norm < 1e-9:
        raise ValueError(f"{what} has zero length")
    return vector / norm


def frame_pose(origin: ArrayLike, z_axis: ArrayLike, x_axis: ArrayLike) -> np.ndarray:
    """Pose of a frame with the given origin, +z axis and (approximate) +x axis.

    ``x_axis`` is made orthogonal to ``z_axis`` (Gram–Schmidt), so it only has to point the
    right way; it must not be parallel to ``z_axis``.
    """
    z = _unit(z_axis, "z axis")
    x = np.asarray(x_axis, dtype=np.float64)
    x = _unit(x - np.dot(x, z) * z, "x axis (its part orthogonal to the z axis)")
    rotation = np.column_stack([x, np.cross(z, x), z])
    return make_pose(origin, quat_from_matrix(rotation))
