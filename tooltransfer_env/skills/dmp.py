"""Cartesian DMP task model (position + quaternion), trained on demonstration keyframes.

The paper trains a Dynamic Movement Primitive on each keyframe demonstration and plans the
task with it (Sec. 5.1).  We use the maintained ``movement_primitives`` implementation
(``CartesianDMP``, quaternions ``[w, x, y, z]`` like MuJoCo).  A keyframe demonstration is
turned into a dense trajectory by minimum-jerk segments between consecutive keyframes -
what replaying the keyframes on the arm produces - and the DMP imitates that trajectory.
"""

from __future__ import annotations

import numpy as np
from movement_primitives.dmp import CartesianDMP
from numpy.typing import ArrayLike

from tooltransfer_env import geometry as geo
from tooltransfer_env.geometry import Array
from tooltransfer_env.plan import Plan
from tooltransfer_env.robot.trajectory import PosePath

DEFAULT_DT = 0.01
"""Planning step (s) of the dense trajectory."""
DEFAULT_WEIGHTS_PER_DIM = 50
"""Basis functions per dimension; 50 reproduces 8-12 keyframes to well under 1 mm."""


def keyframe_trajectory(
    keyframe_poses: ArrayLike, keyframe_times: ArrayLike, dt: float = DEFAULT_DT
) -> tuple[Array, Array]:
    """Dense ``(times, poses)`` through the keyframes: min-jerk position, slerp orientation."""
    poses = geo.as_pose(keyframe_poses, "keyframe poses")
    times = np.asarray(keyframe_times, dtype=np.float64)
    if poses.ndim != 2 or len(poses) < 2 or times.shape != (len(poses),):
        raise ValueError(
            f"need K >= 2 keyframe poses (K, 7) and K times; got {poses.shape}, {times.shape}"
        )
    if not np.all(np.isfinite(times)):
        raise ValueError(f"keyframe times must be finite: {times}")
    path = PosePath(poses[0], poses[1:], np.diff(times))
    dense_times = np.arange(0.0, path.duration + 0.5 * dt, dt)
    return dense_times + times[0], np.stack([path.pose_at(t) for t in dense_times])


class TaskModel:
    """A Cartesian DMP trained on one keyframe demonstration; ``plan()`` reproduces the task.

    Args:
        keyframe_poses: ``(K, 7)`` EE poses of the demonstration, K >= 2.
        keyframe_times: ``(K,)`` increasing times (s); the first is taken as 0.
        constraints: one label per keyframe (see :data:`tooltransfer_env.plan.CONSTRAINTS`).
        dt: planning step (s).
        weights_per_dim: DMP basis functions per dimension.
    """

    def __init__(
        self,
        keyframe_poses: ArrayLike,
        keyframe_times: ArrayLike,
        constraints: tuple[str, ...] = (),
        dt: float = DEFAULT_DT,
        weights_per_dim: int = DEFAULT_WEIGHTS_PER_DIM,
    ) -> None:
        times = np.asarray(keyframe_times, dtype=np.float64)
        times = times - times[0] if times.ndim == 1 and len(times) else times
        demo_times, demo_poses = keyframe_trajectory(keyframe_poses, times, dt)
        # Keep quaternions on one hemisphere so the DMP sees a continuous signal.
        signs = np.where(np.sum(demo_poses[1:, 3:] * demo_poses[:-1, 3:], axis=1) < 0, -1.0, 1.0)
        demo_poses[1:, 3:] *= np.cumprod(signs)[:, None]
        self.keyframe_times = times
        self.constraints = tuple(constraints)
        self.dt = dt
        self._dmp = CartesianDMP(
            execution_time=float(demo_times[-1]), dt=dt, n_weights_per_dim=weights_per_dim
        )
        self._dmp.imitate(demo_times, demo_poses)
        self._start = demo_poses[0]
        self._goal = demo_poses[-1]

    def plan(self, start: ArrayLike | None = None, goal: ArrayLike | None = None) -> Plan:
        """Plan the task from ``start`` to ``goal`` (default: the demonstration's own)."""
        start_pose = self._start if start is None else geo.as_pose(start, "start pose")
        goal_pose = self._goal if goal is None else geo.as_pose(goal, "goal pose")
        self._dmp.configure(start_y=start_pose, goal_y=goal_pose)
        times, poses = self._dmp.open_loop()
        return Plan(times - times[0], poses, self.keyframe_times, self.constraints)
