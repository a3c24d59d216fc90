"""``safecobot run avoid-arm``: thesis test 1 (Fig. 3.19) on the twin.

The robot drives its TCP along a straight line in the base y direction at 0.26 m/s; the coworker
stands at the table and holds the left forearm across that line. The avoidance (sec. 3.3.5)
bends the path around the forearm and returns to the line; the coworker is seen only through the
laser scanner and the IMUs.

The cell is the packaged cell file ``avoid-arm.toml`` (:mod:`safecobot.cell.files`, docs/cell.md);
this module applies the run's options to it.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from rich.console import Console

from ...cell import CellSpec
from ...cell.files import packaged
from ...sim import Reach
from ._avoidance_cell import run_cell

#: What ``safecobot run avoid-arm`` runs, in one line (``safecobot run --help``).
SUMMARY = "thesis test 1: the TCP's straight line bends around a forearm held across it"


def task(duration: float | None = None, human_speed: float | None = None, seed: int = 0) -> CellSpec:
    """The packaged cell with the run's options: ``duration`` [s]; ``human_speed`` [m/s] sets how fast the coworker
    brings the forearm across the line (0.6 m at that speed, at least 0.3 s). ``seed`` is every scenario's
    signature; this cell's script does not depend on it."""
    spec = packaged("avoid-arm")
    if human_speed is not None:
        reach = max(0.3, 0.6 / float(human_speed))  # arm motion time [s]
        cw = spec.twin.coworker
        script = tuple(replace(s, duration=reach) if isinstance(s, Reach) else s for s in cw.script)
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
