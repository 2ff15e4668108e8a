"""Hammering (paper Fig. 6c): press a peg down into its holder.

A peg stands in a holder block, on a vertical slide joint whose friction (``frictionloss``)
holds it against the tool's weight and light touches: only a firm press or a strike moves it,
and the joint's range stops it at the maximum depth. The holder is a mocap body so the reset
can move it without touching the shared model. Metric (paper Sec. 5.3): "a binary metric of
whether the peg was pressed any lower from its initial position". ``performance`` is that
binary: 1 when the peg is lower than at reset by more than :data:`PRESSED_THRESHOLD`, else 0
(also ``extras["pressed"]``). The graded depth stays available: ``score`` is the depth in mm,
``extras["depth_fraction"]`` is depth / maximum depth, and the dense reward's performance term
uses that fraction, so a reinforcement learner is rewarded for a partial press.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import mujoco
import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.geometry import Array, frame_pose
from tooltransfer_env.tasks.base import (
    SUCCESS_THRESHOLD,
    WORKING_SHARE_THRESHOLD,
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

_HOLDER_RGBA = (0.55, 0.4, 0.25, 1.0)
_PEG_RGBA = (0.85, 0.15, 0.15, 1.0)
PRESSED_THRESHOLD = 0.001
"""Depth (m) beyond which the peg counts as pressed lower (the binary metric).

1 mm: far above the creep of the friction-held peg under a resting tool (none: the friction
constraint is near-hard), far below the 30 mm travel; "any lower" as a measurable amount.
"""
_STRIKE_DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class HammerLayout(Layout):
    """Where the holder stands: centre ``(x, y)`` on the table (m)."""

    holder_x: float
    holder_y: float


@dataclass(frozen=True)
class HammerTask(Task):
    """Hammering task configuration (lengths in m, forces in N, masses in kg, angles in rad)."""

    name: ClassVar[str] = "hammer"
    score_unit: ClassVar[str] = "mm"
    default_episode_steps: ClassVar[int] = 500

    holder_x: float = 0.55
    """Nominal x of the holder centre."""
    holder_y: float = 0.0
    """Nominal y of the holder centre."""
    holder_half_size: tuple[float, float, float] = (0.04, 0.04, 0.04)
    """Half extents of the holder block (its top is at twice the last one)."""
    peg_radius: float = 0.012
    """Radius of the peg."""
    peg_exposed: float = 0.04
    """Height of the peg top above the holder top at reset."""
    peg_length: float = 0.08
    """Length of the peg (its bottom stays above the table at full depth)."""
    peg_mass: float = 0.05
    """Mass of the peg."""
    max_depth: float = 0.03
    """Travel of the slide joint: how far the peg can be pressed."""
    holding_force: float = 15.0
    """Friction (N) of the slide joint: a press must exceed it to move the peg (a 0.5 kg
    hammer resting on it weighs 5 N; the arm presses with tens of newtons)."""
    peg_damping: float = 2.0
    """Viscous damping (N s/m) of the slide joint."""
    position_range: float = reset_range(0.005)
    """Half-range of the uniform holder position noise at reset (per axis)."""
    press_margin: float = 0.015
    """How far below the fully pressed peg top the demonstration presses the tooltip."""
    approach: float = 0.01
    """Height above the peg top where the tooltip stops before pressing."""
    hover: float = 0.1
    """Transit height of the tooltip above the peg top."""
    strike_lift: float = 0.05
    """Height above the peg top the tooltip is lifted to before striking."""
    heading: float = 0.0
    """Direction (yaw from +x) the tooltip's +x points: the tool body lies opposite."""
    reward: RewardWeights = field(default_factory=RewardWeights)
    """Weights of the dense reward terms."""
    teaching: TeachingTolerance = field(
        default_factory=lambda: TeachingTolerance(rotation=tuple(np.radians([20.0, 20.0, 60.0])))
    )
    """What a person pressing the peg tolerates: the face on the peg top, tilted from square
    by up to 20° about either tooltip x or y, and the tool turned about the peg (tooltip z)
    by up to 60° from ``heading``.  Measured with each replacement tool's own plan held turned
    for the whole plan (``benchmarks/studies/tolerance_check``, seeds 0-4, the mug and the
    scrub-brush): tilted by 30° about x or y, or turned by 90° about z, both press the peg on
    every seed; the declared ranges keep a 10° and a 30° margin."""

    def __post_init__(self) -> None:
        if self.peg_length > self.peg_top - self.max_depth:
            raise ValueError(
                f"peg_length {self.peg_length} m would reach the table at full depth; the most "
                f"is peg top - max depth = {self.peg_top - self.max_depth:.3f} m"
            )

    @property
    def peg_top(self) -> float:
        """Height of the peg top at reset."""
        return 2.0 * self.holder_half_size[2] + self.peg_exposed

    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the holder (mocap block) with the peg on a friction-held slide joint."""
        hx, hy, hz = self.holder_half_size
        holder = spec.worldbody.add_body(
            name=self.prefixed("holder"), pos=[self.holder_x, self.holder_y, 0.0], mocap=True
        )
        holder.add_geom(
            name=self.prefixed("holder_geom"),
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[0.0, 0.0, hz],
            size=[hx, hy, hz],
            rgba=_HOLDER_RGBA,
        )
        half_length = 0.5 * self.peg_length
        peg = holder.add_body(name=self.prefixed("peg"), pos=[0.0, 0.0, self.peg_top - half_length])
        peg.add_joint(
            name=self.prefixed("peg_slide"),
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0.0, 0.0, 1.0],
            range=[-self.max_depth, 0.0],
            frictionloss=self.holding_force,
            damping=self.peg_damping,
            # A near-hard friction constraint: MuJoCo's default soft one lets a held peg creep.
            solref_friction=[0.004, 1.0],
            solimp_friction=[0.9999, 0.9999, 0.001, 0.5, 2.0],
            solref_limit=[0.004, 1.0],
        )
        peg.add_geom(
            name=self.prefixed("peg_geom"),
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[self.peg_radius, half_length, 0],
            mass=self.peg_mass,
            rgba=_PEG_RGBA,
        )
        # The slide joint guides the peg; MuJoCo's parent-child filter keeps it from touching
        # the holder it stands in.
        peg.add_site(name=self.prefixed("peg_top"), pos=[0.0, 0.0, half_length], size=[0.004, 0, 0])

    def bind(self, model: mujoco.MjModel) -> HammerScene:
        """Resolve the holder, the peg joint and its top in ``model``."""
        return HammerScene(self, model)

    def nominal_layout(self) -> HammerLayout:
        """Holder at its nominal place."""
        return HammerLayout(self.holder_x, self.holder_y)

    def sample_layout(self, rng: np.random.Generator) -> HammerLayout:
        """Nominal place plus uniform position noise."""
        dx, dy = uniform(rng, self.position_range, 2)
        return HammerLayout(self.holder_x + float(dx), self.holder_y + float(dy))

    def tooltip_waypoints(self, layout: HammerLayout) -> tuple[Waypoint, ...]:
        """Above the peg, down to it, press it home, lift, strike, retreat."""
        heading = np.array([np.cos(self.heading), np.sin(self.heading), 0.0])
        quat = frame_pose(np.zeros(3), _STRIKE_DOWN, heading)[3:]
        top = self.peg_top
        pressed = top - self.max_depth - self.press_margin

        def above(height: float) -> Array:
            return geo.make_pose([layout.holder_x, layout.holder_y, height], quat)

        return (
            Waypoint(above(top + self.hover), 2.5, "free"),
            Waypoint(above(top + self.approach), 1.5, "position"),
            Waypoint(above(pressed), 1.0, "position"),
            Waypoint(above(top - self.max_depth + self.strike_lift), 1.0, "position"),
            Waypoint(above(pressed), 0.4, "position"),
            Waypoint(above(top + self.hover), 1.5, "free"),
        )


class HammerScene(TaskScene):
    """The hammering task bound to a compiled model."""

    observation_labels = (
        "peg top x (m)",
        "peg top y (m)",
        "peg top z (m)",
        "peg depth (m)",
        "peg depth rate (m/s)",
    )

    def __init__(self, task: HammerTask, model: mujoco.MjModel) -> None:
        super().__init__(task, model)
        self.task: HammerTask = task
        holder = self.id(mujoco.mjtObj.mjOBJ_BODY, "holder")
        self._mocap = model.body_mocapid[holder]
        joint = self.id(mujoco.mjtObj.mjOBJ_JOINT, "peg_slide")
        self._qpos = model.jnt_qposadr[joint]
        self._qvel = model.jnt_dofadr[joint]
        self.object_geoms = (self.id(mujoco.mjtObj.mjOBJ_GEOM, "peg_geom"),)

    def depth(self, data: mujoco.MjData) -> float:
        """How far (m) the peg is pressed below its start (the slide joint's negative position)."""
        return float(-data.qpos[self._qpos])

    def peg_top(self, data: mujoco.MjData) -> Array:
        """World position of the peg top."""
        point = data.mocap_pos[self._mocap].copy()
        point[2] = self.task.peg_top - self.depth(data)
        return point

    def apply(self, data: mujoco.MjData, layout: HammerLayout) -> None:
        """Move the holder to its layout place; the peg starts up, at rest."""
        data.mocap_pos[self._mocap] = [layout.holder_x, layout.holder_y, 0.0]
        data.mocap_quat[self._mocap] = [1.0, 0.0, 0.0, 0.0]
        data.qpos[self._qpos] = 0.0
        data.qvel[self._qvel] = 0.0

    def metric(self, data: mujoco.MjData, layout: HammerLayout) -> Metric:
        """Depth pressed (mm); performance the paper's binary ``pressed``; the graded fraction."""
        depth = max(self.depth(data), 0.0)
        pressed = float(depth > PRESSED_THRESHOLD)
        fraction = min(depth / self.task.max_depth, 1.0)
        return Metric(1000.0 * depth, pressed, {"pressed": pressed, "depth_fraction": fraction})

    def success(self, metric: Metric, working_share: float) -> bool:
        """Pressed to :data:`SUCCESS_THRESHOLD` of the travel, mostly by the tool's face.

        The binary "pressed any lower" is met by a bump of any part of the arm or tool; the
        graded depth at the threshold every task's performance uses (0.85 of 30 mm, 25.5 mm)
        is a press, and the working share says the tool's face pressed it down.
        """
        return (
            metric.extras["depth_fraction"] >= SUCCESS_THRESHOLD
            and working_share >= WORKING_SHARE_THRESHOLD
        )

    def progress(self, metric: Metric) -> float:
        """The graded depth fraction, so a partial press earns reward."""
        return metric.extras["depth_fraction"]

    def working_direction(self, data: mujoco.MjData, layout: HammerLayout) -> Array:
        """Straight down: the press."""
        return _STRIKE_DOWN

    def focus(self, data: mujoco.MjData, layout: HammerLayout) -> Array:
        """The peg top."""
        return self.peg_top(data)

    def observation(self, data: mujoco.MjData) -> Array:
        """Peg top position, depth and its rate."""
        top = self.peg_top(data)
        return np.array([top[0], top[1], top[2], self.depth(data), -data.qvel[self._qvel]])
