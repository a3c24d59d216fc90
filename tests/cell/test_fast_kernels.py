"""The compiled chunk's own rules: where it stops (staleness as the Python loop decides it, samples
falling due, the end of the run) and what it does with a command the robot would refuse."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safecobot.cell import _fast_kernels as FK
from safecobot.cell.build import open_cell
from safecobot.cell.fast import _PARAMS
from safecobot.cell.sources import age
from safecobot.errors import JointLimitError

from .conftest import line_cell


class Sample:
    def __init__(self, t):
        self.time = t


def python_stale(t, cal_end, scan, imu, after):
    """CellLoop._check_sources's decision (without its logging)."""
    if t >= cal_end:
        if age(scan, t) > after[0]:
            return FK.STALE_SCANNER
        if age(imu, t) > after[1]:
            return FK.STALE_IMUS
    return FK.FRESH


def test_stale_code_is_the_loops_decision():
    rng = np.random.default_rng(0)
    after = np.array([0.2, 0.05])
    for _ in range(2000):
        t = float(rng.uniform(0.0, 3.0))
        scan = None if rng.random() < 0.1 else Sample(t - float(rng.uniform(0.0, 0.4)))
        imu = None if rng.random() < 0.1 else Sample(t - float(rng.uniform(0.0, 0.1)))
        latest = np.array([-math.inf if s is None else s.time for s in (scan, imu)])
        assert FK.stale_code(t, 1.0, latest, after) == python_stale(t, 1.0, scan, imu, after)
    # exactly at the limit it is not stale yet (age > stale_after), one ulp later it is
    t = 2.0
    edge = np.array([t - 0.2, t])
    assert FK.stale_code(t, 1.0, edge, after) == (FK.STALE_SCANNER if t - edge[0] > 0.2 else FK.FRESH)


def test_chunks_stop_where_the_python_loop_does_something_else():
    with open_cell(line_cell(duration=2.0), seed=0, snapshots=0) as cell:
        loop = cell.loop
        loop.run(1.25)  # calibrated and controlling
        twin = cell.world.twin
        args = loop._arguments()
        last = twin.time() + 0.8
        sizes = []
        for _ in range(200):
            k0, t0 = loop.k, twin.time()
            done = loop._chunk(args, last)
            sizes.append(done)
            scan_due = loop.scans.scanner.clock.next_time
            imu_due = loop.imus.imus.clock.next_time
            t = twin.time()
            assert t - t0 == pytest.approx(done * twin.period, abs=1e-12) and loop.k - k0 == done
            if t >= last:  # the end of the run: after the cycle that reached it
                assert t - twin.period < last
                break
            # a chunk ends at a tick or where a sample falls due (the next cycle polls it)
            assert loop.k % loop.tick_cycles == 0 or t + FK.CLOCK_EPS >= min(scan_due, imu_due)
        assert t >= last and len(sizes) > 50
        assert max(sizes) == loop.tick_cycles and min(sizes[:-1]) < loop.tick_cycles  # scans cut some chunks


def test_a_refused_command_raises_before_its_cycle_runs():
    with open_cell(line_cell(duration=2.0), seed=0, snapshots=0) as cell:
        loop = cell.loop
        loop.run(1.3)
        twin = cell.world.twin
        args = loop._arguments()
        args[_PARAMS.index("qd_max")] = np.full(twin.model.n, 1e-9)  # far below any command
        t, size = twin.time(), len(loop.record)
        k = loop.k
        with pytest.raises(JointLimitError, match="refused"):
            loop._chunk(args, t + 1.0)
        assert twin.time() == t and len(loop.record) == size  # the refused cycle neither ran nor was recorded
        assert loop.k == k
        assert np.abs(loop.qd_cmd).max() > 1e-9  # the controller's command that was refused
