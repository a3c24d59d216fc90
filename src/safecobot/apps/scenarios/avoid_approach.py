"""``safecobot run avoid-approach``: thesis test 2 (Fig. 3.20) on the twin.

The robot holds its home pose; the coworker walks up to the robot from the side, stays a moment
next to it and walks away. The robot gives way as the coworker comes close and returns to its
home position once the coworker has left.
"""

from __future__ import annotations

import math
from pathlib import Path

from rich.console import Console

from ... import kinematics, robots
from ...sim import Stand, Walk
from ._avoidance_cell import CALIBRATION, AvoidanceTask, run_task

#: What ``safecobot run avoid-approach`` runs, in one line (``safecobot run --help``).
SUMMARY = "thesis test 2: a person walks up to the robot at its home pose; the robot gives way"

FAR, NEAR = (2.6, -1.5), (0.8, -0.3)  # world xy [m]: where the coworker starts and where he/she stops


def task(duration: float | None = None, human_speed: float | None = None) -> AvoidanceTask:
    speed = 0.8 if human_speed is None else float(human_speed)
    script = (Stand(CALIBRATION + 0.2), Walk((NEAR,), speed=speed), Stand(2.5), Walk((FAR,), speed=speed), Stand(30.0))
    model = robots.iiwa14("media_flange_electric")
    home = kinematics.tcp_pose(model, robots.HOME)[:3, 3]
    walk = 2 * math.dist(FAR, NEAR) / speed
    return AvoidanceTask(
        name="avoid-approach",
        title="Test 2: a person walks up to the robot at its home pose",
        summary=f"The coworker walks at {speed:g} m/s up to the robot holding its home pose, stays 2.5 s and "
        "leaves; the robot gives way and returns home. Perception: laser scanner and five IMUs.",
        path=None,
        hold_point=home,
        coworker_script=script,
        coworker_start=(*FAR, math.pi * 0.8),
        duration=(CALIBRATION + 0.2 + walk + 2.5 + 3.0) if duration is None else duration,
    )


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_task(task(duration, human_speed), out, seed, console)
