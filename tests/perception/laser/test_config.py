"""LaserConfig: defaults, sizes derived from the mounting height (ANSUR II radii), validation, packing."""

import dataclasses

import numpy as np
import pytest

from safecobot.errors import ConfigurationError, InputValueError
from safecobot.perception import body_dimensions
from safecobot.perception.laser import MOUNTING_RANGE, LaserConfig, leg_radius_range
from safecobot.perception.laser import _kernels as K
from safecobot.perception.laser import _track_kernels as T


def test_defaults_are_the_documented_ones():
    c = LaserConfig()
    assert (c.alpha, c.n_average, c.clip_m, c.max_pair_m, c.leg_centre) == (0.7, 5, 5.0, 0.8, "silhouette")
    assert c.background_margin_m == pytest.approx(5 * 0.02)  # 5 sigma of the TiM noise
    assert c.leg_radius_m == body_dimensions(50, "male").calf_radius == pytest.approx(0.062)
    assert c.leg_width_min_m == pytest.approx(1.2 * body_dimensions(5, "female").calf_radius)
    assert c.leg_width_max_m == pytest.approx(2 * 1.15 * body_dimensions(95, "male").calf_radius + 0.04)
    assert c.merged_width_max_m == pytest.approx(2 * c.leg_width_max_m)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.alpha = 0.5


@pytest.mark.parametrize("h,part", [(0.1, "ankle"), (0.3, "calf"), (0.5, "calf")])
def test_leg_sizes_follow_the_mounting_height(h, part):
    small, typical, large = leg_radius_range(h)
    assert small == getattr(body_dimensions(5, "female"), f"{part}_radius")
    assert typical == getattr(body_dimensions(50, "male"), f"{part}_radius")
    assert large == getattr(body_dimensions(95, "male"), f"{part}_radius")
    c = LaserConfig(mounting_height_m=h)
    assert c.leg_radius_m == typical
    assert leg_radius_range(0.6) == (0.055, 0.065, 0.074)  # above the knee: ANSUR II lower thigh
    assert LaserConfig(mounting_height_m=0.1).leg_width_max_m < LaserConfig().leg_width_min_m * 3


def test_explicit_sizes_win_over_derived_ones():
    c = LaserConfig(leg_radius_m=0.07, leg_width_min_m=0.05, leg_width_max_m=0.25)
    assert (c.leg_radius_m, c.leg_width_min_m, c.leg_width_max_m, c.merged_width_max_m) == (0.07, 0.05, 0.25, 0.5)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"alpha": 0.0}, r"alpha \(eq. 3.11\) must lie in \(0, 1\]"),
        ({"alpha": 1.5}, r"alpha \(eq. 3.11\) must lie in \(0, 1\]"),
        ({"n_average": 4}, "n_average .* odd number"),
        ({"n_average": 0}, "n_average .* odd number"),
        ({"clip_m": -1.0}, "clip_m must be > 0"),
        ({"clip_m": float("nan")}, r"LaserConfig\.clip_m must be finite"),
        ({"mounting_height_m": 0.9}, r"mounting_height_m must lie in \[0.05, 0.75\] m"),
        ({"mounting_height_m": MOUNTING_RANGE[0] / 2}, "mounting_height_m must lie in"),
        ({"leg_centre": "mean"}, "leg_centre must be one of"),
        ({"leg_width_min_m": 0.3}, "leg_width_min_m < leg_width_max_m"),
        ({"max_pair_m": 0.1}, "max_pair_m must exceed two leg radii"),
        ({"background_min_echo_fraction": 1.5}, "background_min_echo_fraction must lie in"),
        ({"confirm_scans": 0}, "confirm_scans must be >= 1"),
        ({"max_hole_beams": -1}, "max_hole_beams must be >= 0"),
        ({"n_average": 5.0}, r"LaserConfig\.n_average must be an int"),
        ({"alpha": "0.5"}, r"LaserConfig\.alpha must be a number"),
        ({"report_coasting": 1}, "report_coasting must be a bool"),
        ({"gate_m": True}, r"LaserConfig\.gate_m must be a number"),
    ],
)
def test_bad_parameters_raise_configuration_errors(kwargs, match):
    # every field of the config is a setting: ConfigurationError, whatever was wrong with it
    with pytest.raises(ConfigurationError, match=match):
        LaserConfig(**kwargs)


def test_a_leg_radius_range_outside_the_mounting_range_is_a_bad_argument():
    with pytest.raises(InputValueError, match="mounting_height_m must lie in"):
        leg_radius_range(0.9)


def test_packed_vectors_carry_the_parameters():
    c = LaserConfig(alpha=0.8, clip_m=4.0, leg_centre="minimum")
    p = c.packed(0.01)
    assert p.shape == (K.N_PARAMS,)
    assert (p[K.P_ALPHA], p[K.P_CLIP], p[K.P_METHOD], p[K.P_DTHETA]) == (0.8, 4.0, K.METHOD_MINIMUM, 0.01)
    assert p[K.P_MARGIN] == pytest.approx(0.1)
    q = c.tracker_packed()
    assert q.shape == (T.N_QPARAMS,) and q[T.Q_HALF_PAIR] == 0.4 and q[T.Q_CONFIRM] == 3
    assert np.isfinite(p).all() and np.isfinite(q).all()
