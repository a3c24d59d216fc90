"""Precision hand-guiding at the EEF and null-space navigation of in-contact obstacles (thesis chapter 4).

- :mod:`.wrench`: operator force and moment at the handle from an F/T sensor, tool weight removed
  (eqs. 4.1-4.3, 4.5); :class:`HandGuidingTool` holds the mounting and tool data.
- :mod:`.motion_groups`: the three motion groups, dominant axis (Tables 4.1-4.2, eqs. 4.4,
  4.6-4.10, 4.21), switching only at rest (:class:`MotionGroupSelector`).
- :mod:`.mapping`: Coulomb/viscous mapping to EEF velocity (eqs. 4.13-4.17).
- :mod:`.joint_limits`: the joint-limit scaling factor (eqs. 4.22-4.24).
- :mod:`.precise`: :class:`PreciseHandGuiding`, Alg. 4.1 with the SVD pseudo-inverse (eqs. 4.18-4.20),
  the scaling and re-solve, base- or EEF-referenced motion.
- :mod:`.joint_admittance`: :class:`JointAdmittanceHandGuiding`, the joint-level baseline.
- :mod:`.contact_nullspace`: :class:`ContactHandGuiding`, sec. 4.2 (eqs. 4.25-4.31).

Not a certified safety function: see docs/handguiding.md.
"""

import numpy as np

from ..._checks import finite_array, finite_scalar
from ..._kernel_call import FLOAT, MAT, OUT2, Kernel
from ...errors import InputValueError
from ._kernels import pinv_svd_kernel
from .contact_nullspace import (
    ContactConfig,
    ContactHandGuiding,
    ContactInfo,
    ft_wrench_torques,
    null_space_velocity,
    sensor_weight_torques,
)
from .joint_admittance import AdmittanceInfo, JointAdmittanceConfig, JointAdmittanceHandGuiding
from .joint_limits import joint_limit_factors, joint_limit_scale, scale_joint_velocity
from .mapping import coulomb_viscous, eef_velocity
from .motion_groups import (
    LINEAR,
    REST,
    ROLL,
    TILT,
    MotionGroupSelector,
    axis_selection,
    dominant_axis,
    force_command,
    force_command_eef,
    moment_command,
    moment_commands,
)
from .precise import HandGuidingInfo, PreciseHandGuiding, PreciseHandGuidingConfig
from .wrench import GRAVITY, HandGuidingTool, hand_wrench, sensor_reading_from_flange_wrench

_PINV = Kernel(pinv_svd_kernel, MAT, FLOAT, OUT2)  # J (m, n), rcond, out (n, m)


def pinv_svd(J, rcond: float = 1e-8):
    """The SVD pseudo-inverse of eqs. 4.19-4.20 as compiled inside Alg. 4.1 (n, m) for a (m, n) J.

    ``rcond`` is the relative singular-value cut-off (>= 0): values below ``rcond * sigma_max`` count as zero.
    """
    J = finite_array(J, (None, None), "J")
    rcond = finite_scalar(rcond, "rcond")
    if rcond < 0.0:
        raise InputValueError(f"rcond must be >= 0, got {rcond}")
    out = np.empty((J.shape[1], J.shape[0]))
    _PINV.entry(J, rcond, out)
    return out


__all__ = [
    "HandGuidingTool",
    "hand_wrench",
    "sensor_reading_from_flange_wrench",
    "GRAVITY",
    "REST",
    "LINEAR",
    "TILT",
    "ROLL",
    "dominant_axis",
    "axis_selection",
    "force_command",
    "force_command_eef",
    "moment_commands",
    "moment_command",
    "MotionGroupSelector",
    "coulomb_viscous",
    "eef_velocity",
    "joint_limit_factors",
    "joint_limit_scale",
    "scale_joint_velocity",
    "PreciseHandGuiding",
    "PreciseHandGuidingConfig",
    "HandGuidingInfo",
    "pinv_svd",
    "JointAdmittanceHandGuiding",
    "JointAdmittanceConfig",
    "AdmittanceInfo",
    "ContactHandGuiding",
    "ContactConfig",
    "ContactInfo",
    "sensor_weight_torques",
    "ft_wrench_torques",
    "null_space_velocity",
]
