"""``safecobot run crossing``: the coworker walks through the cell across the robot's path, there and back.

The robot reaches its TCP out over the front edge of the table and back, twice, at 0.2 m/s; the
coworker walks along the table's front edge, 0.40 m outside it, at the ISO 13855 walking speed
(1.6 m/s) through the cell, turns at the far end and walks back, each pass crossing the line the
TCP reaches out along. The coworker is seen only through the laser scanner and the IMUs.

The cell is the packaged cell file ``crossing.toml`` (:mod:`safecobot.cell.files`, docs/cell.md);
this module applies the run's options to it. The script does not depend on the seed (the seed draws
the sensor noise, the coworker's sway and leading leg).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from rich.console import Console

from ...cell import CellSpec
from ...cell.files import packaged
from ...sim import Walk
from ._avoidance_cell import run_cell

#: What ``safecobot run crossing`` runs, in one line (``safecobot run --help``).
SUMMARY = "the coworker walks through the cell at 1.6 m/s across the robot's path, there and back"

#: Time the run goes on after the coworker's walk back ends [s] (the robot finishes its path).
AFTER_WALK = 2.0


def task(duration: float | None = None, human_speed: float | None = None, seed: int = 0) -> CellSpec:
    """The packaged cell with the run's options: ``duration`` [s] (by default the packaged 14 s, longer if a slow walk
    ends later); ``human_speed`` [m/s] the coworker's walking speed (default 1.6). ``seed`` is every scenario's
    signature; this cell's script does not depend on it."""
    spec = packaged("crossing")
    if human_speed is not None:
        speed = float(human_speed)
        cw = spec.twin.coworker
        old = next(s for s in cw.script if isinstance(s, Walk)).speed
        script = tuple(replace(s, speed=speed) if isinstance(s, Walk) else s for s in cw.script)
        summary = spec.summary.replace(f"at {old:g} m/s through", f"at {speed:g} m/s through")
        spec = replace(spec, summary=summary, twin=replace(spec.twin, coworker=replace(cw, script=script)))
        if duration is None:
            spec = replace(spec, duration=max(spec.duration, _walks_end(spec) + AFTER_WALK))
    return spec if duration is None else replace(spec, duration=float(duration))


def _walks_end(spec: CellSpec) -> float:
    """When the coworker's last walk ends [s]."""
    cw = spec.twin.coworker
    t, end, here = 0.0, 0.0, cw.start[:2]
    for s in cw.script:
        if isinstance(s, Walk):
            for p in s.waypoints:
                t += math.dist(here, p) / s.speed
                here = p
            end = t
        else:
            t += s.duration
    return end


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_cell(task(duration, human_speed, seed), out, seed, console)
