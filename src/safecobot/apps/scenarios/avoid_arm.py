"""``safecobot run avoid-arm``: thesis test 1 (Fig. 3.19) on the twin.

The robot drives its TCP along a straight line in the base y direction at 0.26 m/s; the coworker
stands at the table and holds the left forearm across that line. The avoidance (sec. 3.3.5)
bends the path around the forearm and returns to the line; the coworker is seen only through the
laser scanner and the IMUs.
"""

from __future__ import annotations

import math
from pathlib import Path

from rich.console import Console

from ...control import TaskPath
from ...sim import Reach, Stand
from ._avoidance_cell import CALIBRATION, AvoidanceTask, run_task

#: What ``safecobot run avoid-arm`` runs, in one line (``safecobot run --help``).
SUMMARY = "thesis test 1: the TCP's straight line bends around a forearm held across it"

LINE = ((0.55, -0.5, 0.40), (0.55, 0.55, 0.40))  # base frame [m]
SPEED = 0.26  # m/s, as in the thesis' test 1


def task(duration: float | None = None, human_speed: float | None = None) -> AvoidanceTask:
    reach = 1.0 if human_speed is None else max(0.3, 0.6 / float(human_speed))  # arm motion time [s]
    script = (Stand(CALIBRATION + 0.2), Reach("left", (0.5, -0.05, 1.40), reach), Stand(30.0))
    return AvoidanceTask(
        name="avoid-arm",
        title="Test 1: a forearm held across a straight-line path",
        summary=f"TCP along base y at {SPEED} m/s (thesis test 1); the coworker holds the left forearm across the "
        "line. The controller sees the coworker through the laser scanner and five IMUs only.",
        path=TaskPath.from_points(LINE, speed=SPEED, avoidance=[True]),
        hold_point=None,
        coworker_script=script,
        coworker_start=(1.0, 0.0, math.pi),
        duration=14.0 if duration is None else duration,
        goal_pauses=False,
    )


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_task(task(duration, human_speed), out, seed, console)
