"""MuJoCo digital twin of the collaborative cell (work in progress, issue 4).

The MJCF is built from the same :class:`~safecobot.robots.RobotModel` that kinematics and
dynamics use, so the twin's mass matrix and bias forces equal ``safecobot.dynamics``.
"""

from .mjcf import Box, CellLayout, MjcfPart, ToolLoad, cell_mjcf, load_cell
from .recorder import Recorder, Recording, Series, load_recording
from .twin import PacingReport, RealTimePacer, TwinRobot

__all__ = [
    "cell_mjcf",
    "load_cell",
    "CellLayout",
    "ToolLoad",
    "Box",
    "MjcfPart",
    "TwinRobot",
    "RealTimePacer",
    "PacingReport",
    "Recorder",
    "Recording",
    "Series",
    "load_recording",
]
