"""Kinematics: frames, Jacobians (full and partial), pseudo-inverses, null space, inverse kinematics.

All functions take a :class:`~safecobot.robots.RobotModel` first and joint positions in rad;
poses are 4x4 homogeneous transforms in the robot base frame, lengths in m.
"""

from .frames import capsule_endpoints, capsule_table, link_frames, tcp_pose
from .inverse import IKResult, inverse
from .jacobian import jacobian, tcp_pose_and_jacobian
from .nullspace import null_space_projector
from .pseudoinverse import dls, manipulability, pinv, singular_values
from .rotations import (
    matrix_from_quaternion_wxyz,
    pose_error,
    quaternion_wxyz_conjugate,
    quaternion_wxyz_from_matrix,
    quaternion_wxyz_multiply,
    rotate_by_quaternion_wxyz,
    rotation_vector,
)

__all__ = [
    "link_frames",
    "tcp_pose",
    "capsule_endpoints",
    "capsule_table",
    "jacobian",
    "tcp_pose_and_jacobian",
    "pinv",
    "dls",
    "singular_values",
    "manipulability",
    "null_space_projector",
    "inverse",
    "IKResult",
    "pose_error",
    "rotation_vector",
    "quaternion_wxyz_from_matrix",
    "matrix_from_quaternion_wxyz",
    "quaternion_wxyz_multiply",
    "quaternion_wxyz_conjugate",
    "rotate_by_quaternion_wxyz",
]
