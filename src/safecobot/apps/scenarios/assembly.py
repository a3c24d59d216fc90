"""``safecobot run assembly``: thesis test 3 (Figs. 3.21, 3.22, Alg. 3.4) on the twin; ``make demo``'s main job.

A car door card lies on the robot table. The robot's task has three segments: from its start to
the door card with the avoidance active, the clip-insertion path along the card at reduced speed
with the avoidance off, and back with the avoidance active. Meanwhile the coworker walks up,
places a sticker on the card corner next to the robot, and leaves. While the coworker is in the
safety zone on an avoidance segment the goal point stops and the robot gives way; on the
insertion segment the robot keeps working.
"""

from __future__ import annotations

import math
from pathlib import Path

from rich.console import Console

from ...control import TaskPath
from ...sim import Box, CellLayout, LowerArm, Reach, Stand, Walk
from ._avoidance_cell import CALIBRATION, AvoidanceTask, run_task

#: What ``safecobot run assembly`` runs, in one line (``safecobot run --help``).
SUMMARY = "thesis test 3: door-card clip insertion while the coworker places a sticker (make demo)"

#: Start/end A, approach B, end of the clip path C, base frame [m].
A, B, C = (0.35, 0.40, 0.45), (0.50, 0.15, 0.18), (0.50, -0.15, 0.18)
DOOR_CARD = Box((0.55, -0.05, 1.01), (0.18, 0.38, 0.01), "door_card")
FAR, NEAR = (2.4, -1.4), (1.05, -0.55)  # world xy: the coworker's start and sticker spot
STICKER = (0.68, -0.32, 1.12)  # world: where the sticker goes (card corner next to the clip path's end)


def task(duration: float | None = None, human_speed: float | None = None) -> AvoidanceTask:
    speed = 0.8 if human_speed is None else float(human_speed)
    # the coworker sets off so as to arrive about when the robot leaves the clip path (segment 3)
    leave = max(CALIBRATION + 0.2, 11.5 - math.dist(FAR, NEAR) / speed)
    script = (
        Stand(leave),
        Walk((NEAR,), speed=speed),
        Reach("right", STICKER, 1.0),
        Stand(2.0),
        LowerArm("right", 0.8),
        Walk((FAR,), speed=speed),
        Stand(60.0),
    )
    path = TaskPath.from_points((A, B, C, A), speeds=(0.12, 0.04, 0.12), avoidance=(True, False, True))
    return AvoidanceTask(
        name="assembly",
        title="Test 3: the door-card assembly cell",
        summary="Clip insertion on a car door card (avoidance off on the insertion segment, on elsewhere) while the "
        f"coworker walks up at {speed:g} m/s, places a sticker on the card corner and leaves (Alg. 3.4).",
        path=path,
        hold_point=None,
        coworker_script=script,
        coworker_start=(*FAR, math.pi * 0.8),
        duration=32.0 if duration is None else duration,
        layout=CellLayout(obstacles=(DOOR_CARD,)),
    )


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_task(task(duration, human_speed), out, seed, console)
