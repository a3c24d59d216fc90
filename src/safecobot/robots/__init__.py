"""Robot models: immutable data for serial chains of revolute joints.

>>> import safecobot as sc
>>> m = sc.robots.iiwa14()
>>> m.n
7
"""

from .chains import planar, random_chain
from .iiwa import FLANGE_HEIGHTS, HOME, iiwa7, iiwa14, iiwa_capsules
from .inertia import check_inertia, principal_moments, random_inertia, repair_triangle
from .model import MAX_JOINTS, Capsule, RobotModel, link_segment_capsules
from .protocol import Robot
from .reference_robots import christoffel_5dof

__all__ = [
    "RobotModel",
    "Robot",
    "Capsule",
    "iiwa7",
    "iiwa14",
    "planar",
    "random_chain",
    "christoffel_5dof",
    "HOME",
    "FLANGE_HEIGHTS",
    "MAX_JOINTS",
    "iiwa_capsules",
    "link_segment_capsules",
    "check_inertia",
    "repair_triangle",
    "principal_moments",
    "random_inertia",
]
