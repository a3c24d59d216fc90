"""Minimum-time motion along paths with the payload changing on the fly (thesis sec. 5.2.5).

Pure computation above :mod:`safecobot.dynamics` and :mod:`safecobot.kinematics`:

- :func:`path_dynamics`: m(s), c(s), d(s) of ``tau = m sdd + c sd^2 + d`` (eqs. 5.37, 5.50-5.52)
  from the mass matrix and the recursive Christoffel symbols, for any model and payload;
- :class:`JointPath`, :func:`line_path`, :func:`arc_path`: geometric paths q(s) (joint space, or
  Cartesian through inverse kinematics);
- :func:`time_optimal`: TOPP-RA reachability analysis under joint velocity, acceleration and
  torque limits, returning a :class:`TimedPath` (duration, active limits, sampling).

Units: SI (rad, rad/s, rad/s^2, N m); s is the path parameter of the path object.
"""

from .path import JointPath, arc_path, line_path
from .path_dynamics import PathDynamics, path_dynamics
from .topp import ACTIVE_KINDS, Limits, PathGrid, TimedPath, sample_path, time_optimal

__all__ = [
    "path_dynamics",
    "PathDynamics",
    "JointPath",
    "line_path",
    "arc_path",
    "Limits",
    "PathGrid",
    "TimedPath",
    "sample_path",
    "time_optimal",
    "ACTIVE_KINDS",
]
