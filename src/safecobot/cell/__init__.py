"""The cell runtime: the closed loop of the thesis system on the twin or on real devices.

Sources (laser scanner, IMUs) -> perception -> task state machine (Alg. 3.4) -> joint-velocity
controller -> :class:`~safecobot.robots.Robot`, once per cycle, with a per-cycle record. A cell
is described by a :class:`CellSpec` (from a TOML cell file); this package is the only place that
knows whether a cell is the twin or real devices.
"""

from .controller import ControlInfo, JointVelocityController
from .sources import ImuSample, ImuSource, ScanSample, ScanSource, age, is_stale
from .spec import (
    CellSpec,
    ControllerSpec,
    CoworkerSpec,
    ImuSpec,
    LogSpec,
    RobotSpec,
    ScannerSpec,
    ShieldSpec,
    TaskSpec,
    TwinSpec,
)

__all__ = [
    "CellSpec",
    "ControlInfo",
    "ControllerSpec",
    "CoworkerSpec",
    "ImuSample",
    "ImuSource",
    "ImuSpec",
    "JointVelocityController",
    "LogSpec",
    "RobotSpec",
    "ScanSample",
    "ScanSource",
    "ScannerSpec",
    "ShieldSpec",
    "TaskSpec",
    "TwinSpec",
    "age",
    "is_stale",
]
