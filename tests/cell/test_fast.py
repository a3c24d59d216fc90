"""The compiled cell loop on the twin equals the Python loop bit for bit.

Same spec, same seed, run once by the Python loop (``CellLoop.run``, one ``cycle()`` per
millisecond) and once compiled (``CompiledCellLoop``): every per-cycle record column (but the
measured controller time), the ground truth, the loop's statistics and the final state of the
twin, the controller and the task state machine must be identical, over a few simulated seconds
in which the coworker comes into the robot's safety zone.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from safecobot.cell import ScannerSpec
from safecobot.cell.build import cell_metrics, open_cell
from safecobot.cell.fast import CompiledCellLoop, compiled_path_refusal
from safecobot.cell.record import CONTROLLING, HELD_STALE_SOURCE
from safecobot.sim import LowerArm, Reach, Stand

from .conftest import line_cell


def run(spec, compiled: bool, seed: int = 3):
    with open_cell(spec, seed=seed, snapshots=0) as cell:
        loop = cell.loop
        assert isinstance(loop, CompiledCellLoop)
        loop.compiled = compiled
        assert (loop.refusal == "") is compiled
        loop.run(spec.duration)
        ctrl, task = loop.controller.kernel_arrays(), loop.task.kernel_arrays() if loop.task else ()
        d = cell.world.twin.data
        return {
            "record": loop.record.as_dict(),
            "truth": {k: np.array(v, dtype=float) for k, v in cell.truth.cols.items()},
            "state": [d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.mocap_pos.copy(), np.array([d.time])],
            "controller": ctrl[3].copy(),
            "task": [a.copy() for a in task],
            "loop": (loop.k, loop.t, loop.goal.tolist(), loop.active, loop.ready, loop.mode, loop.stale_source),
            "stats": (loop.stats.scan_ages, loop.stats.imu_ages, loop.stats.stale_events, loop.stats.cycles),
            "metrics": cell_metrics(cell),
        }


def assert_same(a, b):
    for name, col in a["record"].items():
        if name != "control_us":
            np.testing.assert_array_equal(col, b["record"][name], err_msg=f"record column {name}")
    us_a, us_b = a["record"]["control_us"], b["record"]["control_us"]
    np.testing.assert_array_equal(np.isnan(us_a), np.isnan(us_b))  # the controller ran in the same cycles
    assert np.all(us_b[np.isfinite(us_b)] > 0.0)
    for name, col in a["truth"].items():
        np.testing.assert_array_equal(col, b["truth"][name], err_msg=f"ground truth {name}")
    for x, y in zip(a["state"] + [a["controller"]] + a["task"], b["state"] + [b["controller"]] + b["task"]):
        np.testing.assert_array_equal(x, y)
    assert a["loop"] == b["loop"] and a["stats"] == b["stats"]
    timing = {"wall_time_s", "real_time_factor", "control_step_us_p50", "control_step_us_p99"}
    for key, value in a["metrics"].items():
        if key not in timing:
            assert value == b["metrics"][key] or (value != value and b["metrics"][key] != b["metrics"][key]), key


def test_compiled_equals_python_with_the_coworker_in_the_zone():
    spec = line_cell(duration=3.0)  # the forearm across the TCP's line from 1.2 s on
    a, b = run(spec, False), run(spec, True)
    assert_same(a, b)
    rec = b["record"]
    assert rec["d_perceived"][rec["mode"] == CONTROLLING].min() < 0.25  # the coworker came close
    assert np.any(rec["in_zone"]) and np.abs(rec["qd_cmd"]).max() > 0.05


def test_compiled_equals_python_with_the_goal_pausing_and_a_stale_scanner():
    """Alg. 3.4's pauses (goal_pauses) and a scanner whose samples go stale between scans (limit 50 ms
    at 15 Hz): the robot holds and resumes many times, as the Python loop decides."""
    script = (Stand(1.1), Reach("left", (0.5, -0.05, 1.40), 0.5), Stand(0.6), LowerArm("left", 0.4), Stand(30.0))
    base = line_cell(duration=3.0, script=script)
    spec = dataclasses.replace(
        base,
        task=dataclasses.replace(base.task, goal_pauses=True),
        scanner=ScannerSpec(stale_after=0.05),
    )
    a, b = run(spec, False), run(spec, True)
    assert_same(a, b)
    mode = b["record"]["mode"]
    assert np.any(mode == HELD_STALE_SOURCE) and np.any(mode == CONTROLLING)
    assert b["stats"][2] > 5  # stale events: the log lines of each hold


def test_hold_point_cell_runs_compiled_too():
    base = line_cell(duration=2.0)
    spec = dataclasses.replace(base, task=dataclasses.replace(base.task, path=None, hold_point=(0.55, 0.0, 0.40)))
    a, b = run(spec, False), run(spec, True)
    assert_same(a, b)
    assert b["task"] == []


def test_what_runs_in_python():
    spec = dataclasses.replace(
        line_cell(duration=1.0), controller=dataclasses.replace(line_cell().controller, kind="newton")
    )
    with open_cell(spec, seed=0, snapshots=0) as cell:
        assert "NewtonAvoidanceController" in cell.loop.refusal
        assert compiled_path_refusal(cell.loop) == cell.loop.refusal
    with open_cell(line_cell(duration=1.0), seed=0, snapshots=0) as cell:
        assert cell.loop.refusal == ""
        cell.loop.scans = Wrapped(cell.loop.scans)
        assert "Wrapped" in compiled_path_refusal(cell.loop)


class Wrapped:
    """A scan source in front of the twin's (as a test harness or a recorder would put it)."""

    def __init__(self, source) -> None:
        self.source = source

    def __getattr__(self, name):
        return getattr(self.source, name)


@pytest.mark.parametrize("seed", [0])
def test_real_time_factor_is_reported(seed):
    with open_cell(line_cell(duration=1.5), seed=seed, snapshots=0) as cell:
        cell.loop.run(1.5)
        m = cell_metrics(cell)
    assert m["real_time_factor"] > 1.0 and math.isfinite(m["control_step_us_p50"])
