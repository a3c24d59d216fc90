"""Clipping, eq. 3.11 and eq. 3.12: the kernels against numpy, and the no-echo / no-smearing rules."""

import math

import laser_reference as R
import numpy as np
import pytest

from safecobot.errors import InputShapeError, NonFiniteError
from safecobot.perception.laser import ScanValueError, TemporalFilter, clip_ranges, moving_average, segments
from safecobot.perception.laser import _kernels as K

ANGLES = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 811)


def _scan(rng, n=811, p_zero=0.2):
    """Piecewise-constant surfaces with noise, jumps and no-echo runs."""
    r = np.repeat(rng.uniform(0.3, 6.0, n // 20 + 1), 20)[:n] + rng.normal(0, 0.02, n)
    r[rng.random(n) < p_zero] = 0.0
    r[100:107] = 0.0
    return np.maximum(r, 0.0)


def test_temporal_lpf_kernel_equals_numpy_over_many_scans(rng):
    n = 811
    state, age = np.zeros(n), np.zeros(n)
    ref_state, ref_age = np.zeros(n), np.zeros(n)
    out = np.empty(n)
    for _ in range(30):
        meas = _scan(rng)
        nv = K.temporal_lpf(meas, 5.0, 0.7, 0.06, 3.0, state, age, out)
        want, ref_state, ref_age, ref_nv = R.temporal_lpf(meas, 5.0, 0.7, 0.06, 3.0, ref_state, ref_age)
        np.testing.assert_allclose(out, want, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(age, ref_age)
        assert nv == ref_nv


def test_no_echo_is_unknown_not_averaged_and_held_for_hold_scans():
    f = TemporalFilter(3, alpha=0.5, reset_m=0.1, hold_scans=2)
    np.testing.assert_allclose(f.apply([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])
    np.testing.assert_allclose(f.apply([1.02, 0.0, 3.5]), [1.01, 0.0, 3.5])  # 0 is not averaged in; a jump restarts
    assert f.state[1] == 2.0  # the state is kept
    f.apply([1.0, 0.0, 3.5])
    np.testing.assert_allclose(f.apply([1.0, 2.04, 3.5])[1], 0.5 * 2.04 + 0.5 * 2.0)  # 2 scans old: still blended
    f.apply([1.0, 0.0, 3.5]), f.apply([1.0, 0.0, 3.5]), f.apply([1.0, 0.0, 3.5])
    assert f.apply([1.0, 2.04, 3.5])[1] == 2.04  # 3 scans without echo: forgotten
    f.reset()
    assert (f.state == 0).all()


def test_clipping_keeps_no_echo_and_checks_values():
    np.testing.assert_array_equal(clip_ranges([0.0, 1.0, 7.0], 1.4), [0.0, 1.0, 1.4])
    with pytest.raises(ScanValueError, match="negative"):
        clip_ranges([1.0, -0.1], 1.4)
    with pytest.raises(NonFiniteError):
        clip_ranges([np.nan, 1.0], 1.4)
    with pytest.raises(InputShapeError):
        clip_ranges([[1.0]], 1.4)


@pytest.mark.parametrize("holes", [0, 2])
def test_segment_kernel_equals_numpy(rng, holes):
    for _ in range(10):
        r = _scan(rng)
        r[rng.random(r.size) < 0.05] = -1.0  # breaks
        labels, first, last = (np.empty(r.size, np.int64) for _ in range(3))
        nseg = K.segment(r, np.cos(ANGLES), np.sin(ANGLES), 0.13, holes, labels, first, last)
        want, n_want = R.segment(r, ANGLES, 0.13, holes)
        np.testing.assert_array_equal(labels, want)
        assert nseg == n_want
        for s in range(nseg):
            members = np.flatnonzero(want == s)
            assert first[s] == members[0] and last[s] == members[-1]


@pytest.mark.parametrize("n_avg", [1, 3, 5, 9])
def test_moving_average_kernel_equals_numpy(rng, n_avg):
    r = _scan(rng)
    labels = segments(r, ANGLES, 0.13, 2)
    np.testing.assert_allclose(
        moving_average(r, ANGLES, n_avg, 0.13, 2), R.moving_average(r, labels, n_avg), rtol=0, atol=1e-12
    )


def test_moving_average_does_not_smear_across_a_jump_or_a_gap():
    angles = np.linspace(-0.2, 0.2, 41)
    r = np.full(41, 4.0)
    r[15:25] = 1.0  # a leg in front of a wall: jumps at both edges
    r[30:34] = 0.0  # no-echo gap of 4 beams
    s = moving_average(r, angles, 5, 0.13, 2)
    np.testing.assert_array_equal(s[15:25], 1.0)  # the leg keeps its range up to its edges
    np.testing.assert_array_equal(s[[14, 25]], 4.0)  # the wall next to it too
    np.testing.assert_array_equal(s[30:34], 0.0)  # unknown stays unknown, nothing averaged into it
    # eq. 3.12 (centred): the mean of the n beams around i, away from boundaries
    noisy = 2.0 + 0.01 * np.sin(np.arange(41))
    np.testing.assert_allclose(moving_average(noisy, angles, 5)[10], noisy[8:13].mean())
