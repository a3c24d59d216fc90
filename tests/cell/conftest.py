"""Small twin cells for the runtime's tests: a straight TCP line and a coworker with a short script."""

from __future__ import annotations

import math

import pytest

from safecobot.cell import CellSpec, CoworkerSpec, TaskSpec, TwinSpec
from safecobot.control import TaskPath
from safecobot.sim import Reach, Stand

LINE = ((0.55, -0.35, 0.40), (0.55, 0.35, 0.40))  # base frame [m]


def line_cell(duration: float = 2.5, script=None, **task) -> CellSpec:
    """Avoid-arm-like cell: the TCP along base y; by default the coworker raises the left forearm
    across the line right after the 1 s calibration."""
    if script is None:
        script = (Stand(1.2), Reach("left", (0.5, -0.05, 1.40), 0.6), Stand(30.0))
    return CellSpec(
        name="line",
        title="a line past a forearm",
        duration=duration,
        task=TaskSpec(path=TaskPath.from_points(LINE, speed=0.25, avoidance=[True]), goal_pauses=False, **task),
        twin=TwinSpec(coworker=CoworkerSpec(start=(1.0, 0.0, math.pi), script=tuple(script))),
    )


@pytest.fixture
def cell_spec() -> CellSpec:
    return line_cell()
