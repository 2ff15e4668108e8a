"""Forward kinematics: world poses ``[x, y, z, qw, qx, qy, qz]`` of sites and bodies."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from tooltransfer_env.geometry import Array
from tooltransfer_env.robot.names import ARM_JOINTS, TCP_SITE, ArmIndex, frame_id


def pose_by_id(data: mujoco.MjData, kind: str, index: int) -> Array:
    """World pose of the site or body ``index`` in ``data`` (kinematics must be current).

    The fast path for code that resolved the id once; ``kind`` is ``"site"`` or ``"body"``.
    """
    pose = np.empty(7)
    if kind == "body":
        pose[:3] = data.xpos[index]
        pose[3:] = data.xquat[index]
    else:
        pose[:3] = data.site_xpos[index]
        mujoco.mju_mat2Quat(pose[3:], data.site_xmat[index])
    return pose


def frame_pose(model: mujoco.MjModel, data: mujoco.MjData, name: str, kind: str = "site") -> Array:
    """World pose of the site or body called ``name`` in ``data`` (as of its last forward)."""
    return pose_by_id(data, kind, frame_id(model, name, kind))


def as_arm_q(q: ArrayLike) -> Array:
    """Validate arm joint values: shape ``(7,)``, finite."""
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (len(ARM_JOINTS),):
        raise ValueError(f"arm joint values must have shape ({len(ARM_JOINTS)},); got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"arm joint values contain NaN or inf: {q}")
    return q


class ForwardKinematics:
    """Frame poses for given arm joint values, computed on a private ``MjData``.

    The caller's data is never touched; every other joint of the model stays at ``qpos0``.

    Args:
        model: Any compiled model that contains the arm.
        prefix: Name prefix of the arm in ``model``.
    """

    def __init__(self, model: mujoco.MjModel, prefix: str = "") -> None:
        self.model = model
        self.arm = ArmIndex.from_model(model, prefix)
        self._data = mujoco.MjData(model)

    def pose(self, q: ArrayLike, name: str | None = None, kind: str = "site") -> Array:
        """World pose of frame ``name`` (default: the arm's ``tcp`` site) at arm joints ``q``."""
        name = self.arm.name(TCP_SITE) if name is None else name
        index = frame_id(self.model, name, kind)
        self._data.qpos[self.arm.qpos] = as_arm_q(q)
        mujoco.mj_kinematics(self.model, self._data)
        return pose_by_id(self._data, kind, index)
