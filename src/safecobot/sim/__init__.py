"""MuJoCo digital twin of the collaborative cell (work in progress: the MJCF builder so far).

The MJCF is built from the same :class:`~safecobot.robots.RobotModel` that kinematics and
dynamics use, so the twin's mass matrix and bias forces equal ``safecobot.dynamics``.
"""

from .mjcf import Box, CellLayout, MjcfPart, ToolLoad, cell_mjcf, load_cell

__all__ = ["cell_mjcf", "load_cell", "CellLayout", "ToolLoad", "Box", "MjcfPart"]
