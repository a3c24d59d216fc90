"""The cell's perception: calibration phase, then fusion; never ready without IMU calibration."""

import numpy as np
import pytest

from safecobot.cell.perception import CellPerception
from safecobot.cell.sources import ImuSample
from safecobot.errors import DeviceTimeoutError
from safecobot.perception import body_dimensions


def _perception():
    angles = np.linspace(-2.35, 2.35, 271)
    return CellPerception(angles, (0.6, 0.6, 0.8), 15.0, body_dimensions(50, "male"), -1.0, 1.0, np.pi)


def test_not_ready_until_calibrated_and_fused():
    p = _perception()
    assert not p.ready and not p.held
    q = np.tile([1.0, 0.0, 0.0, 0.0], (5, 1))
    p.on_imus(ImuSample(q, 0.5, 0.5, 0.5, 0))
    assert not p.ready and p.estimator is None  # a calibration reading
    p.on_imus(ImuSample(q, 1.0, 1.0, 1.0, 1))
    assert p.estimator is not None and p.pose is not None
    human, velocity = p.table()
    assert human.shape[1] == 7 and velocity.shape == (human.shape[0], 2, 3)


def test_no_calibration_reading_is_a_device_error():
    p = _perception()
    with pytest.raises(DeviceTimeoutError, match="calibration phase"):
        p.on_imus(ImuSample(np.tile([1.0, 0.0, 0.0, 0.0], (5, 1)), 1.5, 1.5, 1.5, 0))
