"""Hooking (paper Fig. 6a): reach behind a box beyond comfortable reach and pull it to a target.

The box (a free body) starts at x ≈ 0.66 m, past the arm's comfortable tabletop reach; the
tool's hook tooltip goes down behind it and pulls it towards the robot until its near edge
passes a target mark on the table. Metric (paper Sec. 5.3): the final distance (cm) between the
target and the closest edge of the box - zero once the target lies under the box. Normalized:
``1 − d / d₀`` clipped to ``[0, 1]``, ``d₀`` the distance at reset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import mujoco
import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.geometry import Array, frame_pose
from tooltransfer_env.tasks.base import (
    Layout,
    Metric,
    RewardWeights,
    Task,
    TaskScene,
    TeachingTolerance,
    Waypoint,
    reset_range,
    uniform,
)

_BOX_RGBA = (0.2, 0.45, 0.8, 1.0)
_TARGET_RGBA = (0.9, 0.15, 0.1, 1.0)
_TARGET_MARK_RADIUS = 0.015
_TARGET_MARK_HEIGHT = 0.0005
_MINUS_X = np.array([-1.0, 0.0, 0.0])
_UP = np.array([0.0, 0.0, 1.0])


def _outside(local: Array, half_size: tuple[float, float, float]) -> float:
    """Table-plane distance from a point given in the box frame to the box's footprint."""
    dx = max(abs(float(local[0])) - half_size[0], 0.0)
    dy = max(abs(float(local[1])) - half_size[1], 0.0)
    return math.hypot(dx, dy)


@dataclass(frozen=True)
class HookLayout(Layout):
    """Where the box starts: centre ``(x, y)`` on the table (m) and yaw (rad)."""

    box_x: float
    box_y: float
    box_yaw: float


@dataclass(frozen=True)
class HookTask(Task):
    """Hooking task configuration (lengths in m, angles in rad, mass in kg).

    The defaults are the nominal scene; :meth:`fixed` zeroes the two reset ranges.
    """

    name: ClassVar[str] = "hook"
    score_unit: ClassVar[str] = "cm"
    default_episode_steps: ClassVar[int] = 750

    box_x: float = 0.66
    """Nominal x of the box centre: beyond the gripper's comfortable reach."""
    box_y: float = 0.0
    """Nominal y of the box centre."""
    box_half_size: tuple[float, float, float] = (0.04, 0.06, 0.03)
    """Half extents of the box (x along the pull, y across it, z up)."""
    box_mass: float = 0.3
    """Mass of the box."""
    box_friction: float = 0.5
    """Sliding friction of the box (with the table and the tool)."""
    target_x: float = 0.45
    """x of the target mark the box's near edge must reach."""
    target_y: float = 0.0
    """y of the target mark."""
    position_range: float = reset_range(0.01)
    """Half-range of the uniform box position noise at reset (per axis)."""
    yaw_range: float = reset_range(np.radians(5.0))
    """Half-range of the uniform box yaw noise at reset."""
    hook_height: float = 0.02
    """Tooltip height above the table while pulling."""
    clearance: float = 0.03
    """How far behind the box's far face the tooltip comes down."""
    hover: float = 0.08
    """Transit height of the tooltip above the box top."""
    approach: float = 0.02
    """Height above the box top where the tooltip pauses before going down behind it."""
    retreat: float = 0.05
    """How far the tooltip backs off (towards the robot, and up) after the pull."""
    overshoot: float = 0.02
    """How far past the target the demonstration pulls the near edge."""
    lean: float = 0.0
    """Lean of the tool body from vertical towards the robot during the pull. Upright by
    default: a 15-45° lean drives the paintbrush's and spatula's wrist (joint 6) or elbow
    (joint 4) into its limit near the end of the pull."""
    reward: RewardWeights = field(default_factory=RewardWeights)
    """Weights of the dense reward terms."""
    teaching: TeachingTolerance = field(
        default_factory=lambda: TeachingTolerance(slide=(0.01, 0.03, 0.01))
    )
    """What a person pulling the box tolerates: the hook's orientation matters, but it may sit
    anywhere along the box's far face (tooltip y) within 3 cm of its middle - half the box's
    half-width, so the pull stays on the face - and 1 cm off the target point along tooltip x
    and z.  Measured (``benchmarks/studies/tolerance_check``, seeds 0-4, the mug and the
    scrub-brush): each tool's own plan held slid by 20 mm along x or z, or 30 mm along y,
    still pulls the box to the target on every seed; the x and z ranges keep a 10 mm margin
    below that."""

    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the box (free body) and the target mark (visual only)."""
        hx, hy, hz = self.box_half_size
        box = spec.worldbody.add_body(name=self.prefixed("box"), pos=[self.box_x, self.box_y, hz])
        box.add_freejoint(name=self.prefixed("box_joint"))
        box.add_geom(
            name=self.prefixed("box_geom"),
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[hx, hy, hz],
            mass=self.box_mass,
            friction=[self.box_friction, 0.005, 0.0001],
            rgba=_BOX_RGBA,
        )
        target = [self.target_x, self.target_y, _TARGET_MARK_HEIGHT]
        spec.worldbody.add_geom(
            name=self.prefixed("target_mark"),
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=target,
            size=[_TARGET_MARK_RADIUS, _TARGET_MARK_HEIGHT, 0],
            contype=0,
            conaffinity=0,
            rgba=_TARGET_RGBA,
        )
        spec.worldbody.add_site(name=self.prefixed("target"), pos=target, size=[0.005, 0, 0])

    def bind(self, model: mujoco.MjModel) -> HookScene:
        """Resolve the box joint and target in ``model``."""
        return HookScene(self, model)

    def nominal_layout(self) -> HookLayout:
        """Box at its nominal pose, square to the pull."""
        return HookLayout(self.box_x, self.box_y, 0.0)

    def sample_layout(self, rng: np.random.Generator) -> HookLayout:
        """Nominal pose plus uniform position and yaw noise."""
        dx, dy = uniform(rng, self.position_range, 2)
        return HookLayout(
            self.box_x + float(dx), self.box_y + float(dy), float(uniform(rng, self.yaw_range))
        )

    def box_pose(self, layout: HookLayout) -> Array:
        """World pose of the box centre in ``layout``."""
        quat = geo.quat_from_axis_angle([0.0, 0.0, 1.0], layout.box_yaw)
        return geo.make_pose([layout.box_x, layout.box_y, self.box_half_size[2]], quat)

    def edge_distance(self, box_pose: Array) -> float:
        """Distance (m) on the table from the target to the box's footprint (0 when under it)."""
        target = np.array([self.target_x, self.target_y, box_pose[2]])
        local = geo.rotate(geo.conjugate(box_pose[3:]), target - box_pose[:3])
        return _outside(local, self.box_half_size)

    def tooltip_waypoints(self, layout: HookLayout) -> tuple[Waypoint, ...]:
        """Over and behind the box, down, pull it past the target, let go, lift, retreat."""
        hx, _, hz = self.box_half_size
        box = self.box_pose(layout)
        pull = geo.rotate(box[3:], [-1.0, 0.0, 0.0])  # the box's -x axis: towards the robot
        behind = box[:3] - (hx + self.clearance) * pull
        behind[2] = self.hook_height
        target = np.array([self.target_x, self.target_y, self.hook_height])
        # Tooltip on the far face of the box whose near edge is `overshoot` past the target.
        end = target + (self.overshoot - 2.0 * hx) * pull
        end[2] = self.hook_height
        # Tooltip frame: +z the pull direction tilted down by the lean, +x down the tool's reach,
        # the tool body leaning back over the box towards the robot.
        side = np.cross([0.0, 0.0, 1.0], pull)
        side /= np.linalg.norm(side)
        z_axis = np.cos(self.lean) * pull - np.sin(self.lean) * np.array([0.0, 0.0, 1.0])
        x_axis = np.cross(side, z_axis)
        quat = frame_pose(np.zeros(3), z_axis, x_axis)[3:]

        def at(point: Array, dz: float = 0.0) -> Array:
            return geo.make_pose(point + np.array([0.0, 0.0, dz]), quat)

        top = 2.0 * hz - self.hook_height
        release = end - self.clearance * pull
        return (
            Waypoint(at(behind, top + self.hover), 2.5, "free"),
            Waypoint(at(behind, top + self.approach), 1.0, "orientation"),
            Waypoint(at(behind), 1.0, "orientation"),
            Waypoint(at(behind + (end - behind) / 3.0), 1.0, "orientation"),
            Waypoint(at(behind + 2.0 * (end - behind) / 3.0), 1.0, "orientation"),
            Waypoint(at(end), 1.0, "orientation"),
            Waypoint(at(release), 0.5, "free"),
            Waypoint(at(release, top + self.hover), 1.0, "free"),
            Waypoint(
                at(release + self.retreat * pull, top + self.hover + self.retreat), 1.0, "free"
            ),
        )


class HookScene(TaskScene):
    """The hooking task bound to a compiled model (per-step maths with ``mju_*`` functions)."""

    observation_labels = (
        "box x (m)",
        "box y (m)",
        "box z (m)",
        "box quat w",
        "box quat x",
        "box quat y",
        "box quat z",
    )

    def __init__(self, task: HookTask, model: mujoco.MjModel) -> None:
        super().__init__(task, model)
        self.task: HookTask = task
        joint = self.id(mujoco.mjtObj.mjOBJ_JOINT, "box_joint")
        self._qpos = slice(model.jnt_qposadr[joint], model.jnt_qposadr[joint] + 7)
        self._qvel = slice(model.jnt_dofadr[joint], model.jnt_dofadr[joint] + 6)
        self._behind = np.array([task.box_half_size[0], 0.0, 0.0])
        self.object_geoms = (self.id(mujoco.mjtObj.mjOBJ_GEOM, "box_geom"),)
        self._initial: tuple[HookLayout | None, float] = (None, 0.0)  # last layout's d₀

    def apply(self, data: mujoco.MjData, layout: HookLayout) -> None:
        """Put the box at its layout pose, at rest."""
        data.qpos[self._qpos] = self.task.box_pose(layout)
        data.qvel[self._qvel] = 0.0

    def metric(self, data: mujoco.MjData, layout: HookLayout) -> Metric:
        """Distance (cm) from the target to the box's closest edge, and 1 − d/d₀."""
        if self._initial[0] is not layout:
            self._initial = (layout, self.task.edge_distance(self.task.box_pose(layout)))
        initial = self._initial[1]
        distance = self.task.edge_distance(data.qpos[self._qpos])
        performance = min(max(1.0 - distance / initial, 0.0), 1.0) if initial > 0 else 1.0
        return Metric(100.0 * distance, performance, {"initial_distance_cm": 100.0 * initial})

    def working_direction(self, data: mujoco.MjData, layout: HookLayout) -> Array:
        """The pull: the box's -x in the table plane, tilted down by the task's lean."""
        pull = np.empty(3)
        mujoco.mju_rotVecQuat(pull, _MINUS_X, data.qpos[self._qpos][3:])
        pull[2] = 0.0
        pull /= max(math.sqrt(pull @ pull), 1e-12)
        lean = self.task.lean
        return math.cos(lean) * pull - math.sin(lean) * _UP

    def focus(self, data: mujoco.MjData, layout: HookLayout) -> Array:
        """The point behind the box's far face at hook height."""
        box = data.qpos[self._qpos]
        point = np.empty(3)
        mujoco.mju_rotVecQuat(point, self._behind, box[3:])
        point += box[:3]
        point[2] = self.task.hook_height
        return point

    def observation(self, data: mujoco.MjData) -> Array:
        """Box position and orientation."""
        return data.qpos[self._qpos].copy()
