"""Segment and TaskPath: geometry, speeds, flags, validation."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.control import Segment, TaskPath
from safecobot.errors import ConfigurationError, InputTypeError


def test_segment_geometry():
    s = Segment([0, 0, 0], [0.3, 0.4, 0.0], speed=0.2, avoidance=False, name="clip")
    assert s.length == pytest.approx(0.5) and s.speed == 0.2 and s.avoidance is False
    np.testing.assert_allclose(s.direction, [0.6, 0.8, 0])
    np.testing.assert_allclose(s.point_at(0.25), [0.15, 0.2, 0])
    np.testing.assert_allclose(s.point_at(-1.0), [0, 0, 0])
    np.testing.assert_allclose(s.point_at(9.0), [0.3, 0.4, 0])
    with pytest.raises(ValueError):
        s.start[0] = 1.0  # read-only


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"start": [0, 0, 0], "end": [0, 0, 0]}, "has no length"),
        ({"start": [0, 0], "end": [1, 0, 0]}, r"segment start must have shape \(3,\)"),
        ({"start": [0, 0, np.nan], "end": [1, 0, 0]}, "segment start must be finite"),
        ({"start": [0, 0, 0], "end": [1, 0, 0], "speed": 0.0}, r"segment speed \[m/s\] must be > 0"),
        ({"start": [0, 0, 0], "end": [1, 0, 0], "speed": True}, r"segment speed \[m/s\] must be a number"),
    ],
)
def test_segment_validation(kwargs, match):
    # a task path is a setting of the task
    with pytest.raises(ConfigurationError, match=match):
        Segment(**kwargs)


def test_path_from_points_speeds_and_flags():
    P = [[0.5, -0.2, 0.4], [0.5, 0.0, 0.4], [0.5, 0.2, 0.4], [0.5, 0.2, 0.6]]
    path = TaskPath.from_points(P, speeds=[None, 0.05, 0.3], avoidance=[True, False, True], speed=0.1)
    assert len(path) == 3 and path.length == pytest.approx(0.6)
    assert [path.speed_of(i) for i in range(3)] == [0.1, 0.05, 0.3]
    assert [s.avoidance for s in path] == [True, False, True]
    np.testing.assert_allclose(path.start, P[0])
    np.testing.assert_allclose(path.end, P[-1])
    assert "A-A" in repr(path)


def test_path_validation():
    a = Segment([0, 0, 0], [1, 0, 0])
    with pytest.raises(ConfigurationError, match="connected"):
        TaskPath([a, Segment([1, 0.01, 0], [2, 0, 0])])
    with pytest.raises(ConfigurationError, match="at least one segment"):
        TaskPath([])
    with pytest.raises(ConfigurationError, match=r"path speed \[m/s\] must be > 0, got -1"):
        TaskPath([a], speed=-1.0)
    with pytest.raises(InputTypeError, match="must be Segment instances, got str"):
        TaskPath([a, "segment"])
    with pytest.raises(ConfigurationError, match="at least two points"):
        TaskPath.from_points([[0, 0, 0]])
    with pytest.raises(ConfigurationError, match="1 segments need 1 speeds"):
        TaskPath.from_points([[0, 0, 0], [1, 0, 0]], speeds=[0.1, 0.2])
