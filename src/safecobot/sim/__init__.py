"""MuJoCo digital twin of the collaborative cell (work in progress, issue 4).

The MJCF is built from the same :class:`~safecobot.robots.RobotModel` that kinematics and
dynamics use, so the twin's mass matrix and bias forces equal ``safecobot.dynamics``.
"""

import os

# Offscreen rendering without a screen: MuJoCo's EGL backend (before mujoco is first imported).
os.environ.setdefault("MUJOCO_GL", "egl")

from .mjcf import Box, CellLayout, MjcfPart, ToolLoad, cell_mjcf, load_cell  # noqa: E402
from .recorder import Recorder, Recording, Series, load_recording  # noqa: E402
from .render import CellRenderer, save_png  # noqa: E402
from .twin import PacingReport, RealTimePacer, TwinRobot  # noqa: E402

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
    "CellRenderer",
    "save_png",
]
