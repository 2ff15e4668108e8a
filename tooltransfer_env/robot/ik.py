"""Inverse kinematics of the arm: a frame rigidly attached to the gripper to a world pose.

The solver moves only the seven arm joints of whatever model it is given (tools, objects and
the fingers stay frozen), so it works on task scenes as well as on the bare arm.

* :meth:`InverseKinematics.solve` runs damped Newton steps of mink's quadratic program
  (FrameTask + a small PostureTask towards ``home``, joint limits as inequalities) from a warm
  start. When the posture pull stalls the last fractions of a millimetre it is switched off to
  polish; if the warm start does not converge the solve restarts from ``home``.
* :meth:`InverseKinematics.track` is the cheap path for the small moves between control steps:
  a few damped least-squares steps on the arm's own Jacobian columns (posture in the null
  space, limits by clipping), falling back to :meth:`solve` when they do not converge.

A result that missed the tolerances says so (``success=False`` with the remaining errors); it
is never passed off as a solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike

from tooltransfer_env.geometry import Array, as_pose, compose, inverse, relative
from tooltransfer_env.robot.kinematics import as_arm_q, pose_by_id
from tooltransfer_env.robot.names import GRIPPER_BODY, TCP_SITE, ArmIndex, frame_id
from tooltransfer_env.robot.tracking import TrackingIK

_SOLVER = "daqp"
_STALL_RATIO = 0.9  # an iteration must shrink the error to this fraction, else posture is dropped
_TRACK_ITERATIONS = 3  # damped least-squares steps before track() falls back to solve()
_TRACK_FALLBACK_ITERATIONS = 8
_TRACK_POSTURE_GAIN = 0.02  # fraction of the null-space posture error removed per track step


@dataclass(frozen=True)
class IKResult:
    """Outcome of one IK solve.

    Attributes:
        q: Arm joint values (7,): the solution, or the best iterate when ``success`` is false.
        success: Whether both errors are within the solver's tolerances.
        position_error: Distance (m) between the driven point and the target.
        rotation_error: Geodesic angle (rad) between the driven frame and the target.
        iterations: Iterations used (over all restarts and fallbacks).
    """

    q: Array
    success: bool
    position_error: float
    rotation_error: float
    iterations: int


class InverseKinematics:
    """Solves for arm joint values that put a frame rigidly attached to the TCP at a pose.

    Args:
        model: Any compiled model containing the arm.
        frame: Name of the driven site or body (default: the arm's ``tcp`` site). It must be
            rigidly attached to the gripper (e.g. a tool's tooltip site).
        kind: ``"site"`` or ``"body"``.
        prefix: Name prefix of the arm in ``model``.
        position_tolerance: Success threshold on the position error (m).
        rotation_tolerance: Success threshold on the rotation error (rad).
        max_iterations: Newton iterations per start in :meth:`solve`.
        posture_cost: Weight of the pull towards ``home`` (per rad; the frame task weighs 1 per
            m and per rad). Small, so that it biases the solution by well under the tolerances.
        lm_damping: mink's Levenberg-Marquardt damping of the frame task (scaled by the squared
            error), which shortens steps far from the target.
        damping: Constant damping of every step (regularizes singular configurations; it does
            not move the converged solution).
        max_step: Largest change of any joint (rad) per iteration; longer steps are scaled down.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        frame: str | None = None,
        kind: str = "site",
        prefix: str = "",
        *,
        position_tolerance: float = 1e-4,
        rotation_tolerance: float = 1e-3,
        max_iterations: int = 60,
        posture_cost: float = 1e-3,
        lm_damping: float = 1e-3,
        damping: float = 1e-4,
        max_step: float = 0.6,
    ) -> None:
        for label, value in (
            ("position_tolerance", position_tolerance),
            ("rotation_tolerance", rotation_tolerance),
            ("max_iterations", max_iterations),
            ("max_step", max_step),
            ("damping", damping),
        ):
            if not value > 0:
                raise ValueError(f"{label} must be positive; got {value}")
        self.model = model
        self.arm = ArmIndex.from_model(model, prefix)
        self.frame = self.arm.name(TCP_SITE) if frame is None else frame
        self.kind = kind
        self.frame_id = frame_id(model, self.frame, kind)
        self._body = self.frame_id if kind == "body" else int(model.site_bodyid[self.frame_id])
        if model.body_weldid[self._body] != model.body_weldid[self.arm.gripper_body]:
            raise ValueError(
                f"frame {self.frame!r} is not rigidly attached to the gripper "
                f"{self.arm.name(GRIPPER_BODY)!r}; IK can only drive such frames"
            )
        self.position_tolerance = position_tolerance
        self.rotation_tolerance = rotation_tolerance
        self.max_iterations = max_iterations
        self.max_step = max_step
        self._damping = damping

        self._configuration = mink.Configuration(model)
        self._frame_task = mink.FrameTask(
            self.frame, kind, position_cost=1.0, orientation_cost=1.0, lm_damping=lm_damping
        )
        cost = np.zeros(model.nv)
        cost[self.arm.dof] = posture_cost
        self._posture_task = mink.PostureTask(model, cost=cost)
        self._qpos = model.qpos0.copy()
        self._qpos[self.arm.qpos] = self.arm.home_qpos
        self._limits = [mink.ConfigurationLimit(model)]
        frozen = np.setdiff1d(np.arange(model.nv), self.arm.dof).tolist()
        self._constraints = [mink.DofFreezingTask(model, frozen)] if frozen else []
        self._lower = np.where(self.arm.limited, self.arm.ranges[:, 0], -np.inf)
        self._upper = np.where(self.arm.limited, self.arm.ranges[:, 1], np.inf)

        self._tracker = TrackingIK(
            model,
            self.arm,
            position_tolerance=position_tolerance,
            rotation_tolerance=rotation_tolerance,
            posture_gain=_TRACK_POSTURE_GAIN,
        )
        self._tcp_to_frame = self._frame_in_tcp()

    # ----------------------------------------------------------------- public API

    def solve(
        self,
        target: ArrayLike,
        q_init: ArrayLike | None = None,
        frame_offset: ArrayLike | None = None,
        max_iterations: int | None = None,
        restart: bool = True,
    ) -> IKResult:
        """Arm joint values that put the frame (∘ ``frame_offset``) at the world pose ``target``.

        Args:
            target: World pose ``[x, y, z, qw, qx, qy, qz]`` (quaternion normalized here).
            q_init: Warm start (7,), default ``home``; clipped into the joint limits.
            frame_offset: Optional pose, in the driven frame, of the point that must reach
                ``target`` (e.g. a tooltip given in the TCP frame).
            max_iterations: Override of the per-start iteration budget.
            restart: Retry from ``home`` when the warm start does not converge.
        """
        target = single_pose(target, "IK target")
        offset = None if frame_offset is None else single_pose(frame_offset, "frame offset")
        start = self.arm.home_qpos if q_init is None else as_arm_q(q_init)
        budget = self.max_iterations if max_iterations is None else int(max_iterations)
        if budget < 1:
            raise ValueError(f"max_iterations must be >= 1; got {budget}")
        return self._solve(target, start, offset, budget, restart)

    def track(
        self, target: ArrayLike, q_previous: ArrayLike, frame_offset: ArrayLike | None = None
    ) -> IKResult:
        """Cheap solve for a target close to the pose at ``q_previous`` (one control step).

        Takes up to three damped least-squares steps (:class:`TrackingIK`); if they do not
        reach the tolerances it falls back to :meth:`solve` from their result (no restart),
        so the answer is as trustworthy as :meth:`solve`'s.
        """
        target = single_pose(target, "IK target")
        offset = None if frame_offset is None else single_pose(frame_offset, "frame offset")
        point = self._tcp_to_frame if offset is None else compose(self._tcp_to_frame, offset)
        tracker = self._tracker
        q = np.clip(as_arm_q(q_previous), self._lower, self._upper)
        q = tracker.solve(target, q, _TRACK_ITERATIONS + 1, point)
        if tracker.converged:
            return IKResult(q, True, tracker.position_error, tracker.rotation_error, tracker.steps)
        fallback = self._solve(target, q, offset, _TRACK_FALLBACK_ITERATIONS, restart=False)
        return IKResult(
            fallback.q,
            fallback.success,
            fallback.position_error,
            fallback.rotation_error,
            _TRACK_ITERATIONS + 1 + fallback.iterations,
        )

    # ------------------------------------------------------------ mink (full) solve

    def _solve(
        self, target: Array, start: Array, offset: Array | None, budget: int, restart: bool
    ) -> IKResult:
        frame_target = target if offset is None else compose(target, inverse(offset))
        self._frame_task.set_target(mink.SE3(np.concatenate([frame_target[3:], frame_target[:3]])))
        best = self._run(np.clip(start, self._lower, self._upper), target, offset, budget, 0)
        if best.success or not restart or np.allclose(start, self.arm.home_qpos):
            return best
        again = self._run(self.arm.home_qpos, target, offset, budget, best.iterations)
        if again.success or self._score(again) < self._score(best):
            return again
        return IKResult(best.q, False, best.position_error, best.rotation_error, again.iterations)

    def _score(self, result: IKResult) -> float:
        return (
            result.position_error / self.position_tolerance
            + result.rotation_error / self.rotation_tolerance
        )

    def _run(
        self, q_start: Array, target: Array, offset: Array | None, budget: int, used: int
    ) -> IKResult:
        configuration = self._configuration
        qpos = self._qpos.copy()
        qpos[self.arm.qpos] = q_start
        configuration.update(qpos)
        self._posture_task.set_target(self._posture_target(q_start))
        tasks = [self._frame_task, self._posture_task]
        best = IKResult(q_start.copy(), False, np.inf, np.inf, used)
        previous = np.inf
        for iteration in range(budget + 1):
            pose = self._driven_pose(configuration.data, offset)
            position_error, rotation_error = _pose_errors(pose, target)
            current = IKResult(
                configuration.data.qpos[self.arm.qpos].copy(),
                position_error <= self.position_tolerance
                and rotation_error <= self.rotation_tolerance,
                position_error,
                rotation_error,
                used + iteration,
            )
            score = self._score(current)
            if current.success:
                return current
            if score < self._score(best):
                best = current
            if iteration == budget:
                break
            if len(tasks) == 2 and score > _STALL_RATIO * previous:
                tasks = [self._frame_task]  # the posture pull now only biases the solution
            previous = score
            velocity = mink.solve_ik(
                configuration,
                tasks,
                dt=1.0,
                solver=_SOLVER,
                damping=self._damping,
                limits=self._limits,
                constraints=self._constraints,
            )
            largest = np.max(np.abs(velocity))
            if largest > self.max_step:
                velocity *= self.max_step / largest
            configuration.integrate_inplace(velocity, 1.0)
        return IKResult(best.q, False, best.position_error, best.rotation_error, used + budget)

    # ------------------------------------------------------------------ helpers

    def _posture_target(self, q: Array) -> Array:
        # Continuous joints: aim at the copy of the home angle nearest to q (no unwinding).
        target = self._qpos.copy()
        target[self.arm.qpos] = self._tracker.posture(q)
        return target

    def _frame_in_tcp(self) -> Array:
        """The driven frame's pose in the ``tcp`` frame (constant: both ride the gripper)."""
        data = mujoco.MjData(self.model)
        data.qpos[:] = self._qpos
        mujoco.mj_kinematics(self.model, data)
        tcp = pose_by_id(data, "site", self.arm.tcp_site)
        return relative(tcp, pose_by_id(data, self.kind, self.frame_id))

    def _driven_pose(self, data: mujoco.MjData, offset: Array | None) -> Array:
        pose = pose_by_id(data, self.kind, self.frame_id)
        if offset is None:
            return pose
        moved = np.empty(7)
        mujoco.mju_rotVecQuat(moved[:3], offset[:3], pose[3:])
        moved[:3] += pose[:3]
        mujoco.mju_mulQuat(moved[3:], pose[3:], offset[3:])
        return moved


def single_pose(value: ArrayLike, what: str) -> Array:
    """Validate one pose ``(7,)``: finite, non-zero quaternion (returned normalized)."""
    pose = as_pose(value, what)
    if pose.shape != (7,):
        raise ValueError(f"{what} must be a single pose of shape (7,); got shape {pose.shape}")
    return pose


def _pose_errors(pose: Array, target: Array) -> tuple[float, float]:
    """Position distance (m) and geodesic angle (rad) between two unit-quaternion poses."""
    dot = min(1.0, abs(float(np.dot(pose[3:], target[3:]))))
    return float(np.linalg.norm(pose[:3] - target[:3])), 2.0 * float(np.arccos(dot))
