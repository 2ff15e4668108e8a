"""The learner protocol: a learner maps a correction matrix to a tool transform.

A *learner* is any object with ``fit(corrections) -> ToolTransform``
(:class:`Learner`; no base class needed).  A :class:`ToolTransform` maps EE poses planned
for the source tool to EE poses for the replacement tool (``apply``) and carries its
``diagnostics``: a JSON-serializable dict saying what was fitted and, when the learner could
not fit, ``{"fallback": "identity", "reason": ...}``.  Three transforms cover most learners:

* :class:`PaperTransform` - the paper's Eq. 4, ``p_b = <t_a + t̂, r_a ⊗ r̂>``;
* :class:`RigidOffsetTransform` - a fixed EE-frame offset X, ``p_b = p_a ∘ X``;
* :class:`IdentityTransform` - poses unchanged.

A new transform subclasses :class:`ToolTransform` and implements ``_apply`` on validated
``(T, 7)`` poses.  A user learner is a few lines; this one shifts every pose by the mean
position change of the corrections:

>>> import numpy as np
>>> from tooltransfer_env.corrections import CorrectionMatrix
>>> from tooltransfer_env.geometry import IDENTITY_QUAT
>>> from tooltransfer_env.learners import Learner, PaperTransform
>>> class MeanShift:
...     '''Translate every pose by the mean position correction.'''
...
...     def fit(self, corrections):
...         change = corrections.corrected[:, :3] - corrections.original[:, :3]
...         shift = change.mean(axis=0)
...         return PaperTransform(shift, IDENTITY_QUAT, diagnostics={"shift": shift})
>>> poses = np.array([[0.5, 0.0, 0.2, 1, 0, 0, 0], [0.6, 0.1, 0.2, 1, 0, 0, 0]])
>>> corrections = CorrectionMatrix(poses, poses + [0.01, 0, 0, 0, 0, 0, 0])
>>> isinstance(MeanShift(), Learner)
True
>>> transform = MeanShift().fit(corrections)
>>> transform.apply(poses[0]).round(3).tolist()
[0.51, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0]
>>> [round(value, 6) for value in transform.diagnostics["shift"]]  # plain JSON types
[0.01, 0.0, 0.0]

The benchmark accepts any such class by ``module:Class``
(:func:`tooltransfer_env.baselines.load_learner`).

**Learners that see the tools.**  A learner whose ``fit`` takes a second parameter,
``fit(corrections, context)``, is given a :class:`TransferContext`: what the robot could
observe of the two tools and of the tasks (meshes and point clouds with normals in the
gripper frame, masses, whether the corrections come from the target task, the source tool's
demonstration of the target task and where it touched the task's objects, and for each task
the corrections come from: the source's demonstration and contacts there, and where the
replacement touched that task's objects while the corrections were executed).
:func:`takes_context` tells the two forms apart by ``fit``'s signature; the benchmark then
fits such a learner once per target task.  The context holds no tool or task name, tooltip
frame or true transform, and the corrections a learner is fitted on are a view without them
(:mod:`~tooltransfer_env.learners.view`).
"""

from __future__ import annotations

import abc
import inspect
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.geometry import Array


def to_jsonable(value: Any) -> Any:
    """Convert NumPy arrays/scalars (also inside dicts, lists, tuples) to plain Python."""
    if isinstance(value, Mapping):
        return {str(key): to_jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(item) for item in value]
    if isinstance(value, np.ndarray):
        plain = value.tolist()  # Python scalars, except inside object arrays
        return to_jsonable(plain) if value.dtype == object else plain
    if isinstance(value, np.generic):
        return value.item()
    return value


def check_corrections(corrections: object) -> CorrectionMatrix:
    """Return ``corrections`` if it is a :class:`CorrectionMatrix`; else raise ``ValueError``."""
    if not isinstance(corrections, CorrectionMatrix):
        raise ValueError(
            f"a learner fits a CorrectionMatrix; got {type(corrections).__name__} "
            "(build one with tooltransfer_env.corrections.CorrectionMatrix(original, corrected))"
        )
    return corrections


class ToolTransform(abc.ABC):
    """Maps EE poses for the source tool to EE poses for the replacement tool.

    Args:
        diagnostics: what the learner found (model, parameters, fit metrics, fallback
            reason); converted to plain Python and required to be JSON-serializable.
    """

    def __init__(self, diagnostics: Mapping[str, Any] | None = None) -> None:
        diagnostics = to_jsonable(dict(diagnostics or {}))
        try:
            json.dumps(diagnostics, allow_nan=False)
        except (TypeError, ValueError) as error:
            raise ValueError(f"diagnostics must be JSON-serializable: {error}") from error
        self.diagnostics: dict[str, Any] = diagnostics

    def apply(self, poses: ArrayLike) -> Array:
        """Transform poses ``(7,)`` or ``(T, 7)``; the result has the same shape."""
        poses = geo.as_pose(poses, "poses")
        if poses.ndim not in (1, 2):
            raise ValueError(f"poses must have shape (7,) or (T, 7); got {poses.shape}")
        result = geo.as_pose(self._apply(poses.reshape(-1, geo.POSE_SIZE)), "transformed poses")
        return result.reshape(poses.shape)

    @abc.abstractmethod
    def _apply(self, poses: Array) -> Array:
        """Transform validated ``(T, 7)`` poses (unit quaternions) into ``(T, 7)`` poses."""


class IdentityTransform(ToolTransform):
    """Leaves poses unchanged (no transfer, or a learner that could not fit)."""

    def _apply(self, poses: Array) -> Array:
        return poses.copy()


def identity_fallback(learner: str, reason: str, **details: Any) -> IdentityTransform:
    """The identity, with diagnostics saying which learner could not fit and why."""
    return IdentityTransform(
        {"learner": learner, "fallback": "identity", "reason": reason, **details}
    )


class PaperTransform(ToolTransform):
    """The paper's Eq. 4: ``p_b = <t_a + t̂, r_a ⊗ r̂>`` (Hamilton product).

    ``t̂`` is added in the world frame and ``r̂`` multiplies the pose's orientation on the
    right, i.e. it is a rotation in the EE frame.

    Args:
        t_hat: ``(3,)`` translation (m, world frame).
        r_hat: ``(4,)`` rotation quaternion ``[w, x, y, z]`` (normalized here).
        diagnostics: see :class:`ToolTransform`.
    """

    def __init__(
        self, t_hat: ArrayLike, r_hat: ArrayLike, diagnostics: Mapping[str, Any] | None = None
    ) -> None:
        self.t_hat = geo.as_vector(t_hat, "t_hat").copy()
        self.r_hat = geo.as_quat(r_hat, "r_hat")
        if self.t_hat.shape != (3,) or self.r_hat.shape != (4,):
            raise ValueError("t_hat must have shape (3,) and r_hat shape (4,)")
        self.t_hat.setflags(write=False)
        self.r_hat.setflags(write=False)
        super().__init__(diagnostics)

    @staticmethod
    def differences(corrections: CorrectionMatrix) -> tuple[Array, Array]:
        """Each correction's own ``(t̂, r̂)`` under Eq. 4: ``t_b − t_a`` and ``r_a⁻¹ ⊗ r_b``.

        Returns ``(K, 3)`` translations and ``(K, 4)`` canonical (``w >= 0``) quaternions;
        Eq. 4 with row ``i``'s pair maps ``C_a^i`` exactly onto ``C_b^i``.
        """
        original, corrected = corrections.original, corrections.corrected
        translation = corrected[:, :3] - original[:, :3]
        rotation = geo.canonical(geo.multiply(geo.conjugate(original[:, 3:]), corrected[:, 3:]))
        return translation, rotation

    def _apply(self, poses: Array) -> Array:
        return np.concatenate(
            [poses[:, :3] + self.t_hat, geo.multiply(poses[:, 3:], self.r_hat)], axis=1
        )


class RigidOffsetTransform(ToolTransform):
    """A fixed offset X in the EE frame: ``p_b = p_a ∘ X``.

    This is exactly the relation between two rigidly held tools: X moves the EE so that
    the replacement tool's tooltip takes the pose the source tool's tooltip had.

    Args:
        offset: ``(7,)`` pose X of the new EE frame in the old EE frame.
        diagnostics: see :class:`ToolTransform`.
    """

    def __init__(self, offset: ArrayLike, diagnostics: Mapping[str, Any] | None = None) -> None:
        self.offset = geo.as_pose(offset, "offset")
        if self.offset.shape != (geo.POSE_SIZE,):
            raise ValueError(f"offset must be one pose of shape (7,); got {self.offset.shape}")
        self.offset.setflags(write=False)
        super().__init__(diagnostics)

    @staticmethod
    def offsets(corrections: CorrectionMatrix) -> Array:
        """Each correction's own offset ``X_i = C_a⁻¹ ∘ C_b`` (``(K, 7)``)."""
        return geo.relative(corrections.original, corrections.corrected)

    def _apply(self, poses: Array) -> Array:
        return geo.compose(poses, self.offset)


@runtime_checkable
class Learner(Protocol):
    """Anything that fits a tool transform to a correction matrix.

    ``fit`` must not raise on data it cannot model (too few corrections, degenerate
    geometry): it returns :func:`identity_fallback` with the reason instead.
    """

    def fit(self, corrections: CorrectionMatrix) -> ToolTransform:
        """Fit a transform to the corrections."""
        ...


def _frozen(array: ArrayLike, columns: int, what: str, dtype: type = np.float64) -> Array:
    """A read-only ``(N, columns)`` copy of ``array``; raises if it has another shape or NaN."""
    result = np.array(array, dtype=dtype)
    if result.ndim != 2 or result.shape[1] != columns or not np.all(np.isfinite(result)):
        raise ValueError(f"{what} must be a finite (N, {columns}) array; got shape {result.shape}")
    result.setflags(write=False)
    return result


@dataclass(frozen=True, eq=False)
class ToolObservation:
    """What a robot can see and weigh of a tool it holds; all in its gripper (TCP) frame (m).

    Attributes:
        vertices: ``(V, 3)`` vertices of the tool's surface mesh.
        faces: ``(F, 3)`` vertex indices of its triangles.
        points: ``(N, 3)`` points sampled on the surface (seeded, area-uniform).
        normals: ``(N, 3)`` outward unit normals at ``points``.
        mass: kg.
    """

    vertices: Array
    faces: Array
    points: Array
    normals: Array
    mass: float

    def __post_init__(self) -> None:
        set_field = object.__setattr__  # frozen: normalize once, here
        set_field(self, "vertices", _frozen(self.vertices, 3, "vertices"))
        set_field(self, "faces", _frozen(self.faces, 3, "faces", np.int64))
        set_field(self, "points", _frozen(self.points, 3, "points"))
        set_field(self, "normals", _frozen(self.normals, 3, "normals"))
        if len(self.points) != len(self.normals):
            raise ValueError("points and normals must have the same length")
        set_field(self, "mass", float(self.mass))


@dataclass(frozen=True, eq=False)
class TaskDemonstration:
    """The source tool's demonstration of the target task, as planned (world frame).

    Attributes:
        times: ``(T,)`` s.
        poses: ``(T, 7)`` planned EE poses.
        keyframe_times: ``(K,)`` s.
        constraints: ``K`` labels (``"position"``, ``"orientation"``, ``"free"``).
    """

    times: Array
    poses: Array
    keyframe_times: Array
    constraints: tuple[str, ...]

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        set_field(self, "times", _frozen(np.reshape(self.times, (-1, 1)), 1, "times")[:, 0])
        set_field(self, "poses", _frozen(self.poses, geo.POSE_SIZE, "poses"))
        keyframes = np.reshape(self.keyframe_times, (-1, 1))
        set_field(self, "keyframe_times", _frozen(keyframes, 1, "keyframe times")[:, 0])
        set_field(self, "constraints", tuple(self.constraints))


@dataclass(frozen=True, eq=False)
class Contacts:
    """Where the source tool touched the task's objects while its demonstration was replayed.

    What touch sensing would report, from the simulation's contacts, in the source tool's
    gripper (TCP) frame.

    Attributes:
        points: ``(M, 3)`` contact points (m).
        normals: ``(M, 3)`` unit normals pointing from the tool into the object (the direction
            the tool acts in).
        times: ``(M,)`` s since the replay started.
    """

    points: Array
    normals: Array
    times: Array

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        set_field(self, "points", _frozen(np.reshape(self.points, (-1, 3)), 3, "points"))
        set_field(self, "normals", _frozen(np.reshape(self.normals, (-1, 3)), 3, "normals"))
        set_field(self, "times", _frozen(np.reshape(self.times, (-1, 1)), 1, "times")[:, 0])
        if not len(self.points) == len(self.normals) == len(self.times):
            raise ValueError("contact points, normals and times must have the same length")


@dataclass(frozen=True, eq=False)
class CorrectedTask:
    """What the robot observed on a task it was corrected on (one per correction matrix).

    Attributes:
        demonstration: the source tool's demonstration of that task (the plan the teacher
            corrected).
        source_contacts: where the source tool touched that task's objects while its
            demonstration was replayed (source gripper frame).
        replacement_contacts: where the replacement tool touched that task's objects while
            the corrections were executed: the source's plan, moved to each confirmed pose at
            its keyframe and blended back, as during teaching (replacement gripper frame).
    """

    demonstration: TaskDemonstration
    source_contacts: Contacts
    replacement_contacts: Contacts


@dataclass(frozen=True, eq=False)
class TransferContext:
    """What a learner may know besides the corrections: the tools as observed, and the task.

    No tool or task names (with them a learner could look the true transform up), no tooltip
    frames, no true transforms: only what the robot observed.

    Attributes:
        source: the tool the tasks were demonstrated with.
        replacement: the tool the corrections were given with.
        same_task: whether the corrections come from the task the transform is for
            (within-task) or from another one (across-task).
        demonstration: the source tool's demonstration of the target task.
        contacts: where that demonstration touched the target task's objects.
        corrected_tasks: what was observed on each task the corrections come from, in the
            order of the correction matrices (one for the paper's protocols, several for the
            multi-task protocol; empty when the caller observed none).
    """

    source: ToolObservation
    replacement: ToolObservation
    same_task: bool
    demonstration: TaskDemonstration
    contacts: Contacts
    corrected_tasks: tuple[CorrectedTask, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "corrected_tasks", tuple(self.corrected_tasks))


def takes_context(learner: object) -> bool:
    """Whether ``learner.fit`` takes a context: ``fit(corrections, context)``.

    True when ``fit`` accepts a second positional argument (or one named ``context``).
    """
    try:
        parameters = inspect.signature(learner.fit).parameters.values()
    except (AttributeError, TypeError, ValueError):
        return False
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    named = [p for p in parameters if p.kind in positional]
    return len(named) >= 2 or any(p.name == "context" for p in parameters)
