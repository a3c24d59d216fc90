"""Perception: the coworker's body model, laser-scan and IMU processing, and their fusion.

Pure computation (numpy/Numba, no MuJoCo, no sockets), shared by the MuJoCo twin and the real cell.

- :mod:`.anthropometry`: ANSUR II body dimensions, P5/P50/P95, men and women (Gordon et al. 2014).
- :mod:`.human_capsules`: torso, arm and leg capsules from torso position, heading and arm
  directions or angles (thesis sec. 3.2, eqs. 3.17-3.22).
- :mod:`.laser`: scan filtering, background, legs, people and tracks (eqs. 3.11-3.14, 3.20).
- :mod:`.imu_calibration`, :mod:`.imu_limbs`: IMUs into the robot base (eqs. 3.15, 3.16) and the
  upper-body capsules from them (eqs. 3.17-3.22).
- :mod:`.fusion`: capsules, velocities and staleness of the coworker for the controller.
- :mod:`.accelerometer`: mounting calibration and gravity compensation (Appendix C).

Not a certified safety function: see docs/coworker.md.
"""

from .anthropometry import PERCENTILES, PROVENANCE, SEXES, BodyDimensions, body_dimensions
from .human_capsules import (
    ARM_ANGLE_RANGES,
    CAPSULE_NAMES,
    MAX_LEG_SWING,
    N_CAPSULES,
    HumanCapsules,
    arm_directions,
    arm_directions_from_imus,
    capsule_radii,
    check_arm_angles,
    human_capsules,
    human_capsules_from_angles,
    pack_geometry,
)

__all__ = [
    "BodyDimensions",
    "body_dimensions",
    "PROVENANCE",
    "SEXES",
    "PERCENTILES",
    "HumanCapsules",
    "human_capsules",
    "human_capsules_from_angles",
    "arm_directions",
    "arm_directions_from_imus",
    "check_arm_angles",
    "capsule_radii",
    "pack_geometry",
    "CAPSULE_NAMES",
    "N_CAPSULES",
    "ARM_ANGLE_RANGES",
    "MAX_LEG_SWING",
]
