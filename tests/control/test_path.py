"""Segment and TaskPath: geometry, speeds, flags, validation."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.control import Segment, TaskPath
from safecobot.errors import InputShapeError, ModelError, NonFiniteError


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
    "kwargs,error",
    [
        ({"start": [0, 0, 0], "end": [0, 0, 0]}, ModelError),
        ({"start": [0, 0], "end": [1, 0, 0]}, InputShapeError),
        ({"start": [0, 0, np.nan], "end": [1, 0, 0]}, NonFiniteError),
        ({"start": [0, 0, 0], "end": [1, 0, 0], "speed": 0.0}, ModelError),
        ({"start": [0, 0, 0], "end": [1, 0, 0], "speed": True}, ModelError),
    ],
)
def test_segment_validation(kwargs, error):
    with pytest.raises(error):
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
    with pytest.raises(ModelError, match="connected"):
        TaskPath([a, Segment([1, 0.01, 0], [2, 0, 0])])
    with pytest.raises(ModelError):
        TaskPath([])
    with pytest.raises(ModelError):
        TaskPath([a], speed=-1.0)
    with pytest.raises(ModelError):
        TaskPath([a, "segment"])
    with pytest.raises(InputShapeError):
        TaskPath.from_points([[0, 0, 0]])
    with pytest.raises(InputShapeError):
        TaskPath.from_points([[0, 0, 0], [1, 0, 0]], speeds=[0.1, 0.2])
