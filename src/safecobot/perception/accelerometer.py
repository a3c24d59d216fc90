"""Gravity compensation of an accelerometer on the end-effector (thesis Appendix C, eqs. 6.8-6.16).

An accelerometer measures specific force ``f = R_s_b (a - g)`` (``g = (0, 0, -|g|)`` in the base
frame of an upright robot): at rest and z up it reads ``(0, 0, +|g|)``. What the thesis wants
is the vibration, the true acceleration in the sensor frame ``Gamma^s = R_s_b a``. Two steps:

1. **Calibration** of the sensor's mounting ``R_ef^s`` (EEF axes seen in the sensor frame,
   eq. 6.9): hold the EEF still with its x axis up and read ``f_x``; then with its y axis up and
   read ``f_y``. Gravity points down, against the raised axis, so in the sensor frame that axis
   is along the reading: ``X = f_x / |f_x|`` (eq. 6.11), ``Y0 = f_y / |f_y|`` (6.13),
   Gram-Schmidt ``Y = (Y0 - (Y0.X) X) / |...|`` (6.14), ``Z = X x Y`` (6.15).
2. **Compensation** (eq. 6.16): ``Gamma^s = f^s + R_ef^s R_b^ef (0, 0, -|g|)``, with ``R_b^ef``
   the base-to-EEF rotation from the robot's kinematics (the transpose of the EEF orientation).

Sign convention: the thesis writes its "measured gravity" ``g^s`` and eq. 6.16 for a sensor that
reports ``-f`` (gravity pointing down in the reading); this module takes the standard MEMS
reading ``f`` and flips the signs accordingly, so a sensor at rest gives ``Gamma = 0`` in both.
"""

from __future__ import annotations

import numpy as np

from .._checks import finite_array
from ..errors import InputShapeError, NonFiniteError, SingularityError

#: Standard gravity [m/s^2].
STANDARD_GRAVITY = 9.80665


def _direction(f, name: str) -> np.ndarray:
    v = finite_array(f, (3,), name)
    n = float(np.linalg.norm(v))
    if n < 0.5:  # far below 1 g: the robot was not at rest, or the sensor is not an accelerometer reading
        raise SingularityError(f"{name} has magnitude {n:.3g} m/s^2; a reading at rest must be about 9.8 m/s^2")
    return v / n


def calibrate_mounting(f_x_up, f_y_up) -> np.ndarray:
    """``R_ef^s`` (3, 3) from two readings at rest [m/s^2] (eqs. 6.8-6.15).

    Parameters
    ----------
    f_x_up, f_y_up : array_like, shape (3,)
        Accelerometer readings (specific force, sensor frame) with the EEF's x axis, then its y
        axis, pointing straight up. Average a few hundred samples each.

    Returns
    -------
    ndarray, shape (3, 3)
        Columns: the EEF's x, y and z axes in the sensor frame (``v^s = R_ef^s v^ef``).

    Raises
    ------
    SingularityError
        A reading far from 1 g, or the two readings (nearly) parallel (the second pose did not
        turn the EEF).
    """
    X = _direction(f_x_up, "f_x_up")  # eq. 6.11
    Y0 = _direction(f_y_up, "f_y_up")  # eq. 6.13
    Y = Y0 - (Y0 @ X) * X  # eq. 6.14
    n = float(np.linalg.norm(Y))
    if n < 0.2:
        raise SingularityError(
            f"the two calibration readings are {np.degrees(np.arccos(abs(Y0 @ X))):.1f} deg apart; "
            "the EEF's x and y axes must each point up in turn (90 deg)"
        )
    Y /= n
    return np.column_stack([X, Y, np.cross(X, Y)])  # eq. 6.15


def compensate_gravity(f_s, R_s_ef, R_b_ef, gravity: float = STANDARD_GRAVITY) -> np.ndarray:
    """Vibration ``Gamma^s`` [m/s^2] in the sensor frame from readings ``f_s`` (eq. 6.16).

    Parameters
    ----------
    f_s : array_like, shape (3,) or (m, 3)
        Accelerometer readings (specific force) [m/s^2].
    R_s_ef : array_like, shape (3, 3)
        The mounting from :func:`calibrate_mounting` (EEF axes in the sensor frame).
    R_b_ef : array_like, shape (3, 3) or (m, 3, 3)
        EEF orientation in the robot base frame (from ``kinematics.tcp_pose``), one per reading
        or shared.
    gravity : float
        |g| [m/s^2] (the magnitude read at rest is a good local value).
    """
    f = np.asarray(f_s, dtype=float)
    if f.shape[-1:] != (3,) or f.ndim > 2:
        raise InputShapeError(f"f_s must have shape (3,) or (m, 3), got {f.shape}")
    R_s = finite_array(R_s_ef, (3, 3), "R_s_ef")
    R_b = np.asarray(R_b_ef, dtype=float)
    if R_b.shape[-2:] != (3, 3) or R_b.ndim > 3 or (R_b.ndim == 3 and (f.ndim != 2 or R_b.shape[0] != f.shape[0])):
        raise InputShapeError(
            f"R_b_ef must have shape (3, 3) or ({f.shape[0] if f.ndim == 2 else 'm'}, 3, 3), got {R_b.shape}"
        )
    if not (np.isfinite(f).all() and np.isfinite(R_b).all() and np.isfinite(gravity)):
        raise NonFiniteError("f_s, R_b_ef and gravity must be finite")
    g_b = np.array([0.0, 0.0, -float(gravity)])
    g_ef = np.einsum("...ji,j->...i", R_b, g_b)  # R_ef^b g = R_b_ef^T g
    return f + np.einsum("ij,...j->...i", R_s, g_ef)


__all__ = ["calibrate_mounting", "compensate_gravity", "STANDARD_GRAVITY"]
