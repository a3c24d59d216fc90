"""The three motion groups of precision hand-guiding (sec. 4.1.3-4.1.5, 4.1.8; Fig. 4.1, Tables 4.1-4.2).

1. **linear**: the EEF translates along one axis at a time, the axis whose hand-guiding force
   component is the largest (Table 4.1 in the base frame, eq. 4.4; Table 4.2 in the EEF frame, eq. 4.21);
2. **tilt**: the EEF's z axis is oriented in space by the moment's xy part (eqs. 4.6-4.7);
3. **roll**: the EEF turns about its z axis by the moment's z part (eqs. 4.8-4.9).

Eq. 4.10 picks 2 or 3 by the larger moment. Which group (and which axis) moves may change only
while the EEF is at rest (sec. 4.1.4): :class:`MotionGroupSelector` locks the choice when motion
starts and releases it when the commanded velocity falls back to zero.

Choosing between the force group and the moment groups is not specified in the thesis; here the
group whose input exceeds its sensitivity threshold by the largest ratio wins (a force of 2x its
threshold beats a moment of 1.5x its threshold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Motion group numbers (0: at rest, no group).
REST, LINEAR, TILT, ROLL = 0, 1, 2, 3
_XY = np.diag([1.0, 1.0, 0.0])


def dominant_axis(f) -> int:
    """Index 0/1/2 of the strictly largest |component| of f (Tables 4.1 and 4.2), or -1 on a tie."""
    x, y, z = (abs(float(v)) for v in f)
    if x > y and x > z:
        return 0
    if y > x and y > z:
        return 1
    if z > x and z > y:
        return 2
    return -1


def axis_selection(axis: int) -> np.ndarray:
    """diag(a, b, c) of eq. 4.4 / 4.21 for an axis index (-1: all zero)."""
    S = np.zeros((3, 3))
    if axis >= 0:
        S[axis, axis] = 1.0
    return S


def force_command(f_b, axis: int) -> np.ndarray:
    """``f_cmd = diag(a, b, c) f^b`` (eq. 4.4): the base-frame component along ``axis``."""
    out = np.zeros(3)
    if axis >= 0:
        out[axis] = float(np.asarray(f_b, dtype=float)[axis])
    return out


def force_command_eef(f_e, R_b_e, axis: int) -> np.ndarray:
    """``f_cmd = R_b_e diag(a^e, b^e, c^e) f^e`` (eq. 4.21): along one EEF axis, expressed in the base frame."""
    sel = np.zeros(3)
    if axis >= 0:
        sel[axis] = float(np.asarray(f_e, dtype=float)[axis])
    return np.asarray(R_b_e, dtype=float) @ sel


def moment_commands(m_e, R_b_e) -> tuple[np.ndarray, np.ndarray]:
    """``(m_xy, m_z)`` in the base frame (eqs. 4.6-4.9) from the hand-guiding moment m^e (EEF frame)."""
    m_e = np.asarray(m_e, dtype=float)
    R = np.asarray(R_b_e, dtype=float)
    m_xy_e = _XY @ m_e  # eq. 4.6
    m_z_e = m_e - m_xy_e  # eq. 4.8
    return R @ m_xy_e, R @ m_z_e  # eqs. 4.7, 4.9


def moment_command(m_xy, m_z) -> tuple[np.ndarray, int]:
    """Eq. 4.10: ``m_xy`` if ``|m_xy| > |m_z|``, else ``m_z``; with the group number (TILT or ROLL)."""
    if _norm(m_xy) > _norm(m_z):
        return np.asarray(m_xy, dtype=float), TILT
    return np.asarray(m_z, dtype=float), ROLL


def _norm(v) -> float:
    x, y, z = (float(a) for a in v)
    return math.sqrt(x * x + y * y + z * z)


@dataclass
class MotionGroupSelector:
    """Which motion group (and linear axis) is active; switches only at rest.

    Parameters
    ----------
    f_threshold : float
        Sensitivity threshold of the force |f_r| [N] (eq. 4.15).
    m_xy_threshold, m_z_threshold : float
        Thresholds |tau_r| of the tilt and roll moments [N m] (eq. 4.16).
    """

    f_threshold: float
    m_xy_threshold: float
    m_z_threshold: float
    group: int = REST
    axis: int = -1

    def select(self, f_lin, m_xy, m_z) -> tuple[int, int]:
        """Group and axis for this cycle.

        ``f_lin`` is the force in the frame the linear group is referenced to (base: Table 4.1,
        EEF: Table 4.2); ``m_xy``, ``m_z`` from :func:`moment_commands`. At rest, the input that
        exceeds its threshold by the largest ratio starts its group (and, for the linear group, the
        dominant axis is locked); while moving, the locked group and axis are kept.
        """
        if self.group != REST:
            return self.group, self.axis
        axis = dominant_axis(f_lin)
        r_f = abs(float(f_lin[axis])) / max(self.f_threshold, 1e-300) if axis >= 0 else 0.0
        n_xy, n_z = _norm(m_xy), _norm(m_z)
        g = TILT if n_xy > n_z else ROLL
        r_m = (n_xy / max(self.m_xy_threshold, 1e-300)) if g == TILT else (n_z / max(self.m_z_threshold, 1e-300))
        if r_f > 1.0 and r_f >= r_m:
            self.group, self.axis = LINEAR, axis
        elif r_m > 1.0:
            self.group, self.axis = g, -1
        return self.group, self.axis

    def update(self, moving: bool) -> None:
        """Report whether the EEF was commanded to move this cycle; at rest the lock is released."""
        if not moving:
            self.group, self.axis = REST, -1

    def reset(self) -> None:
        self.group, self.axis = REST, -1


__all__ = [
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
]
