"""The Jaco2 arm with its gripper: names, kinematics, inverse kinematics and control."""

from tooltransfer_env.robot.controller import FollowTrace, TaskSpaceController, TimedPath, follow
from tooltransfer_env.robot.ik import IKResult, InverseKinematics
from tooltransfer_env.robot.kinematics import ForwardKinematics, frame_pose, pose_by_id
from tooltransfer_env.robot.names import ArmIndex
from tooltransfer_env.robot.trajectory import PosePath, min_jerk
from tooltransfer_env.robot.workspace import TABLETOP_BOUNDS, tabletop_targets

__all__ = [
    "TABLETOP_BOUNDS",
    "ArmIndex",
    "FollowTrace",
    "ForwardKinematics",
    "IKResult",
    "InverseKinematics",
    "PosePath",
    "TaskSpaceController",
    "TimedPath",
    "follow",
    "frame_pose",
    "min_jerk",
    "pose_by_id",
    "tabletop_targets",
]
