"""MuJoCo digital twin of the collaborative cell: robot, coworker, sensors, recording, rendering.

The MJCF is built from the same :class:`~safecobot.robots.RobotModel` that kinematics and
dynamics use, so the twin's mass matrix and bias forces equal ``safecobot.dynamics``.
"""

from .._gl import prefer_headless_gl

prefer_headless_gl()  # offscreen rendering without a screen; must precede the first `import mujoco`

from .coworker import (  # noqa: E402
    BODY_NAMES,
    IMU_SITES,
    Coworker,
    HoldForearmOut,
    LowerArm,
    Reach,
    Stand,
    Walk,
    reach_arm_angles,
)
from .imus import (  # noqa: E402
    CHEST_MOUNTING_WXYZ,
    LIMB_MOUNTING_WXYZ,
    THESIS_IMUS,
    AccelReading,
    EefAccelerometer,
    ImuConfig,
    ImuReading,
    ImuSet,
    ImuSpec,
)
from .mjcf import (  # noqa: E402
    PRECISION_SERVO,
    Box,
    CellLayout,
    MjcfPart,
    ToolLoad,
    capsule_fixtures_part,
    cell_mjcf,
    load_cell,
)
from .operator import SimulatedOperator, Stroke  # noqa: E402
from .recorder import Recorder, Recording, Series, load_recording  # noqa: E402
from .render import CellRenderer, save_png  # noqa: E402
from .scanner import LaserScan, LaserScanner, ScannerConfig, scanner_mjcf_part  # noqa: E402
from .twin import PacingReport, RealTimePacer, TwinRobot  # noqa: E402

__all__ = [
    "SimulatedOperator",
    "Stroke",
    "cell_mjcf",
    "load_cell",
    "CellLayout",
    "ToolLoad",
    "Box",
    "MjcfPart",
    "capsule_fixtures_part",
    "PRECISION_SERVO",
    "TwinRobot",
    "RealTimePacer",
    "PacingReport",
    "Recorder",
    "Recording",
    "Series",
    "load_recording",
    "CellRenderer",
    "save_png",
    "Coworker",
    "Walk",
    "Stand",
    "Reach",
    "HoldForearmOut",
    "LowerArm",
    "reach_arm_angles",
    "BODY_NAMES",
    "IMU_SITES",
    "LaserScanner",
    "LaserScan",
    "ScannerConfig",
    "scanner_mjcf_part",
    "ImuSet",
    "ImuConfig",
    "ImuSpec",
    "ImuReading",
    "THESIS_IMUS",
    "CHEST_MOUNTING_WXYZ",
    "LIMB_MOUNTING_WXYZ",
    "EefAccelerometer",
    "AccelReading",
]
