"""Names in the Jaco2 MJCF and the ids they resolve to, looked up once per compiled model.

Task scenes attach the arm with ``MjSpec`` under a prefix (e.g. ``"arm/"``), so every lookup
takes that prefix. Code elsewhere uses an :class:`ArmIndex` instead of raw indices.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooltransfer_env.validation import check_choice

ARM_JOINTS: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, 8))
ARM_ACTUATORS: tuple[str, ...] = ARM_JOINTS  # each position actuator is named like its joint
FINGER_JOINTS: tuple[str, ...] = ("left_finger_slide", "right_finger_slide")
GRIPPER_ACTUATOR = "gripper"
BASE_BODY = "base"
FLANGE_BODY = "link_7"
GRIPPER_BODY = "gripper_base"
TCP_SITE = "tcp"
TOOL_MOUNT_SITE = "tool_mount"
HOME_KEY = "home"

FRAME_KINDS: dict[str, mujoco.mjtObj] = {
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "body": mujoco.mjtObj.mjOBJ_BODY,
}

_COUNTS: dict[mujoco.mjtObj, str] = {
    mujoco.mjtObj.mjOBJ_SITE: "nsite",
    mujoco.mjtObj.mjOBJ_BODY: "nbody",
    mujoco.mjtObj.mjOBJ_JOINT: "njnt",
    mujoco.mjtObj.mjOBJ_ACTUATOR: "nu",
    mujoco.mjtObj.mjOBJ_KEY: "nkey",
}

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]


def names_of(model: mujoco.MjModel, obj: mujoco.mjtObj) -> list[str]:
    """All names of one kind of MuJoCo object in ``model`` (unnamed ones skipped)."""
    count = getattr(model, _COUNTS[obj])
    return [n for n in (mujoco.mj_id2name(model, obj, i) for i in range(count)) if n]


def object_id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str, kind: str) -> int:
    """Id of the object ``name``; unknown names raise ``ValueError`` listing the valid ones."""
    index = mujoco.mj_name2id(model, obj, name)
    if index < 0:
        check_choice(f"{kind} name", name, names_of(model, obj))
    return index


def frame_id(model: mujoco.MjModel, name: str, kind: str = "site") -> int:
    """Id of a frame (a site or a body) by name, validating both the kind and the name."""
    check_choice("frame kind", kind, FRAME_KINDS)
    return object_id(model, FRAME_KINDS[kind], name, kind)


def _frozen(values: ArrayLike) -> NDArray:
    array = np.array(values)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class ArmIndex:
    """Addresses and ids of the arm inside one compiled model (read-only arrays).

    Attributes:
        prefix: Name prefix the arm was attached with ("" for the bare arm model).
        joint_ids: Ids of ``joint_1``…``joint_7``.
        qpos: Their ``qpos`` addresses.
        dof: Their ``qvel``/dof addresses.
        actuators: Ids of the seven joint position actuators.
        gripper_actuator: Id of the ``gripper`` actuator.
        finger_qpos: ``qpos`` addresses of the two finger slides.
        tcp_site: Id of the ``tcp`` site.
        tool_mount_site: Id of the ``tool_mount`` site.
        base_body: Id of the ``base`` body.
        flange_body: Id of ``link_7`` (its origin is the tool flange).
        gripper_body: Id of the gripper base body (carries ``tcp``).
        limited: Which arm joints have position limits.
        ranges: ``(7, 2)`` joint ranges (meaningless where not limited).
        home_qpos: Arm joint values of the ``home`` keyframe.
        home_ctrl: Arm actuator targets of the ``home`` keyframe.
        home_gripper_ctrl: Gripper target of the ``home`` keyframe.
    """

    prefix: str
    joint_ids: IntArray
    qpos: IntArray
    dof: IntArray
    actuators: IntArray
    gripper_actuator: int
    finger_qpos: IntArray
    tcp_site: int
    tool_mount_site: int
    base_body: int
    flange_body: int
    gripper_body: int
    limited: NDArray[np.bool_]
    ranges: FloatArray
    home_qpos: FloatArray
    home_ctrl: FloatArray
    home_gripper_ctrl: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel, prefix: str = "") -> ArmIndex:
        """Look every arm name up in ``model`` (names carry ``prefix``)."""
        joint = mujoco.mjtObj.mjOBJ_JOINT
        joint_ids = [object_id(model, joint, prefix + n, "joint") for n in ARM_JOINTS]
        finger_ids = [object_id(model, joint, prefix + n, "joint") for n in FINGER_JOINTS]
        actuator = mujoco.mjtObj.mjOBJ_ACTUATOR
        actuators = [object_id(model, actuator, prefix + n, "actuator") for n in ARM_ACTUATORS]
        gripper = object_id(model, actuator, prefix + GRIPPER_ACTUATOR, "actuator")
        key = object_id(model, mujoco.mjtObj.mjOBJ_KEY, prefix + HOME_KEY, "keyframe")
        qpos = model.jnt_qposadr[joint_ids]
        site, body = mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_BODY
        return cls(
            prefix=prefix,
            joint_ids=_frozen(joint_ids),
            qpos=_frozen(qpos),
            dof=_frozen(model.jnt_dofadr[joint_ids]),
            actuators=_frozen(actuators),
            gripper_actuator=gripper,
            finger_qpos=_frozen(model.jnt_qposadr[finger_ids]),
            tcp_site=object_id(model, site, prefix + TCP_SITE, "site"),
            tool_mount_site=object_id(model, site, prefix + TOOL_MOUNT_SITE, "site"),
            base_body=object_id(model, body, prefix + BASE_BODY, "body"),
            flange_body=object_id(model, body, prefix + FLANGE_BODY, "body"),
            gripper_body=object_id(model, body, prefix + GRIPPER_BODY, "body"),
            limited=_frozen(model.jnt_limited[joint_ids].astype(bool)),
            ranges=_frozen(model.jnt_range[joint_ids]),
            home_qpos=_frozen(model.key_qpos[key, qpos]),
            home_ctrl=_frozen(model.key_ctrl[key, actuators]),
            home_gripper_ctrl=float(model.key_ctrl[key, gripper]),
        )

    def name(self, local_name: str) -> str:
        """The model-wide name of an arm element, e.g. ``"tcp"`` → ``"arm/tcp"``."""
        return self.prefix + local_name
