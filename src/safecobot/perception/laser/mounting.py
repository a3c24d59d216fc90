"""Where the scanner sits: its pose in the robot base frame (thesis eq. 3.20 with a heading).

The thesis mounts the scanner parallel to the robot base, so eq. 3.20 is a translation,
``x_b = x_s + (c1, c2)``. Here the scanner may also be turned by ``yaw`` about the vertical:
``x_b = R(yaw) x_s + (x, y)``. Both frames are right-handed with z up; the scanner frame has x
along the middle beam and angles counter-clockwise seen from above (the ROS convention of the
TiM drivers; the twin's :class:`~safecobot.sim.ScannerConfig`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._checks import as_float_array
from ...errors import InputShapeError, NonFiniteError


@dataclass(frozen=True)
class ScannerMount:
    """Scanner pose in the robot base frame: origin ``(x, y)`` [m] and heading ``yaw`` [rad]."""

    x: float
    y: float
    yaw: float

    @classmethod
    def from_pose(cls, pose) -> ScannerMount:
        """From ``(x, y, yaw)``; raises InputShapeError / NonFiniteError for anything else."""
        if isinstance(pose, ScannerMount):
            return pose
        p = as_float_array(pose, "scanner_in_base")
        if p.shape != (3,):
            raise InputShapeError(f"scanner_in_base must be (x [m], y [m], yaw [rad]), got shape {p.shape}")
        if not np.isfinite(p).all():
            raise NonFiniteError(f"scanner_in_base must be finite, got {p.tolist()}")
        return cls(float(p[0]), float(p[1]), float(p[2]))

    @property
    def rotation(self) -> np.ndarray:
        """R(yaw) (2, 2): base from scanner."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    def to_base(self, xy_scanner) -> np.ndarray:
        """Points (..., 2) in the scanner frame -> the base frame [m] (eq. 3.20 with a heading)."""
        p = np.asarray(xy_scanner, dtype=float)
        return p @ self.rotation.T + (self.x, self.y)

    def to_scanner(self, xy_base) -> np.ndarray:
        """Points (..., 2) in the base frame -> the scanner frame [m]."""
        p = np.asarray(xy_base, dtype=float) - (self.x, self.y)
        return p @ self.rotation
