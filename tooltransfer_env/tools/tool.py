"""The ``Tool`` type: meshes, mass properties, grasp and tooltip frames of one tool.

A tool is immutable once built.  Its pose arrays are read-only copies, so a tool handed to an
environment cannot be changed behind the registry's back.  Frames follow
:mod:`tooltransfer_env.tools.frames`.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from tooltransfer_env import geometry
from tooltransfer_env.tasks import TASKS
from tooltransfer_env.validation import check_choice

ROLES: tuple[str, ...] = ("source", "replacement", "user")
"""``source``: demonstrations are given with it; ``replacement``: transferred to; ``user``."""

DEFAULT_RGBA = (0.6, 0.6, 0.62, 1.0)

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
"""Allowed tool names: letters, digits, ``.``, ``_`` and ``-``, starting with a letter or digit.

A tool's name becomes part of file names (correction matrices, the grid's records) and of the
MuJoCo element prefix ``<name>/``, so it must be safe in a path and contain no ``/``.
"""

MAX_HANDLE_WIDTH = 0.085
"""The gripper's stroke (m): a handle wider than this cannot be held."""


def _frozen(array: ArrayLike, shape: tuple[int, ...], what: str) -> np.ndarray:
    array = np.array(array, dtype=np.float64)
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be a finite array of shape {shape}; got {array!r}")
    array.setflags(write=False)
    return array


def _frozen_pose(pose: ArrayLike, what: str) -> np.ndarray:
    return _frozen(geometry.as_pose(pose, what), (geometry.POSE_SIZE,), what)


def check_tool_name(name: object) -> str:
    """Return ``name`` if it is an allowed tool name (:data:`NAME_PATTERN`); else raise."""
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise ValueError(
            f"tool name {name!r} is not allowed: use letters, digits, '.', '_' and '-', "
            "starting with a letter or digit (no '/', spaces or other path characters)"
        )
    return name


def check_inertia(mass: float, inertia: np.ndarray, what: str) -> None:
    """Raise ``ValueError`` unless ``inertia`` is a physical inertia tensor for ``mass``.

    Physical means symmetric, positive definite, and with principal moments that satisfy the
    triangle inequality (no principal moment exceeds the sum of the other two).
    """
    if mass <= 0:
        raise ValueError(f"{what}: mass must be positive; got {mass}")
    if not np.allclose(inertia, inertia.T, atol=1e-12):
        raise ValueError(f"{what}: inertia is not symmetric: {inertia}")
    moments = np.linalg.eigvalsh(inertia)
    if moments[0] <= 0:
        raise ValueError(f"{what}: inertia is not positive definite (moments {moments})")
    if moments[2] > moments[0] + moments[1] + 1e-12:
        raise ValueError(f"{what}: principal moments {moments} break the triangle inequality")


@dataclasses.dataclass(frozen=True, eq=False)
class Tool:
    """A rigid tool the gripper holds, with the frames the tasks need.

    Attributes:
        name: registry name (e.g. ``"hammer"``).
        description: one line saying what the tool is and which surfaces do which task.
        role: one of :data:`ROLES`.
        visual_mesh: OBJ file of the watertight visual mesh, in the tool frame (m).
        collision_meshes: OBJ files of the convex collision pieces, in the tool frame.
        mass: kg.
        com: centre of mass in the tool frame (m).
        inertia: 3×3 inertia tensor about ``com``, tool-frame axes (kg m²).
        grasp: pose of the tool frame in the TCP frame ``[x, y, z, qw, qx, qy, qz]``.
        tooltips: tooltip name → pose in the tool frame.
        task_tooltips: task (each of :data:`TASKS`) → the tooltip name that task uses.
        handle_width: width of the handle across the fingers (m): how far they close.
        rgba: colour of the visual mesh.
    """

    name: str
    description: str
    role: str
    visual_mesh: Path
    collision_meshes: tuple[Path, ...]
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    grasp: np.ndarray
    tooltips: Mapping[str, np.ndarray]
    task_tooltips: Mapping[str, str]
    handle_width: float
    rgba: tuple[float, float, float, float] = DEFAULT_RGBA

    def __post_init__(self) -> None:
        check_tool_name(self.name)
        what = f"tool {self.name!r}"
        check_choice("role", self.role, ROLES)
        set_field = object.__setattr__  # the dataclass is frozen; normalize once, here
        set_field(self, "visual_mesh", Path(self.visual_mesh))
        set_field(self, "collision_meshes", tuple(Path(p) for p in self.collision_meshes))
        if not self.collision_meshes:
            raise ValueError(f"{what}: needs at least one collision mesh")
        set_field(self, "mass", float(self.mass))
        set_field(self, "com", _frozen(self.com, (3,), f"{what} com"))
        set_field(self, "inertia", _frozen(self.inertia, (3, 3), f"{what} inertia"))
        check_inertia(self.mass, self.inertia, what)
        set_field(self, "grasp", _frozen_pose(self.grasp, f"{what} grasp"))
        if not self.tooltips:
            raise ValueError(f"{what}: needs at least one tooltip")
        set_field(
            self,
            "tooltips",
            {str(k): _frozen_pose(v, f"{what} tooltip {k!r}") for k, v in self.tooltips.items()},
        )
        if sorted(self.task_tooltips) != sorted(TASKS):
            raise ValueError(
                f"{what}: task_tooltips must name a tooltip for exactly the tasks "
                f"{', '.join(TASKS)}; got {', '.join(sorted(self.task_tooltips)) or 'none'}"
            )
        for tooltip in self.task_tooltips.values():
            check_choice("tooltip", tooltip, self.tooltips)
        set_field(self, "task_tooltips", {task: self.task_tooltips[task] for task in TASKS})
        set_field(self, "handle_width", float(self.handle_width))
        if not 0.0 < self.handle_width <= MAX_HANDLE_WIDTH:
            raise ValueError(
                f"{what}: handle_width {self.handle_width} m must be in (0, {MAX_HANDLE_WIDTH}] "
                "(the gripper's stroke)"
            )
        rgba = tuple(float(c) for c in self.rgba)
        if len(rgba) != 4 or not all(0.0 <= c <= 1.0 for c in rgba):
            raise ValueError(f"{what}: rgba must be 4 values in [0, 1]; got {self.rgba!r}")
        set_field(self, "rgba", rgba)

    def __reduce__(self):
        # Rebuild through the constructor so an unpickled tool is validated and read-only too.
        return (type(self), tuple(getattr(self, f.name) for f in dataclasses.fields(self)))

    def tooltip(self, task: str) -> np.ndarray:
        """Pose of the tooltip that ``task`` uses, in the tool frame."""
        check_choice("task", task, TASKS)
        return self.tooltips[self.task_tooltips[task]]

    def tooltip_in_tcp(self, task: str) -> np.ndarray:
        """Pose of ``task``'s tooltip in the TCP frame: ``grasp ∘ tooltip``."""
        return geometry.compose(self.grasp, self.tooltip(task))


def same_tool(a: Tool, b: Tool) -> bool:
    """Whether two tools are equal field by field (arrays compared exactly)."""
    fields = [f.name for f in dataclasses.fields(Tool)]
    for field in fields:
        x, y = getattr(a, field), getattr(b, field)
        if isinstance(x, np.ndarray):
            if not np.array_equal(x, y):
                return False
        elif isinstance(x, Mapping):
            if sorted(x) != sorted(y) or not all(np.array_equal(x[k], y[k]) for k in x):
                return False
        elif x != y:
            return False
    return True
