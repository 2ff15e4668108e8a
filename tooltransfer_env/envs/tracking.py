"""Per-step TCP tracking IK for the environments: damped least squares from a warm start.

The environments solve IK at every control step for targets that move millimetres per step.
``tooltransfer_env.robot.ik.InverseKinematics`` (mink, a QP per Newton step) costs ~0.8 ms per
solve on a task scene - several times the physics of a step - so the env uses this lighter
solver: one damped-least-squares Newton step (by default) on the seven arm joints, from the previous
solution, with a null-space pull towards ``home`` (the arm has one redundant joint) and clipping
to the joint limits. It reads kinematics from a private ``MjData`` (the simulation is never
touched) and costs a few tens of microseconds. Far targets are approached over several steps
(each step's joint change is bounded), which is what a position-controlled arm does anyway.
"""

from __future__ import annotations

import mujoco
import numpy as np

from tooltransfer_env.geometry import Array
from tooltransfer_env.robot.names import ArmIndex

_DAMPING = 1e-4
"""Levenberg-Marquardt damping λ² of the 6×6 system (m², rad²)."""
_POSTURE_GAIN = 0.05
"""Fraction of the joint distance to ``home`` removed per step in the null space."""
_MAX_STEP = 0.3
"""Largest joint change (rad, max norm) of one Newton step."""


def _as_index(addresses: Array) -> slice | Array:
    """A slice for consecutive addresses (a view, cheaper than fancy indexing), else the array."""
    addresses = np.asarray(addresses)
    if np.array_equal(addresses, np.arange(addresses[0], addresses[0] + len(addresses))):
        return slice(int(addresses[0]), int(addresses[0]) + len(addresses))
    return addresses


class TrackingIK:
    """Joint targets that put the ``tcp`` site at a world pose, warm-started step to step.

    Args:
        model: Compiled model containing the arm.
        arm: The arm's index in ``model``.
        iterations: Newton steps per call at most.
        position_tolerance: Stop early when the position error is below this (m).
        rotation_tolerance: ... and the rotation error below this (rad).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        arm: ArmIndex,
        iterations: int = 1,
        position_tolerance: float = 1e-4,
        rotation_tolerance: float = 1e-3,
    ) -> None:
        self.model = model
        self.arm = arm
        self.iterations = iterations
        self._data = mujoco.MjData(model)
        self._site = arm.tcp_site
        self._dof = _as_index(arm.dof)
        self._qadr = _as_index(arm.qpos)
        self._lower = np.where(arm.limited, arm.ranges[:, 0], -np.inf)
        self._upper = np.where(arm.limited, arm.ranges[:, 1], np.inf)
        self._home = np.asarray(arm.home_qpos, dtype=np.float64)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._jacobian = np.zeros((6, len(arm.dof)))
        self._error = np.zeros(6)
        self._quat = np.zeros(4)
        self._inverse = np.zeros(4)
        self._difference = np.zeros(4)
        self._damping = _DAMPING * np.eye(6)
        self._solution = np.zeros(6)
        self._position_tolerance_sq = position_tolerance**2
        self._rotation_tolerance_sq = rotation_tolerance**2

    def solve(self, target: Array, q: Array) -> Array:
        """Arm joint values (7,) nearer to putting ``tcp`` at ``target`` (pose, unit quat)."""
        model, data, error, site = self.model, self._data, self._error, self._site
        q = q.copy()
        for _ in range(self.iterations):
            data.qpos[self._qadr] = q
            mujoco.mj_kinematics(model, data)
            np.subtract(target[:3], data.site_xpos[site], out=error[:3])
            mujoco.mju_mat2Quat(self._quat, data.site_xmat[site])
            mujoco.mju_negQuat(self._inverse, self._quat)
            mujoco.mju_mulQuat(self._difference, target[3:], self._inverse)
            mujoco.mju_quat2Vel(error[3:], self._difference, 1.0)
            if (
                error[:3] @ error[:3] < self._position_tolerance_sq
                and error[3:] @ error[3:] < self._rotation_tolerance_sq
            ):
                break
            mujoco.mj_comPos(model, data)
            mujoco.mj_jacSite(model, data, self._jacp, self._jacr, site)
            jacobian = self._jacobian
            jacobian[:3] = self._jacp[:, self._dof]
            jacobian[3:] = self._jacr[:, self._dof]
            # Damped least squares plus a null-space pull v towards home:
            # step = v + Jᵀ (J Jᵀ + λ² I)⁻¹ (e − J v)  (= J⁺e + (I − J⁺J) v).
            posture = _POSTURE_GAIN * (self._home - q)
            system = jacobian @ jacobian.T
            system += self._damping
            mujoco.mju_cholFactor(system, 0.0)
            mujoco.mju_cholSolve(self._solution, system, error - jacobian @ posture)
            step = posture + jacobian.T @ self._solution
            largest = max(step.max(), -step.min())
            if largest > _MAX_STEP:
                step *= _MAX_STEP / largest
            q += step
            np.maximum(q, self._lower, out=q)
            np.minimum(q, self._upper, out=q)
        return q
