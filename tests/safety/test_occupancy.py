"""The reachable occupancy contains every position a body part within its speed can reach."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot import geometry
from safecobot.errors import ConfigurationError, InputValueError, NonFiniteError
from safecobot.safety import OccupancyConfig, capsule_speeds, measured_occupancy, reachable_occupancy

ARM = np.array([[0.5, 0.0, 0.4, 0.5, 0.3, 0.4, 0.05]])


def test_radius_grows_with_speed_time_and_margins():
    times = np.array([0.0, 0.1, 0.25])
    occ = reachable_occupancy(ARM, [2.0], [0.22], times)
    assert occ.shape == (3, 1, 7)
    assert np.allclose(occ[:, 0, 6], 0.05 + 0.22 + 2.0 * times)
    assert np.array_equal(occ[:, 0, :6], np.repeat(ARM[:, :6], 3, axis=0))


def test_the_default_speeds_are_iso_13855_per_body_part():
    cfg = OccupancyConfig()
    speed, margin = capsule_speeds(7, 5, cfg)
    assert speed.tolist() == [1.6, 2.0, 2.0, 2.0, 2.0, 1.6, 1.6]
    assert margin[0] == pytest.approx(0.22) and margin[6] == pytest.approx(0.92)  # untracked: arms reach 0.8 m
    assert capsule_speeds(2, 0, cfg)[0].tolist() == [1.6, 1.6]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
    st.floats(0.0, 0.5),
    st.floats(0.1, 2.0),
)
def test_a_point_moving_at_the_assumed_speed_stays_inside(direction, t, v):
    """A point of the capsule moved by v t in any direction lies within the grown capsule at t."""
    d = np.asarray(direction[:3], float)
    if np.linalg.norm(d) < 1e-6:
        d = np.array([1.0, 0.0, 0.0])
    d /= np.linalg.norm(d)
    s = (direction[3] + 1.0) / 2.0
    surface = ARM[0, :3] + s * (ARM[0, 3:6] - ARM[0, :3]) + ARM[0, 6] * np.array([0.0, 0.0, 1.0])
    moved = surface + 0.999 * v * t * d
    occ = reachable_occupancy(ARM, [v], [0.0], [t])[0, 0]
    r = geometry.pairwise(moved[None], moved[None], np.zeros(1), occ[None, :3], occ[None, 3:6], occ[6:7])
    assert r.distance <= 1e-12


def test_measured_variant_moves_the_axis_and_grows_by_the_uncertainty():
    vel = np.array([[[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]])
    occ = measured_occupancy(ARM, vel, [0.3], [0.1], [0.5])
    assert np.allclose(occ[0, 0, :3], ARM[0, :3] + [0.0, 0.5, 0.0])
    assert occ[0, 0, 6] == pytest.approx(0.05 + 0.1 + 0.15)


def test_bad_input_is_refused():
    with pytest.raises(ConfigurationError, match="arm_speed"):
        OccupancyConfig(arm_speed=-1.0)
    with pytest.raises(InputValueError, match="times must be >= 0"):
        reachable_occupancy(ARM, [2.0], [0.0], [-0.1])
    with pytest.raises(NonFiniteError):
        reachable_occupancy(ARM * np.nan, [2.0], [0.0], [0.1])
    with pytest.raises(InputValueError, match="radii"):
        reachable_occupancy(ARM * [1, 1, 1, 1, 1, 1, -1], [2.0], [0.0], [0.1])
