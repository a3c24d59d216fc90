"""``safecobot run assembly``: thesis test 3 (Figs. 3.21, 3.22, Alg. 3.4) on the twin; ``make demo``'s main job.

A car door card lies on the robot table. The robot's task has three segments: from its start to
the door card with the avoidance active, the clip-insertion path along the card at reduced speed
with the avoidance off, and back with the avoidance active. Meanwhile the coworker walks up,
places a sticker on the card corner next to the robot, and leaves. While the coworker is in the
safety zone on an avoidance segment the goal point stops and the robot gives way; on the
insertion segment the robot keeps working.

The cell is the packaged cell file ``assembly.toml`` (:mod:`safecobot.cell.files`, docs/cell.md);
this module applies the run's options to it.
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

#: What ``safecobot run assembly`` runs, in one line (``safecobot run --help``).
SUMMARY = "thesis test 3: door-card clip insertion while the coworker places a sticker (make demo)"

#: When the coworker arrives at the table [s]: about when the robot leaves the clip path (segment 3).
ARRIVAL = 11.5


def task(duration: float | None = None, human_speed: float | None = None, seed: int = 0) -> CellSpec:
    """The packaged cell with the run's options: ``duration`` [s], and the coworker's walking speed ``human_speed``
    [m/s], with which he or she sets off so as to arrive at :data:`ARRIVAL` still. ``seed`` is every scenario's
    signature; this cell's script does not depend on it."""
    spec = packaged("assembly")
    if human_speed is not None:
        spec = _walking_at(spec, float(human_speed))
    return spec if duration is None else replace(spec, duration=float(duration))


def _walking_at(spec: CellSpec, speed: float) -> CellSpec:
    cw = spec.twin.coworker
    walks = [s for s in cw.script if isinstance(s, Walk)]
    far, near = cw.start[:2], walks[0].waypoints[-1]  # the coworker's start and the sticker spot
    leave = max(spec.task.calibration + 0.2, ARRIVAL - math.dist(far, near) / speed)
    script = tuple(replace(s, speed=speed) if isinstance(s, Walk) else s for s in cw.script)
    assert isinstance(script[0], Stand)  # the wait before setting off
    script = (replace(script[0], duration=leave), *script[1:])
    summary = spec.summary.replace(f"walks up at {walks[0].speed:g} m/s", f"walks up at {speed:g} m/s")
    twin = replace(spec.twin, coworker=replace(cw, script=script))
    return replace(spec, summary=summary, twin=twin)


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_cell(task(duration, human_speed, seed), out, seed, console)
