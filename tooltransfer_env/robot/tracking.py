"""Per-step tracking IK: damped least squares from the previous solution.

Control loops solve IK at every control step for targets that move millimetres per step.
The full solver (:class:`tooltransfer_env.robot.ik.InverseKinematics`, mink's quadratic
program per Newton step) costs ~0.8 ms on a task scene - several times the physics of a
step - so per-step users take this lighter one: damped-least-squares Newton steps on the
seven arm joints, from the previous solution, with a null-space pull towards ``home`` (the
arm has one redundant joint; continuous joints are pulled to the copy of their home angle
nearest to them) and clipping to the joint limits.  It reads kinematics from a private
``MjData`` (the simulation is never touched) and costs a few tens of microseconds per step.
Far targets are approached over several calls (each step's joint change is bounded), which
is what a position-controlled arm does anyway.  The environments call it once per step;
``InverseKinematics.track`` takes a few steps and falls back to mink when they do not reach
its tolerances.
"""

from __future__ import annotations

import mujoco
import numpy as np

from tooltransfer_env.geometry import Array
from tooltransfer_env.robot.names import ArmIndex

DAMPING = 1e-4
"""Levenberg-Marquardt damping λ² of the 6×6 system (m², rad²)."""
POSTURE_GAIN = 0.05
"""Default fraction of the joint distance to ``home`` removed per step in the null space."""
MAX_STEP = 0.3
"""Largest joint change (rad, max norm) of one Newton step."""


def as_index(addresses: Array) -> slice | Array:
    """A slice for consecutive addresses (a view, cheaper than fancy indexing), else the array."""
    addresses = np.asarray(addresses)
    if np.array_equal(addresses, np.arange(addresses[0], addresses[0] + len(addresses))):
        return slice(int(addresses[0]), int(addresses[0]) + len(addresses))
    return addresses


class TrackingIK:
    """Joint targets that put a site (default ``tcp``) at a world pose, step to step.

    Args:
        model: Compiled model containing the arm.
        arm: The arm's index in ``model``.
        site: Id of the driven site, rigidly attached to the gripper (default: ``tcp``).
        iterations: Newton steps per call at most.
        position_tolerance: Stop early when the position error is below this (m).
        rotation_tolerance: ... and the rotation error below this (rad).
        posture_gain: Fraction of the null-space distance to ``home`` removed per step.

    After :meth:`solve`, ``converged`` says whether the tolerances were met, ``steps`` how
    many Newton steps were taken, and ``position_error`` / ``rotation_error`` (m, rad) are the
    errors of the returned joint values when converged, else of the iterate before the last
    step.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        arm: ArmIndex,
        site: int | None = None,
        iterations: int = 1,
        position_tolerance: float = 1e-4,
        rotation_tolerance: float = 1e-3,
        posture_gain: float = POSTURE_GAIN,
    ) -> None:
        self.model = model
        self.arm = arm
        self.iterations = iterations
        self.posture_gain = posture_gain
        self._data = mujoco.MjData(model)
        self._site = arm.tcp_site if site is None else int(site)
        self._body = int(model.site_bodyid[self._site])
        self._point = np.zeros(3)
        self._dof = as_index(arm.dof)
        self._qadr = as_index(arm.qpos)
        self._lower = np.where(arm.limited, arm.ranges[:, 0], -np.inf)
        self._upper = np.where(arm.limited, arm.ranges[:, 1], np.inf)
        self._home = np.asarray(arm.home_qpos, dtype=np.float64)
        # posture() adds whole turns to the continuous joints only (a zero turn for the others)
        self._turn = np.where(np.asarray(arm.limited), 0.0, 2 * np.pi)
        self._jac = np.zeros((6, model.nv))  # rows: position then rotation Jacobian
        self._jacp, self._jacr = self._jac[:3], self._jac[3:]
        # The arm's columns: a view kept for consecutive dofs, else a copy taken per step.
        self._jacobian = self._jac[:, self._dof] if isinstance(self._dof, slice) else None
        self._error = np.zeros(6)
        self._position_error, self._rotation_error = self._error[:3], self._error[3:]
        self._site_xpos = self._data.site_xpos[self._site]  # views of the private kinematics
        self._site_xmat = self._data.site_xmat[self._site]
        self._magnitude = np.zeros(len(arm.dof))
        self._quat = np.zeros(4)
        self._inverse = np.zeros(4)
        self._difference = np.zeros(4)
        self._damping = DAMPING * np.eye(6)
        self._solution = np.zeros(6)
        self._position_tolerance_sq = position_tolerance**2
        self._rotation_tolerance_sq = rotation_tolerance**2
        self.converged = False
        self.steps = 0
        self.position_error = np.inf
        self.rotation_error = np.inf

    def posture(self, q: Array) -> Array:
        """The home posture nearest to ``q``: continuous joints keep their whole turns."""
        return self._home + self._turn * np.rint((q - self._home) / (2 * np.pi))

    def solve(
        self,
        target: Array,
        q: Array,
        iterations: int | None = None,
        offset: Array | None = None,
    ) -> Array:
        """Arm joint values (7,) nearer to putting the site at ``target`` (pose, unit quat).

        With ``offset`` (a pose in the site frame) the point ``site ∘ offset`` is driven.
        """
        model, data, error, site = self.model, self._data, self._error, self._site
        q = q.copy()
        posture = None
        self.converged = False
        self.steps = 0
        point = self._point
        for _ in range(self.iterations if iterations is None else iterations):
            data.qpos[self._qadr] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mju_mat2Quat(self._quat, self._site_xmat)
            if offset is None:
                point[:] = self._site_xpos
            else:  # the driven point and frame: site ∘ offset
                mujoco.mju_rotVecQuat(point, offset[:3], self._quat)
                point += self._site_xpos
                mujoco.mju_mulQuat(self._quat, self._quat.copy(), offset[3:])
            np.subtract(target[:3], point, out=self._position_error)
            mujoco.mju_negQuat(self._inverse, self._quat)
            mujoco.mju_mulQuat(self._difference, target[3:], self._inverse)
            mujoco.mju_quat2Vel(self._rotation_error, self._difference, 1.0)
            position_sq = self._position_error @ self._position_error
            rotation_sq = self._rotation_error @ self._rotation_error
            self.position_error, self.rotation_error = position_sq**0.5, rotation_sq**0.5
            if position_sq < self._position_tolerance_sq and (
                rotation_sq < self._rotation_tolerance_sq
            ):
                self.converged = True
                break
            mujoco.mj_comPos(model, data)
            if offset is None:
                mujoco.mj_jacSite(model, data, self._jacp, self._jacr, site)
            else:
                mujoco.mj_jac(model, data, self._jacp, self._jacr, point, self._body)
            jacobian = self._jac[:, self._dof] if self._jacobian is None else self._jacobian
            # Damped least squares plus a null-space pull v towards home:
            # step = v + Jᵀ (J Jᵀ + λ² I)⁻¹ (e − J v)  (= J⁺e + (I − J⁺J) v).
            if posture is None:  # only when a step is taken: a held target costs no more
                posture = self.posture(q)
            pull = self.posture_gain * (posture - q)
            system = jacobian @ jacobian.T
            system += self._damping
            mujoco.mju_cholFactor(system, 0.0)
            mujoco.mju_cholSolve(self._solution, system, error - jacobian @ pull)
            step = pull + jacobian.T @ self._solution
            largest = np.maximum.reduce(np.abs(step, out=self._magnitude))
            if largest > MAX_STEP:
                step *= MAX_STEP / largest
            q += step
            self.steps += 1
            np.minimum(np.maximum(q, self._lower, out=q), self._upper, out=q)  # a clip
        return q
