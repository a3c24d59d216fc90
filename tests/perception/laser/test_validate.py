"""Input checks: beam angles, range vectors, scan times."""

import numpy as np
import pytest

from safecobot.errors import InputShapeError, InputTypeError, NonFiniteError, SafecobotError
from safecobot.perception.laser import ScanValueError
from safecobot.perception.laser._validate import beam_angles, ranges_vector, scan_time


def test_scan_value_error_is_a_safecobot_value_error():
    assert issubclass(ScanValueError, SafecobotError) and issubclass(ScanValueError, ValueError)


def test_beam_angles_are_copied_read_only_and_checked():
    src = np.linspace(-1, 1, 5)
    a = beam_angles(src)
    assert a is not src and not a.flags.writeable and a.flags.c_contiguous
    with pytest.raises(ScanValueError, match="full turn"):
        beam_angles(np.linspace(0, 7, 10))
    with pytest.raises(InputTypeError):
        beam_angles(["a", "b", "c"])
    with pytest.raises(ScanValueError):
        beam_angles([0.0, 0.1, 0.1])


def test_ranges_fast_path_and_conversion():
    r = np.ones(4)
    assert ranges_vector(r, 4) is r
    np.testing.assert_array_equal(ranges_vector([1, 2, 3, 4], 4), [1, 2, 3, 4])
    with pytest.raises(InputShapeError, match=r"\(4,\)"):
        ranges_vector(np.ones(3), 4)
    with pytest.raises(InputTypeError):
        ranges_vector(b"1234", 4)


def test_scan_time():
    assert scan_time(np.float32(1.5), None) == 1.5
    assert scan_time(2, 1.5) == 2.0
    with pytest.raises(ScanValueError):
        scan_time(1.0, 1.0)
    with pytest.raises(NonFiniteError):
        scan_time(float("nan"), None)
    with pytest.raises(InputTypeError):
        scan_time([1.0], None)
    with pytest.raises(InputTypeError):
        scan_time(True, None)
