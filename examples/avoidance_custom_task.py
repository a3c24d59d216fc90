"""Your own collaborative task on the twin: a path, a coworker, and the avoidance closed through perception.

The robot carries its TCP over the table along two segments (avoidance on) while a coworker walks up
and reaches across its way. The cell runtime (``safecobot.cell``) runs the thesis loop: the controller
(sec. 3.3.5) sees the coworker only through the simulated laser scanner and IMUs; the printed metrics
use the twin's ground truth. About 3 s.
"""

import math

from safecobot.cell import CellSpec, CoworkerSpec, TaskSpec, TwinSpec
from safecobot.cell.build import cell_metrics, open_cell
from safecobot.control import TaskPath
from safecobot.sim import LowerArm, Reach, Stand, Walk


def main() -> None:
    path = TaskPath.from_points(
        [(0.45, 0.45, 0.35), (0.60, 0.0, 0.35), (0.45, -0.45, 0.35)],  # base frame [m]
        speeds=[0.15, 0.15],
        avoidance=[True, True],
    )
    coworker = (
        Stand(1.2),  # at the marked spot: the first second calibrates the IMUs
        Walk(((1.0, 0.1),), speed=0.9),
        Stand(0.3, yaw=math.pi),  # world [m]
        Reach("left", (0.55, 0.05, 1.38), 0.8),
        Stand(2.0),
        LowerArm("left", 0.6),
        Stand(10.0),
    )
    spec = CellSpec(
        name="custom",
        title="A custom task",
        duration=11.0,
        task=TaskSpec(path=path, calibration=1.0),
        twin=TwinSpec(coworker=CoworkerSpec(start=(1.6, 0.6, math.pi), script=coworker)),
    )
    with open_cell(spec, seed=0, snapshots=0) as cell:
        cell.loop.run(spec.duration)
        m = cell_metrics(cell)
    print(
        f"closest approach {100 * m['min_true_distance_m']:.1f} cm"
        f" (perceived {100 * m['min_perceived_distance_m']:.1f} cm),"
        f" contact {m['contact']}, task completed {m['task_completed']}, largest detour "
        f"{100 * m['path_deviation_max_m']:.1f} cm, control step p50 {m['control_step_us_p50']:.1f} µs, "
        f"{m['real_time_factor']:.1f}x real time"
    )


if __name__ == "__main__":
    main()
