"""TimScan: derived quantities (points in the scanner frame, periods), ScanTime conversions."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from safecobot.interfaces.sick.builder import build_lmdscandata
from safecobot.interfaces.sick.parser import parse_lmdscandata
from safecobot.interfaces.sick.scan import ScanTime


def test_points_follow_the_ros_convention():
    r = np.zeros(271)
    r[45], r[135], r[225] = 1.0, 2.0, 3.0  # ROS -90 deg (right), 0 (ahead), +90 deg (left)
    s = parse_lmdscandata(build_lmdscandata(r))
    np.testing.assert_allclose(s.points(), [[0.0, -1.0], [2.0, 0.0], [0.0, 3.0]], atol=1e-12)
    assert s.valid.sum() == 3 and s.n_beams == 271
    assert s.scan_period_s == pytest.approx(1 / 15) and s.time_increment_s == pytest.approx(1 / 5400)
    assert "271 beams, 3 echoes" in repr(s)


def test_zero_frequencies_give_zero_periods():
    s = parse_lmdscandata(build_lmdscandata(np.ones(271), frequency_hz=0.0, measurement_frequency=0))
    assert s.scan_period_s == 0.0 and s.time_increment_s == 0.0


def test_scan_time_round_trip_and_impossible_dates():
    t = dt.datetime(2024, 2, 29, 23, 59, 58, 999_999)
    assert ScanTime.from_datetime(t).to_datetime() == t
    with pytest.raises(ValueError):
        ScanTime(2023, 2, 30, 0, 0, 0, 0).to_datetime()
