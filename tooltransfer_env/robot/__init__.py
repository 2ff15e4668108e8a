"""The Jaco2 arm with its gripper: names, kinematics, inverse kinematics and control."""
