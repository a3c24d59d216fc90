"""``safecobot run newton-iiwa``: the Newton-method avoidance (thesis sec. 3.4) on the iiwa in the twin.

The TCP follows a straight line across the table and back at 0.15 m/s; a fixed post stands beside
the line, where the forearm would hit it, and the coworker holds the left forearm across the far
half of the line for 4 s, then lowers it. Every 1 ms the damped Newton step (3.37) on the total
potential -- attraction of the TCP to the moving goal (3.40), repulsion (3.41) of every robot
capsule from the post, the table and the coworker's capsules as perceived by the laser scanner and
the IMUs, joint limits -- gives the joint velocity command, through the joint and TCP speed limits.
The loop, the perception and the metrics are the cell runtime's (:mod:`safecobot.cell`); the
controller is :class:`~safecobot.control.newton.NewtonAvoidanceController`, named in the cell spec.

The cell is the packaged cell file ``newton-iiwa.toml`` (:mod:`safecobot.cell.files`,
docs/cell.md); this module applies the run's options to it.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from rich.console import Console

from ...cell import CellSpec
from ...cell.files import packaged
from ...sim import LowerArm, Reach
from ._avoidance_cell import run_cell

#: What ``safecobot run newton-iiwa`` runs, in one line (``safecobot run --help``).
SUMMARY = "Newton-method avoidance on the iiwa: a post beside the path and a forearm across it"


def task(duration: float | None = None, human_speed: float | None = None, seed: int = 0) -> CellSpec:
    """The packaged cell with the run's options: ``duration`` [s]; ``human_speed`` [m/s] sets how fast the coworker
    raises and lowers the forearm (0.6 m at that speed, at least 0.3 s). ``seed`` is every scenario's signature;
    this cell's script does not depend on it."""
    spec = packaged("newton-iiwa")
    if human_speed is not None:
        move = max(0.3, 0.6 / float(human_speed))  # arm motion time [s]
        cw = spec.twin.coworker
        script = tuple(replace(s, duration=move) if isinstance(s, (Reach, LowerArm)) else s for s in cw.script)
        spec = replace(spec, twin=replace(spec.twin, coworker=replace(cw, script=script)))
    return spec if duration is None else replace(spec, duration=float(duration))


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_cell(task(duration, human_speed, seed), out, seed, console)
