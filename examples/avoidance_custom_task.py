"""Your own collaborative task on the twin: a path, a coworker, and the avoidance closed through perception.

The robot carries its TCP over the table along two segments (avoidance on) while a coworker walks up
and reaches across its way. The controller (thesis sec. 3.3.5) sees the coworker only through the
simulated laser scanner and IMUs; the printed metrics use the twin's ground truth. About 5 s.
"""

import math
import tempfile
from pathlib import Path

from rich.console import Console

from safecobot.apps.scenarios._avoidance_cell import CALIBRATION, AvoidanceTask, run_task
from safecobot.control import TaskPath
from safecobot.sim import LowerArm, Reach, Stand, Walk


def main() -> None:
    path = TaskPath.from_points(
        [(0.45, 0.45, 0.35), (0.60, 0.0, 0.35), (0.45, -0.45, 0.35)],  # base frame [m]
        speeds=[0.15, 0.15],
        avoidance=[True, True],
    )
    coworker = (
        Stand(CALIBRATION + 0.2),
        Walk(((1.0, 0.1),), speed=0.9),
        Stand(0.3, yaw=math.pi),  # world [m]
        Reach("left", (0.55, 0.05, 1.38), 0.8),
        Stand(2.0),
        LowerArm("left", 0.6),
        Stand(10.0),
    )
    task = AvoidanceTask(
        name="custom",
        title="A custom task",
        summary="Two segments past a reaching coworker.",
        path=path,
        hold_point=None,
        coworker_script=coworker,
        coworker_start=(1.6, 0.6, math.pi),
        duration=11.0,
    )
    with tempfile.TemporaryDirectory() as tmp:
        m = run_task(task, Path(tmp), seed=0, console=Console(quiet=True))
    print(
        f"closest approach {100 * m['min_true_distance_m']:.1f} cm"
        f" (perceived {100 * m['min_perceived_distance_m']:.1f} cm),"
        f" contact {m['contact']}, task completed {m['task_completed']}, largest detour "
        f"{100 * m['path_deviation_max_m']:.1f} cm, control step p50 {m['control_step_us_p50']:.1f} µs"
    )


if __name__ == "__main__":
    main()
