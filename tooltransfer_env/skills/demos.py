"""Keyframe demonstrations, their DMP task models, and executing a plan in an environment.

The paper's demonstrations (Sec. 5.1) are 7-12 keyframes of the end-effector (EE, site ``tcp``)
pose, recorded while a person moved the arm holding the source tool; objects were reset to the
same place every time. Here the demonstrator is the task's list of tooltip waypoints
(``Task.tooltip_waypoints``) for the episode's layout: each world tooltip pose becomes the EE
keyframe that puts the tool's task tooltip there,
``EE = tooltip_world ∘ tooltip_in_tcp(task)⁻¹``. The first keyframe is the arm's ``home`` pose
(demonstrations start from it); every keyframe carries its constraint label (tooltip position,
orientation, or free transit), which the correction oracle needs.

Example::

    import gymnasium as gym
    import tooltransfer_env
    from tooltransfer_env.skills.demos import demonstrate, execute_plan, task_model

    demo = demonstrate("sweep", "paintbrush", seed=0)
    plan = task_model(demo).plan()
    env = gym.make("ToolTransfer/Sweep-Paintbrush-v2", control_mode="ee_pose")
    print(execute_plan(env, plan, seed=demo.seed).performance)  # 1.0
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import seeding

from tooltransfer_env import geometry as geo
from tooltransfer_env import tasks
from tooltransfer_env.envs import scene as scenes
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.geometry import Array
from tooltransfer_env.robot.trajectory import min_jerk_poses
from tooltransfer_env.skills.dmp import TaskModel
from tooltransfer_env.skills.plan import Plan

APPROACH_TIME = 1.0
"""Time (s) to move from ``home`` to a plan that starts elsewhere (``execute_plan`` and the
correction oracle)."""
SETTLE_TIME = 0.5
"""Time (s) ``execute_plan`` holds the last pose so objects come to rest before scoring."""
_SAME_POSITION = 1e-3
_SAME_ANGLE = np.radians(1.0)


@dataclass(frozen=True)
class Execution:
    """What executing a plan achieved, read from the simulated world at the episode's end.

    Attributes:
        score: The task's metric in the paper's unit (cm, pom-poms, pressed).
        performance: ``score`` normalized to 0..1.
        success: The env's ``info["success"]``: the task done, mostly by the tool's working
            face (``ToolTransferEnv``'s *Success*).
        steps: Environment steps taken.
        truncated: Whether the episode's step limit cut the plan short.
        extras: The task's further measures (e.g. the hammer's ``depth_fraction``) and the
            contact attribution (``tool_contact_share``, ``working_contact_share``, ...).
    """

    score: float
    performance: float
    success: bool
    steps: int
    truncated: bool
    extras: dict[str, Any]

    @classmethod
    def from_info(cls, info: dict[str, Any], steps: int, truncated: bool) -> Execution:
        """The execution an env's final ``info`` describes."""
        ignored = {"score", "performance", "success", "tooltip_position"}
        extras = {k: v for k, v in info.items() if k not in ignored and not k.startswith("reward_")}
        return cls(
            float(info["score"]),
            float(info["performance"]),
            bool(info["success"]),
            int(steps),
            bool(truncated),
            extras,
        )


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One keyframe demonstration of a task with a tool.

    Attributes:
        task: Task name.
        tool: Tool name.
        seed: Reset seed of the episode demonstrated (``env.reset(seed=seed)`` reproduces it).
        randomize: Whether the episode's layout was randomized.
        layout: Object layout of that episode.
        keyframe_poses: ``(K, 7)`` EE poses; the first is ``home``.
        keyframe_times: ``(K,)`` times (s) from 0.
        constraints: ``K`` labels from :data:`tooltransfer_env.tasks.base.CONSTRAINTS`.
        tooltip_poses: ``(K, 7)`` world poses of the task tooltip at the keyframes.
    """

    task: str
    tool: str
    seed: int | None
    randomize: bool
    layout: tasks.Layout
    keyframe_poses: Array
    keyframe_times: Array
    constraints: tuple[str, ...]
    tooltip_poses: Array


def demonstrate(
    task: str | tasks.Task, tool: str, seed: int | None = 0, *, randomize: bool = True
) -> Demonstration:
    """The keyframe demonstration of ``task`` with ``tool`` in the episode ``reset(seed=seed)``.

    ``randomize`` must match the environment the demonstration is executed in (its layout is
    drawn exactly as ``ToolTransferEnv.reset`` draws it).
    """
    configuration = tasks.make(task)
    configuration = configuration if randomize else configuration.fixed()
    scene = scenes.scene(configuration, tool)
    rng, _ = seeding.np_random(seed)
    layout = configuration.sample_layout(rng)
    waypoints = configuration.tooltip_waypoints(layout)
    tooltip_in_tcp = scene.tool.tooltip_in_tcp(configuration.name)
    home_tooltip = geo.compose(scene.home_tcp, tooltip_in_tcp)
    tooltip_poses = np.stack([home_tooltip, *(w.pose for w in waypoints)])
    keyframe_poses = geo.compose(tooltip_poses, geo.inverse(tooltip_in_tcp))
    times = np.concatenate([[0.0], np.cumsum([w.duration for w in waypoints])])
    return Demonstration(
        task=configuration.name,
        tool=scene.tool.name,
        seed=seed,
        randomize=randomize,
        layout=layout,
        keyframe_poses=keyframe_poses,
        keyframe_times=times,
        constraints=("free", *(w.constraint for w in waypoints)),
        tooltip_poses=tooltip_poses,
    )


def task_model(demo: Demonstration) -> TaskModel:
    """The Cartesian DMP trained on ``demo``'s keyframes (paper Sec. 5.1)."""
    return TaskModel(demo.keyframe_poses, demo.keyframe_times, demo.constraints)


def approach(start: Array, end: Array, dt: float, duration: float = APPROACH_TIME) -> Array:
    """Targets ``(N, 7)`` of a min-jerk/slerp move from ``start`` to ``end`` over ``duration``.

    One target per control step of ``dt``; ``start`` is excluded, ``end`` is the last.
    """
    steps = max(1, round(duration / dt))
    return min_jerk_poses(start, end, np.arange(1, steps + 1) * dt / duration)


def plan_targets(plan: Plan, dt: float, start: Array, settle: float = SETTLE_TIME) -> Array:
    """``(N, 7)`` EE targets, one per control step of ``dt``: approach, the plan, then a hold.

    The approach (``APPROACH_TIME``, min-jerk, slerp) runs from ``start`` to the plan's first pose
    only when they differ by more than 1 mm or 1°.
    """
    first = plan.poses[0]
    distance, angle = geo.pose_distance(start, first)
    pieces = []
    if distance > _SAME_POSITION or angle > _SAME_ANGLE:
        pieces.append(approach(start, first, dt))
    pieces.append(plan.poses_at(np.arange(0.0, plan.duration + settle, dt)))
    return np.concatenate(pieces)


def execute_plan(
    env: gym.Env,
    plan: Plan,
    seed: int | None = None,
    settle: float = SETTLE_TIME,
    on_step: Callable[[mujoco.MjData], None] | None = None,
) -> Execution:
    """Reset ``env`` (an ``ee_pose`` env) with ``seed``, follow ``plan``, return the score.

    Returns the :class:`Execution` the episode's end describes.  ``on_step(data)``
    runs after the reset and after every step (e.g. a video's
    :meth:`~tooltransfer_env.envs.video.FrameRecorder.capture`).
    """
    base = env.unwrapped
    if not isinstance(base, ToolTransferEnv) or base.control_mode != "ee_pose":
        raise ValueError("execute_plan needs a ToolTransferEnv with control_mode='ee_pose'")
    _, info = env.reset(seed=seed)
    if on_step is not None:
        on_step(base.data)
    targets = plan_targets(plan, base.dt, base.tcp_pose(), settle)
    if on_step is None and env is base and base.render_mode is None:  # nobody watches
        steps, truncated, info = base.follow_targets(targets)  # observe the end only
    else:
        steps, truncated = 0, False
        for target in targets:
            _, _, terminated, truncated, info = env.step(target)
            steps += 1
            if on_step is not None:
                on_step(base.data)
            if terminated or truncated:
                break
    return Execution.from_info(info, steps, truncated)
