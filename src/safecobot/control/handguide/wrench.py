"""Hand-guiding force and moment from a force/torque sensor, with tool-weight compensation (eqs. 4.1-4.10).

Frames (thesis sec. 4.1.3): ``b`` robot base (z up), ``e`` end-effector = the handle, where the
operator's force acts, ``s`` the sensor's measurement frame. ``R_x_y`` maps y-coordinates into x
(``v^x = R_x_y v^y``); the thesis writes ``R_y^x``.

Reading convention: the thesis' sensor reading ``u^s, tau^s`` is the wrench that the tool (and the
operator's hand through it) exerts **on the sensor**, moments about the sensor origin. The
:class:`~safecobot.robots.Robot` protocol's ``flange_wrench()`` is the opposite, what the
flange exerts on the tool; :func:`sensor_reading_from_flange_wrench` converts (a sign flip).
With that reading the equations are:

* (4.2) ``R_s_b = R_s_e R_b_e^T``;
* (4.1) ``f^e = R_e_s (u^s - R_s_b w)``, ``w = (0, 0, -m g)`` the tool weight in the base frame;
* (4.3) ``f^b = R_b_e f^e``;
* (4.5) ``m^e = R_e_s (tau^s - p_e^s x (R_s_e f^e) - p_c^s x (R_s_b w))``: the moment of the operator
  about the handle, with ``p_e^s`` the handle and ``p_c^s`` the tool's centre of mass in the sensor frame.

Inertial forces of the tool are neglected, as in the thesis (slow, precise motion).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ... import _settings
from ..._checks import finite_array
from ...errors import ConfigurationError

#: Gravity magnitude used for the tool weight [m/s^2] (the models' gravity is (0, 0, -9.81)).
GRAVITY = 9.81


def _rotation(R, name: str) -> np.ndarray:
    R = _settings.array(name, R, (3, 3))
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
        raise ConfigurationError(f"{name} must be a rotation matrix (orthonormal, det +1), got {R.tolist()}")
    return R


@dataclass(frozen=True)
class HandGuidingTool:
    """Where the sensor, the handle and the tool's weight are (fixed data from the tool's calibration).

    Bad values raise :class:`~safecobot.errors.ConfigurationError` (the tool is a setting of the cell).

    Attributes
    ----------
    R_e_s : ndarray, shape (3, 3)
        Sensor measurement axes in the EEF (handle) frame (the thesis' ``R_s^e``).
    p_e_s : ndarray, shape (3,)
        Handle (EEF origin) in the sensor frame [m].
    mass : float
        Mass of everything the sensor carries (tool and handle) [kg], >= 0.
    com_s : ndarray, shape (3,)
        Its centre of mass in the sensor frame [m].
    gravity : float
        |g| [m/s^2].
    """

    R_e_s: np.ndarray = field(default_factory=lambda: np.eye(3))
    p_e_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mass: float = 0.0
    com_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        object.__setattr__(self, "R_e_s", _rotation(self.R_e_s, "HandGuidingTool.R_e_s"))
        object.__setattr__(self, "p_e_s", _settings.array("HandGuidingTool.p_e_s", self.p_e_s, (3,)))
        object.__setattr__(self, "com_s", _settings.array("HandGuidingTool.com_s", self.com_s, (3,)))
        object.__setattr__(self, "mass", _settings.number("HandGuidingTool.mass", self.mass, low=0.0))
        g = _settings.number("HandGuidingTool.gravity", self.gravity, low=0.0, low_open=True)
        object.__setattr__(self, "gravity", g)
        for a in (self.R_e_s, self.p_e_s, self.com_s):
            a.flags.writeable = False

    @property
    def R_s_e(self) -> np.ndarray:
        """EEF axes in the sensor frame (the thesis' ``R_e^s``)."""
        return self.R_e_s.T

    @property
    def weight_b(self) -> np.ndarray:
        """``w = (0, 0, -m g)`` [N], the tool's weight in the base frame of an upright robot."""
        return np.array([0.0, 0.0, -self.mass * self.gravity])

    @classmethod
    def at_flange(cls, model, mass: float = 0.0, com_tcp=(0.0, 0.0, 0.0), gravity: float = GRAVITY) -> HandGuidingTool:
        """The usual mounting: sensor frame = the model's flange frame, handle = the model's TCP.

        Parameters
        ----------
        model : RobotModel
            Its ``tool`` transform (flange -> TCP) places the handle.
        mass : float
            Tool mass beyond the sensor [kg].
        com_tcp : array_like, shape (3,)
            Tool centre of mass in the TCP frame [m] (as :class:`safecobot.sim.ToolLoad` gives it).
        """
        T = np.asarray(model.tool, dtype=float)
        R, p = T[:3, :3], T[:3, 3]
        com = R @ _settings.array("com_tcp", com_tcp, (3,)) + p
        return cls(R_e_s=R.T, p_e_s=p.copy(), mass=mass, com_s=com, gravity=gravity)


def sensor_reading_from_flange_wrench(wrench) -> np.ndarray:
    """The thesis' reading (wrench on the sensor) from ``Robot.flange_wrench()`` (wrench on the tool), (6,)."""
    return -finite_array(wrench, (6,), "wrench")


def hand_wrench(reading, R_b_e, tool: HandGuidingTool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Operator's force and moment at the handle from one sensor reading (eqs. 4.1-4.3, 4.5).

    Parameters
    ----------
    reading : array_like, shape (6,)
        ``(u^s, tau^s)``: force [N] and moment about the sensor origin [N m] that the tool exerts on
        the sensor, sensor frame (see :func:`sensor_reading_from_flange_wrench`).
    R_b_e : array_like, shape (3, 3)
        EEF orientation in the base frame (forward kinematics; the thesis' ``R_e^b``).
    tool : HandGuidingTool

    Returns
    -------
    f_e : ndarray, shape (3,)
        Hand-guiding force in the EEF frame [N] (eq. 4.1).
    f_b : ndarray, shape (3,)
        The same in the base frame (eq. 4.3).
    m_e : ndarray, shape (3,)
        Hand-guiding moment about the handle, EEF frame [N m] (eq. 4.5).
    """
    u = finite_array(reading, (6,), "reading")
    R_b_e = finite_array(R_b_e, (3, 3), "R_b_e")
    return _hand_wrench(u, R_b_e, tool)


def _cross(a, b) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _hand_wrench(u, R_b_e, tool: HandGuidingTool):
    """:func:`hand_wrench` on validated arrays (the controller's hot path)."""
    R_s_e = tool.R_e_s.T
    R_s_b = R_s_e @ R_b_e.T  # eq. 4.2
    w_s = R_s_b @ tool.weight_b
    f_e = tool.R_e_s @ (u[:3] - w_s)  # eq. 4.1
    f_b = R_b_e @ f_e  # eq. 4.3
    m_e = tool.R_e_s @ (u[3:] - _cross(tool.p_e_s, R_s_e @ f_e) - _cross(tool.com_s, w_s))  # eq. 4.5
    return f_e, f_b, m_e


__all__ = ["GRAVITY", "HandGuidingTool", "hand_wrench", "sensor_reading_from_flange_wrench"]
