"""Double-hit detection on synthetic force signals."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.errors import ConfigurationError, NonFiniteError
from safecobot.interfaces.kst import DoubleHitDetector


def _signal(taps, duration=2.0, dt=0.005, offset=3.0, height=12.0, width=0.06, noise=0.3, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, dt)
    f = offset + noise * rng.standard_normal(t.size)
    for t0 in taps:
        f[(t >= t0) & (t < t0 + width)] += height
    return t, f


def _first_detection(det, t, f):
    for ti, fi in zip(t, f):
        if det.feed(fi, ti):
            return ti
    return None


def test_two_taps_are_a_double_hit():
    t, f = _signal([0.5, 0.8])
    hit = _first_detection(DoubleHitDetector(), t, f)
    assert hit is not None and 0.8 <= hit < 0.9


def test_one_tap_or_taps_too_far_apart_are_not():
    t, f = _signal([0.5])
    assert _first_detection(DoubleHitDetector(), t, f) is None
    t, f = _signal([0.3, 1.6], duration=2.5)
    assert _first_detection(DoubleHitDetector(window=1.0), t, f) is None


def test_negative_taps_count_and_noise_does_not():
    t, f = _signal([0.5, 0.9], height=-12.0)
    assert _first_detection(DoubleHitDetector(), t, f) is not None
    t, f = _signal([], noise=1.0)
    assert _first_detection(DoubleHitDetector(), t, f) is None


def test_a_held_contact_during_calibration_does_not_become_the_offset_with_a_baseline():
    det = DoubleHitDetector(baseline=3.0)
    assert det.offset == 3.0
    t, f = _signal([0.5, 0.8])
    assert _first_detection(det, t, f) is not None


def test_bad_parameters_and_samples():
    with pytest.raises(ConfigurationError, match="threshold > 0 N"):
        DoubleHitDetector(threshold=0)
    with pytest.raises(ConfigurationError, match="window > min_gap"):
        DoubleHitDetector(window=0.05, min_gap=0.1)
    with pytest.raises(NonFiniteError):
        DoubleHitDetector().feed(float("nan"), 0.0)
