"""``safecobot run newton-iiwa``: the Newton-method avoidance (thesis sec. 3.4) on the iiwa in the twin.

The TCP follows a straight line across the table and back at 0.15 m/s; a fixed post stands beside
the line, where the forearm would hit it, and the coworker holds the left forearm across the far
half of the line for 4 s, then lowers it. Every 1 ms the damped Newton step (3.37) on the total
potential -- attraction of the TCP to the moving goal (3.40), repulsion (3.41) of every robot
capsule from the post, the table and the coworker's capsules as perceived by the laser scanner and
the IMUs, joint limits -- gives the joint velocity command, through the joint and TCP speed limits.
The loop, the perception and the metrics are the cell runtime's (:mod:`safecobot.cell`); the
controller is :class:`~safecobot.control.newton.NewtonAvoidanceController`, named in the cell spec.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rich.console import Console

from ...control import TaskPath
from ...sim import LowerArm, Reach, Stand
from ._avoidance_cell import CALIBRATION, AvoidanceTask, run_task

#: What ``safecobot run newton-iiwa`` runs, in one line (``safecobot run --help``).
SUMMARY = "Newton-method avoidance on the iiwa: a post beside the path and a forearm across it"

A, B = (0.55, -0.45, 0.35), (0.55, 0.45, 0.35)  # line ends, base frame [m]
SPEED = 0.15  # m/s along the line
#: The post: a vertical capsule 15 cm beside the line (base frame): the straight path's forearm would hit it.
POST = np.array([[0.70, -0.15, 0.0, 0.70, -0.15, 0.45, 0.04]])
FOREARM_TARGET = (0.50, 0.22, 1.42)  # world: where the coworker's left hand goes
HOLD = 4.0  # s the forearm stays across the line


def task(duration: float | None = None, human_speed: float | None = None) -> AvoidanceTask:
    reach = 1.0 if human_speed is None else max(0.3, 0.6 / float(human_speed))
    script = (
        Stand(CALIBRATION + 0.2),
        Reach("left", FOREARM_TARGET, reach),
        Stand(HOLD),
        LowerArm("left", reach),
        Stand(60.0),
    )
    return AvoidanceTask(
        name="newton-iiwa",
        title="Newton-method avoidance on the iiwa: a post beside the path and a forearm across it",
        summary=f"TCP along base y and back at {SPEED} m/s; a fixed post (radius 4 cm) stands beside the line, "
        f"where the forearm would hit it, and the coworker holds the left forearm across its far half for "
        f"{HOLD:g} s, then lowers it. Controller: damped Newton step (3.37) on the potential field (3.36, 3.40, "
        "3.41) with the Hessian (3.38), the coworker seen through the laser scanner and five IMUs only.",
        path=TaskPath.from_points((A, B, A), speed=SPEED, avoidance=[True, True]),
        hold_point=None,
        coworker_script=script,
        coworker_start=(1.05, 0.22, math.pi),
        duration=24.0 if duration is None else duration,
        goal_pauses=False,
        static_obstacles=POST,
        controller="newton",
    )


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_task(task(duration, human_speed), out, seed, console)
