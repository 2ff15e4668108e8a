"""Sweeping (paper Fig. 6b): sweep pom-poms off the top of a yellow box.

A static yellow box stands on the table with ten small, light, soft pom-poms (free spheres) on
its top, in two rows along its length. The sweep tooltip comes down beyond one end of the box
and sweeps along the top past the other end, three times side by side. The box is turned by
``heading`` about the vertical; its frame (origin at the centre of its footprint, +y along its
length) is the frame of the layout, and the sweep runs along its −y axis. Metric (paper
Sec. 5.3): the number of pom-poms no longer on the box top (centre outside the top's footprint
or below its surface). Normalized: swept / total.
"""

from __future__ import annotations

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

_BOX_RGBA = (0.95, 0.8, 0.1, 1.0)
_POMPOM_COLOURS = (
    (0.9, 0.2, 0.2, 1.0),
    (0.2, 0.6, 0.9, 1.0),
    (0.3, 0.8, 0.3, 1.0),
    (0.9, 0.5, 0.1, 1.0),
    (0.7, 0.3, 0.8, 1.0),
)
_DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class SweepLayout(Layout):
    """Start positions ``(n, 3)`` of the pom-pom centres (world, m)."""

    positions: tuple[tuple[float, float, float], ...]

    def array(self) -> Array:
        """The positions as an ``(n, 3)`` array."""
        return np.asarray(self.positions, dtype=np.float64)


@dataclass(frozen=True)
class SweepTask(Task):
    """Sweeping task configuration (lengths in m, masses in kg, angles in rad)."""

    name: ClassVar[str] = "sweep"
    score_unit: ClassVar[str] = "pom-poms"
    default_episode_steps: ClassVar[int] = 1000

    box_x: float = 0.5
    """x of the box centre."""
    box_y: float = 0.0
    """y of the box centre."""
    box_half_size: tuple[float, float, float] = (0.04, 0.11, 0.04)
    """Half extents of the yellow box (across, along the sweep, up); its top is at
    ``2 * box_half_size[2]``. The top is 8 cm wide, about the pile's width: a pom-pom pushed
    aside falls off."""
    heading: float = np.radians(30.0)
    """Yaw of the box about the vertical (0: its length along the world y axis). Sweeping along
    world −y (heading 0) drives the hammer's wrist (joint 6) into its limit; 10-60° keeps
    every built-in tool reachable, and 30° is the middle of that range."""
    pompoms: int = 10
    """Number of pom-poms (an even number: two rows)."""
    pompom_radius: float = 0.012
    """Radius of a pom-pom."""
    pompom_mass: float = 0.002
    """Mass of a pom-pom."""
    pompom_friction: tuple[float, float, float] = (1.2, 0.005, 0.002)
    """Sliding, torsional and rolling friction of a pom-pom (fuzzy: they barely roll)."""
    pompom_solref: tuple[float, float] = (0.01, 1.0)
    """Contact time constant (s) and damping ratio of a pom-pom: soft, squashed by the tool."""
    pompom_solimp: tuple[float, float, float, float, float] = (0.8, 0.95, 0.004, 0.5, 2.0)
    """Contact impedance of a pom-pom (softer than MuJoCo's default)."""
    pompom_spacing: float = 0.03
    """Distance between neighbouring pom-pom centres in the nominal grid."""
    pile_y: float = 0.03
    """Box-frame y of the pile's centre (upstream of the box centre)."""
    jitter: float = reset_range(0.003)
    """Half-range of the uniform noise on each pom-pom's x and y at reset (small enough that
    neighbours never overlap)."""
    sweep_height: float = 0.018
    """Tooltip height above the box top during a stroke. Sweep tooltips sit up to 1.5 cm up
    the working face from the tool's end, so this keeps every built-in tool ≥ 2 mm clear of
    the top while its face still covers the pom-poms' centres."""
    start_margin: float = 0.03
    """How far outside the upstream edge a stroke starts (beyond the box)."""
    end_margin: float = 0.04
    """How far past the downstream edge a stroke ends."""
    stroke_offsets: tuple[float, ...] = (-0.015, 0.0, 0.015)
    """Box-frame x of the strokes, one after the other: the narrowest sweep face (the
    paintbrush's) is 2.5 cm wide, and pom-poms it pushes off-centre roll aside."""
    hover: float = 0.08
    """Transit height of the tooltip above the box top."""
    reward: RewardWeights = field(default_factory=RewardWeights)
    """Weights of the dense reward terms."""
    teaching: TeachingTolerance = field(
        default_factory=lambda: TeachingTolerance(rotation=tuple(np.radians([30.0, 5.0, 5.0])))
    )
    """What a person sweeping tolerates: the face on the stroke's point (+z the push), turned
    about the vertical tooltip x axis (the stroke's yaw) by up to 30°, pitched about y and
    leant about z by up to 5° each.  Measured with each replacement tool's own plan held
    turned for the whole plan (``benchmarks/studies/tolerance_check``, seeds 0-4, the mug and
    the scrub-brush): turned by 45° about x both sweep every pom-pom on every seed (30° keeps
    a 15° margin); pitched by 10° too; leant by 10° the scrub-brush loses pom-poms on 2 seeds
    of 5, so lean stays at the 5° that every seed tolerates, and so does pitch, since the
    scrub-brush pitched and leant by 7.5° together fails on all of seeds 0-9."""

    def __post_init__(self) -> None:
        if self.pompoms < 2 or self.pompoms % 2:
            raise ValueError(f"pompoms must be an even number >= 2; got {self.pompoms}")
        if self.pompom_spacing - 2.0 * self.jitter < 2.0 * self.pompom_radius:
            raise ValueError(
                f"pom-poms {self.pompom_spacing} m apart with {self.jitter} m jitter could overlap "
                f"(radius {self.pompom_radius} m): need spacing - 2 jitter >= 2 radius"
            )

    @property
    def top(self) -> float:
        """Height of the box top."""
        return 2.0 * self.box_half_size[2]

    @property
    def box_quat(self) -> Array:
        """Orientation of the box (and of the layout frame) in the world."""
        return geo.quat_from_axis_angle([0.0, 0.0, 1.0], self.heading)

    def on_box(self, local: Array) -> Array:
        """World points of points given in the box frame (``(..., 3)``, z up from the table)."""
        return np.array([self.box_x, self.box_y, 0.0]) + geo.rotate(self.box_quat, local)

    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the static box and the pom-poms (soft, light free spheres)."""
        hx, hy, hz = self.box_half_size
        spec.worldbody.add_geom(
            name=self.prefixed("box"),
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[self.box_x, self.box_y, hz],
            quat=self.box_quat,
            size=[hx, hy, hz],
            rgba=_BOX_RGBA,
        )
        for i, position in enumerate(self.nominal_layout().positions):
            body = spec.worldbody.add_body(name=self.prefixed(f"pompom_{i}"), pos=position)
            body.add_freejoint(name=self.prefixed(f"pompom_{i}_joint"))
            body.add_geom(
                name=self.prefixed(f"pompom_{i}_geom"),
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[self.pompom_radius, 0, 0],
                mass=self.pompom_mass,
                condim=6,
                friction=self.pompom_friction,
                solref=self.pompom_solref,
                solimp=self.pompom_solimp,
                rgba=_POMPOM_COLOURS[i % len(_POMPOM_COLOURS)],
            )

    def bind(self, model: mujoco.MjModel) -> SweepScene:
        """Resolve the pom-pom joints in ``model``."""
        return SweepScene(self, model)

    def nominal_layout(self) -> SweepLayout:
        """Two rows along the sweep, resting on the box top upstream of its centre."""
        columns = self.pompoms // 2
        along = (np.arange(columns) - (columns - 1) / 2.0) * self.pompom_spacing
        across = np.array([-0.5, 0.5]) * self.pompom_spacing
        local = [(x, self.pile_y + y, self.top + self.pompom_radius) for y in along for x in across]
        return SweepLayout(tuple(tuple(float(v) for v in p) for p in self.on_box(local)))

    def sample_layout(self, rng: np.random.Generator) -> SweepLayout:
        """The nominal grid with each pom-pom moved by uniform noise in x and y."""
        positions = self.nominal_layout().array()
        positions[:, :2] += uniform(rng, self.jitter, 2 * self.pompoms).reshape(-1, 2)
        return SweepLayout(tuple(tuple(float(v) for v in p) for p in positions))

    def tooltip_waypoints(self, layout: SweepLayout) -> tuple[Waypoint, ...]:
        """Per stroke: above the near end, down beside the box, along the top past the far end."""
        hy = self.box_half_size[1]
        # Tooltip frame: +z the sweep direction (the box's -y), +x straight down to the top, so
        # the tool rises above the tooltip and its working face spans the box's width.
        direction = geo.rotate(self.box_quat, [0.0, -1.0, 0.0])
        quat = frame_pose(np.zeros(3), direction, _DOWN)[3:]
        sweep, hover = self.top + self.sweep_height, self.top + self.hover
        start, end = hy + self.start_margin, -hy - self.end_margin
        waypoints: list[Waypoint] = []
        for i, x in enumerate(self.stroke_offsets):
            above, down, past = self.on_box([[x, start, hover], [x, start, sweep], [x, end, sweep]])
            waypoints += [
                Waypoint(geo.make_pose(above, quat), 2.0 if i == 0 else 1.5, "free"),
                Waypoint(geo.make_pose(down, quat), 1.0, "position"),
                Waypoint(geo.make_pose(past, quat), 2.0, "position"),
            ]
        lift = self.on_box([0.0, end, hover])
        return (*waypoints, Waypoint(geo.make_pose(lift, quat), 1.0, "free"))


class SweepScene(TaskScene):
    """The sweeping task bound to a compiled model."""

    def __init__(self, task: SweepTask, model: mujoco.MjModel) -> None:
        super().__init__(task, model)
        self.task: SweepTask = task
        joints = [
            self.id(mujoco.mjtObj.mjOBJ_JOINT, f"pompom_{i}_joint") for i in range(task.pompoms)
        ]
        qpos = model.jnt_qposadr[joints]
        dof = model.jnt_dofadr[joints]
        self._position = (qpos[:, None] + np.arange(3)).ravel()
        self._quat = (qpos[:, None] + np.arange(3, 7)).ravel()
        self._velocity = (dof[:, None] + np.arange(6)).ravel()
        self._centre = np.array([task.box_x, task.box_y, 0.0])
        self.object_geoms = tuple(
            self.id(mujoco.mjtObj.mjOBJ_GEOM, f"pompom_{i}_geom") for i in range(task.pompoms)
        )
        self._rotation = geo.quat_to_matrix(task.box_quat)  # box frame -> world
        self._stroke = -self._rotation[:, 1]
        hx, hy, _ = task.box_half_size
        self._low = np.array([-hx, -hy, task.top])
        self._high = np.array([hx, hy, np.inf])
        self.observation_labels = tuple(
            f"pom-pom {i} {axis} (m)" for i in range(task.pompoms) for axis in "xyz"
        )

    def positions(self, data: mujoco.MjData) -> Array:
        """Pom-pom centres ``(n, 3)``."""
        return data.qpos[self._position].reshape(-1, 3)

    def local(self, data: mujoco.MjData) -> Array:
        """Pom-pom centres ``(n, 3)`` in the box frame."""
        return (self.positions(data) - self._centre) @ self._rotation

    def on_top(self, data: mujoco.MjData) -> Array:
        """Which pom-poms still lie on the box top (centre above the top, inside its footprint)."""
        return self._on_top(self.local(data))

    def _on_top(self, local: Array) -> Array:
        """:meth:`on_top` of pom-pom centres already in the box frame (the metric's one test)."""
        return ((local >= self._low) & (local <= self._high)).all(axis=1)

    def apply(self, data: mujoco.MjData, layout: SweepLayout) -> None:
        """Put the pom-poms at their layout positions, upright and at rest."""
        data.qpos[self._position] = layout.array().ravel()
        data.qpos[self._quat] = np.tile([1.0, 0.0, 0.0, 0.0], self.task.pompoms)
        data.qvel[self._velocity] = 0.0

    def metric(self, data: mujoco.MjData, layout: SweepLayout) -> Metric:
        """Pom-poms swept off the top, and that count over the total."""
        swept = int(self.task.pompoms - np.count_nonzero(self.on_top(data)))
        return Metric(float(swept), swept / self.task.pompoms)

    def working_direction(self, data: mujoco.MjData, layout: SweepLayout) -> Array:
        """The stroke: the box's -y."""
        return self._stroke

    def focus(self, data: mujoco.MjData, layout: SweepLayout) -> Array:
        """Upstream side of the pom-poms still on top (the box's far end once all are off)."""
        local = self.local(data)
        remaining = local[self._on_top(local)]
        if len(remaining) == 0:
            point = np.array([0.0, self._low[1], self.task.top])
        else:
            point = remaining.sum(axis=0) / len(remaining)
            point[1] = remaining[:, 1].max() + 2.0 * self.task.pompom_radius
        return self._centre + self._rotation @ point

    def observation(self, data: mujoco.MjData) -> Array:
        """Pom-pom centres, flattened."""
        return data.qpos[self._position].copy()
