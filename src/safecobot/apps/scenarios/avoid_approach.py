"""``safecobot run avoid-approach``: thesis test 2 (Fig. 3.20) on the twin.

The robot holds its home pose; the coworker walks up to the robot from the side, stays a moment
next to it and walks away. The robot gives way as the coworker comes close and returns to its
home position once the coworker has left.

The cell is the packaged cell file ``avoid-approach.toml`` (:mod:`safecobot.cell.files`,
docs/cell.md); this module applies the run's options to it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from rich.console import Console

from ...cell import CellSpec
from ...cell.files import packaged
from ...sim import Stand, Walk
from ._avoidance_cell import run_cell

#: What ``safecobot run avoid-approach`` runs, in one line (``safecobot run --help``).
SUMMARY = "thesis test 2: a person walks up to the robot at its home pose; the robot gives way"

#: Time left after the coworker is back at the start for the robot to return home [s].
RETURN_HOME = 3.0


def task(duration: float | None = None, human_speed: float | None = None, seed: int = 0) -> CellSpec:
    """The packaged cell with the run's options: ``duration`` [s] (default: until the robot is home again), the
    coworker's walking speed ``human_speed`` [m/s]. ``seed`` is every scenario's signature; this cell's script does
    not depend on it."""
    spec = packaged("avoid-approach")
    if human_speed is not None:
        spec = _walking_at(spec, float(human_speed), keep_duration=duration is not None)
    return spec if duration is None else replace(spec, duration=float(duration))


def _walking_at(spec: CellSpec, speed: float, keep_duration: bool) -> CellSpec:
    cw = spec.twin.coworker
    wait, walk_in, stay = cw.script[:3]  # stand (calibration), walk up, stay beside the robot, walk back, ...
    assert isinstance(wait, Stand) and isinstance(walk_in, Walk) and isinstance(stay, Stand)
    script = tuple(replace(s, speed=speed) if isinstance(s, Walk) else s for s in cw.script)
    walk = 2 * math.dist(cw.start[:2], walk_in.waypoints[-1]) / speed
    summary = spec.summary.replace(f"walks at {walk_in.speed:g} m/s", f"walks at {speed:g} m/s")
    out = replace(spec, summary=summary, twin=replace(spec.twin, coworker=replace(cw, script=script)))
    return out if keep_duration else replace(out, duration=wait.duration + walk + stay.duration + RETURN_HOME)


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_cell(task(duration, human_speed, seed), out, seed, console)
