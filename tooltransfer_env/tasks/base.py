"""The task contract: a frozen configuration that builds, resets, scores and guides one task.

A task is split in two, so that the configuration can be a cache key and the per-model part can
resolve ids once:

* :class:`Task` - a frozen dataclass of numbers (object sizes, reset ranges, reward weights). It
  adds its objects to an ``MjSpec`` (:meth:`Task.build`), draws a seeded :class:`Layout`
  (:meth:`Task.sample_layout`; zero ranges give the paper's fixed reset), and lists the
  **tooltip waypoints** of a demonstration for that layout (:meth:`Task.tooltip_waypoints`).
* :class:`TaskScene` - the task bound to one compiled model (:meth:`Task.bind`): writes a layout
  into an ``MjData``, reads the metric, the object observation and the dense reward terms with a
  few array operations (no contact scans, no Python loops over bodies).

Waypoints are world poses of the *task tooltip* (the frame named by
``tool.task_tooltips[task]``), so they are the same for every tool; the demonstrator maps them to
end-effector keyframes with ``EE = tooltip_world ∘ tooltip_in_tcp(task)⁻¹``.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.geometry import Array
from tooltransfer_env.validation import check_choice

SUCCESS_THRESHOLD = 0.85
"""Normalized performance at or above which an episode counts as a success (paper Fig. 8)."""

WORKING_SHARE_THRESHOLD = 0.5
"""Least share of the contact impulse on the task objects that the tool's working face must
have delivered along the task's direction for a success (``info["working_contact_share"]``,
:mod:`tooltransfer_env.envs.contacts`): most of the work, so a task done mostly by the hand,
the arm or the tool's side does not count.  Every built-in tool's own plan measures 0.69-1.0
(the hammer's sweep with its cheek the lowest), seeds 0-4."""

REWARD_TERMS = ("performance", "reach", "aim", "success")
"""Names of the dense reward terms; each is reported in ``info`` as ``reward_<name>``."""

CONSTRAINTS = ("position", "orientation", "free")
"""What a keyframe constrains: the tooltip's position, its orientation, or nothing (transit)."""


@dataclass(frozen=True, eq=False)
class Waypoint:
    """One tooltip pose of a demonstration.

    Attributes:
        pose: World pose ``[x, y, z, qw, qx, qy, qz]`` of the task tooltip.
        duration: Time (s) to move there from the previous waypoint (or from the start pose).
        constraint: What this keyframe constrains
        (:data:`tooltransfer_env.tasks.base.CONSTRAINTS`).
    """

    pose: Array
    duration: float
    constraint: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose", geo.as_pose(self.pose, "waypoint pose"))
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"waypoint duration must be positive; got {self.duration}")
        check_choice("constraint", self.constraint, CONSTRAINTS)


@dataclass(frozen=True)
class Metric:
    """A task's score of one world state.

    Attributes:
        score: Raw metric in the paper's unit (pom-poms swept, cm to target, mm pressed).
        performance: Normalized to ``[0, 1]``: 0 is the initial state, 1 the best possible.
        extras: Further task-specific figures (e.g. the hammer's binary ``pressed``).
    """

    score: float
    performance: float
    extras: Mapping[str, float] = dataclasses.field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the performance reaches :data:`SUCCESS_THRESHOLD` (the state's criterion).

        The env's ``info["success"]`` (v1) adds who did the work: :meth:`TaskScene.success`.
        """
        return self.performance >= SUCCESS_THRESHOLD


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the dense reward ``performance·p·w − reach·(d + aim·ℓ·θ) + success·[success]``.

    ``p`` is the progress of the current state (:meth:`TaskScene.progress`), ``w`` the working
    share of the contact impulse, ``d`` the distance (m) from the task tooltip to the point the
    task wants it at (:meth:`TaskScene.focus`), ``θ`` the angle (rad) between the tooltip's
    working normal and the direction the task works along (:meth:`TaskScene.working_direction`),
    ``ℓ`` the tooltip's distance (m) from the TCP and ``[success]`` the episode's success
    (:meth:`TaskScene.success`). Turning the tool by ``θ`` about the TCP moves its tooltip by
    up to ``ℓ·θ``, so with ``aim = 1`` a tooltip that faces the wrong way costs what being that
    far from the focus point costs.
    """

    performance: float = 1.0
    """Weight of the normalized performance (0..1)."""
    reach: float = 0.5
    """Weight of the tooltip's distance (m) to the task's focus point."""
    aim: float = 1.0
    """Weight of the aim error, in units of ``reach`` per tooltip-arc metre."""
    success: float = 0.5
    """Bonus while the episode counts as a success."""


@dataclass(frozen=True)
class TeachingTolerance:
    """What a task's constraints tolerate, per axis, as a person correcting the arm judges it.

    Frames: the *target* tooltip frame is where the source tool's tooltip is at the keyframe
    (+z its working normal).  The minimal-effort teacher
    (:mod:`tooltransfer_env.corrections.teachers`) moves the tool the least it must for these
    to hold, then, being indifferent within them, scatters across them.

    * Tooltip-position keyframes: the tooltip goes on the target point; the tool may be turned
      about it by any rotation whose rotation vector, in the target frame, has components
      within ``rotation`` (rad, about x, y and z).
    * Orientation keyframes: the orientation is matched; the tooltip may slide from the target
      point by up to ``slide`` (m) along x, y and z of the target frame.

    Each task's numbers are measured (``benchmarks/studies/tolerance_check``: every replacement
    tool's own plan held displaced to each corner, alone and combined, on seeds 0-4); its
    docstring gives the measurement and the margin.
    """

    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Half-ranges (rad) of the tool's turn about the target tooltip frame's x, y and z."""
    slide: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Half-ranges (m) of the tooltip's slide along the target tooltip frame's x, y and z."""

    def __post_init__(self) -> None:
        for name, limit in (("rotation", np.pi), ("slide", np.inf)):
            values = tuple(float(value) for value in getattr(self, name))
            if len(values) != 3 or not all(0.0 <= value <= limit for value in values):
                unit = "rad, each in [0, pi]" if name == "rotation" else "m, each >= 0"
                raise ValueError(
                    f"teaching tolerance {name} must be 3 half-ranges ({unit}); "
                    f"got {getattr(self, name)}"
                )
            object.__setattr__(self, name, values)


class Layout(abc.ABC):  # noqa: B024 - a marker base: each task's layout is a frozen dataclass
    """Where a task's objects are placed in one episode (drawn by :meth:`Task.sample_layout`)."""


_RESET_RANGE = "reset_range"


def reset_range(default: float) -> float:
    """A dataclass field holding a reset half-range (``Task.fixed`` sets it to zero)."""
    return dataclasses.field(default=default, metadata={_RESET_RANGE: True})


def uniform(rng: np.random.Generator, half_range: float, size: int | None = None) -> Array:
    """Uniform draw in ``[-half_range, half_range]`` (zero without using the generator)."""
    if half_range == 0:
        return np.zeros(() if size is None else size)
    return rng.uniform(-half_range, half_range, size=size)


class Task(abc.ABC):
    """A task's configuration (subclasses are frozen dataclasses of numbers).

    Subclasses set :attr:`name` (one of :data:`tooltransfer_env.tasks.TASKS`), :attr:`score_unit`
    and :attr:`default_episode_steps`, declare their reset half-ranges with :func:`reset_range`,
    and implement the abstract methods.
    """

    name: ClassVar[str]
    """Task name, one of ``("hook", "sweep", "hammer")``."""
    score_unit: ClassVar[str]
    """Unit of :attr:`Metric.score`."""
    default_episode_steps: ClassVar[int]
    """Registered episode length in env steps at the default frame skip (50 Hz)."""
    reward: RewardWeights
    teaching: TeachingTolerance
    """What the task's constraints tolerate (the minimal-effort teacher reads it)."""

    @abc.abstractmethod
    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the task's bodies, joints, geoms and sites to ``spec`` (names start ``<name>/``)."""

    @abc.abstractmethod
    def bind(self, model: mujoco.MjModel) -> TaskScene:
        """Resolve the task's ids in a model compiled from a spec this task built into."""

    @abc.abstractmethod
    def nominal_layout(self) -> Layout:
        """The paper's fixed object placement."""

    @abc.abstractmethod
    def sample_layout(self, rng: np.random.Generator) -> Layout:
        """A seeded placement within the configured ranges (nominal when they are zero)."""

    @abc.abstractmethod
    def tooltip_waypoints(self, layout: Layout) -> tuple[Waypoint, ...]:
        """Tooltip waypoints of a demonstration in ``layout`` (6-11, one keyframe each)."""

    def fixed(self) -> Task:
        """The same task with every reset range zero (the paper's fixed reset)."""
        ranges = [f.name for f in dataclasses.fields(self) if f.metadata.get(_RESET_RANGE)]
        return dataclasses.replace(self, **dict.fromkeys(ranges, 0.0))

    def prefixed(self, local: str) -> str:
        """Model-wide name of a task element, e.g. ``"box"`` → ``"hook/box"``."""
        return f"{self.name}/{local}"


class TaskScene(abc.ABC):
    """A task bound to one compiled model: ids resolved once, per-step reads are array ops.

    Args:
        task: The task configuration.
        model: A model compiled from a spec ``task.build`` added its objects to.
    """

    observation_labels: tuple[str, ...]
    """One label per element of :meth:`observation` (documents the observation table)."""
    object_geoms: tuple[int, ...]
    """Geom ids of the objects the task moves (the env attributes their contacts to the tool
    or to the robot's own body: :mod:`tooltransfer_env.envs.contacts`)."""

    def __init__(self, task: Task, model: mujoco.MjModel) -> None:
        self.task = task
        self.model = model

    def id(self, kind: mujoco.mjtObj, local: str) -> int:
        """Id of the task element ``local`` of ``kind``; a missing one names the model's others."""
        name = self.task.prefixed(local)
        index = mujoco.mj_name2id(self.model, kind, name)
        if index < 0:
            raise ValueError(
                f"the model has no {kind.name} {name!r}; was it built with {type(self.task)}?"
            )
        return index

    @abc.abstractmethod
    def apply(self, data: mujoco.MjData, layout: Layout) -> None:
        """Write ``layout`` into ``data`` (qpos, qvel, mocap poses of the task objects)."""

    @abc.abstractmethod
    def metric(self, data: mujoco.MjData, layout: Layout) -> Metric:
        """Score the current state of ``data`` for an episode that started from ``layout``."""

    @abc.abstractmethod
    def focus(self, data: mujoco.MjData, layout: Layout) -> Array:
        """World point (3,) the task tooltip should go to now (for the reach reward)."""

    @abc.abstractmethod
    def observation(self, data: mujoco.MjData) -> Array:
        """The task objects' state, labelled by :attr:`observation_labels`."""

    def success(self, metric: Metric, working_share: float) -> bool:
        """Whether an episode in this state, with this working share, counts as a success.

        The state's criterion (:attr:`Metric.success`) and the tool's working face having
        delivered at least :data:`WORKING_SHARE_THRESHOLD` of the contact impulse on the
        task objects.
        """
        return metric.success and working_share >= WORKING_SHARE_THRESHOLD

    def progress(self, metric: Metric) -> float:
        """The state's progress (0..1) that the reward's performance term pays for."""
        return metric.performance

    @abc.abstractmethod
    def working_direction(self, data: mujoco.MjData, layout: Layout) -> Array:
        """World unit vector (3,) the tooltip's working normal (its +z) should face now."""

    def reward_terms(
        self,
        data: mujoco.MjData,
        layout: Layout,
        tooltip: Array,
        metric: Metric,
        working_share: float = 1.0,
        normal: Array | None = None,
        lever: float = 0.0,
    ) -> dict[str, float]:
        """Weighted dense reward terms by name (:data:`REWARD_TERMS`); they sum to the reward.

        ``tooltip`` is the task tooltip's world position, ``normal`` its working normal (world
        unit vector; ``None``: no aim term) and ``lever`` its distance (m) from the TCP. The
        performance term pays :meth:`progress` times ``working_share`` (the episode's share of
        the contact impulse on the task objects delivered by the tool's working face):
        progress made with the hand, the arm or the tool's other surfaces earns nothing. The
        success term is :meth:`success` with that share. ``working_share=1`` scores the state
        alone.
        """
        weights = self.task.reward
        offset = tooltip - self.focus(data, layout)
        distance = math.sqrt(offset @ offset)
        angle = 0.0
        if normal is not None:
            cosine = float(normal @ self.working_direction(data, layout))
            angle = math.acos(min(max(cosine, -1.0), 1.0))
        return {
            "performance": weights.performance * self.progress(metric) * working_share,
            "reach": -weights.reach * distance,
            "aim": -weights.reach * weights.aim * lever * angle,
            "success": weights.success * float(self.success(metric, working_share)),
        }
