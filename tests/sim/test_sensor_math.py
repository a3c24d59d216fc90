"""The sample clock's block form against its own row-by-row form (the quaternion kernel is tested in test_imus)."""

import numpy as np
import pytest

from safecobot.errors import ConfigurationError, InputShapeError, InputValueError, NonFiniteError
from safecobot.sim._sensor_math import SampleClock


@pytest.mark.parametrize("rate", [15.0, 100.0, 1000.0, 1300.0])
def test_advance_rows_equals_is_due_then_advance_row_by_row(rate):
    times = np.cumsum(np.full(2000, 1e-3))  # MuJoCo-style accumulated 1 ms steps
    block, single = SampleClock(rate, t0=0.0005), SampleClock(rate, t0=0.0005)
    rows = []
    for chunk in np.array_split(np.arange(times.size), 37):  # uneven blocks
        rows += (chunk[0] + block.advance_rows(times[chunk])).tolist()
    want = [i for i, t in enumerate(times) if single.is_due(t) and single.advance(t) is not None]
    assert rows == want
    assert block.count == single.count == len(want)
    assert block.next_index == single.next_index
    assert len(want) == pytest.approx(rate * 2.0 if rate <= 1000.0 else 2000, abs=1)


def test_advance_rows_refuses_bad_times():
    clock = SampleClock(100.0)
    with pytest.raises(NonFiniteError):
        clock.advance_rows([0.0, np.nan])
    with pytest.raises(InputValueError, match="decrease"):
        clock.advance_rows([0.02, 0.01])
    with pytest.raises(InputShapeError, match="1-D"):
        clock.advance_rows(np.zeros((2, 2)))
    with pytest.raises(ConfigurationError, match="sample rate must be a finite number > 0 Hz"):
        SampleClock(0.0)
    with pytest.raises(NonFiniteError, match="t0"):
        clock.reset(float("inf"))
    assert clock.count == 0
    assert clock.advance_rows(np.zeros(0)).size == 0


def test_measured_ranges_equal_the_numpy_formula(rng):
    from safecobot.sim._sensor_math import measured_ranges

    n = 500
    true_r = rng.uniform(0.0, 9.0, n)
    true_r[:20] = 0.02  # closer than range_min: no echo
    gid = rng.integers(-1, 5, n).astype(np.int32)
    unit = rng.standard_normal(n)
    dropped = rng.random(n) < 0.1
    for drop in (dropped, np.zeros(0, dtype=bool)):
        out = np.empty(n)
        measured_ranges(true_r, gid, unit, 0.02, 0.01, 0.05, 8.0, drop, out)
        want = np.clip(true_r + 0.01 + 0.02 * unit, 0.05, 8.0)
        mask = (gid < 0) | (true_r < 0.05) | (drop if drop.size else False)
        want[mask] = 0.0
        np.testing.assert_array_equal(out, want)
        assert (out[~mask] > 0.0).all() and out.max() <= 8.0


def test_cycles_until_due_lands_on_the_first_cycle_at_or_after_the_sample():
    from safecobot.sim._sensor_math import Scheduled

    class Sensor(Scheduled):
        def __init__(self, rate):
            self.clock = SampleClock(rate)

    s = Sensor(15.0)
    t, dt, taken = 0.0, 1e-3, []
    for _ in range(40):
        n = s.cycles_until_due(t, dt)
        assert n >= 1
        for _ in range(n):
            t += dt  # MuJoCo-style accumulated time
        assert s.is_due(t)
        assert n == 1 or not s.is_due(t - dt)  # not due one cycle earlier: no cycle skipped past the sample
        taken.append(s.clock.advance(t))
    assert taken == list(range(40)) and t == pytest.approx(39 / 15, abs=1.5e-3)
