"""LaserConfig: defaults, sizes derived from the mounting height (spec §6), validation, packing."""

import dataclasses

import numpy as np
import pytest

from safecobot.errors import InputTypeError, ModelError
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
    assert leg_radius_range(0.6) == (0.055, 0.065, 0.074)  # above the knee: spec §6 lower thigh
    assert LaserConfig(mounting_height_m=0.1).leg_width_max_m < LaserConfig().leg_width_min_m * 3


def test_explicit_sizes_win_over_derived_ones():
    c = LaserConfig(leg_radius_m=0.07, leg_width_min_m=0.05, leg_width_max_m=0.25)
    assert (c.leg_radius_m, c.leg_width_min_m, c.leg_width_max_m, c.merged_width_max_m) == (0.07, 0.05, 0.25, 0.5)


@pytest.mark.parametrize(
    "kwargs,error",
    [
        ({"alpha": 0.0}, ModelError),
        ({"alpha": 1.5}, ModelError),
        ({"n_average": 4}, ModelError),
        ({"n_average": 0}, ModelError),
        ({"clip_m": -1.0}, ModelError),
        ({"clip_m": float("nan")}, ModelError),
        ({"mounting_height_m": 0.9}, ModelError),
        ({"mounting_height_m": MOUNTING_RANGE[0] / 2}, ModelError),
        ({"leg_centre": "mean"}, ModelError),
        ({"leg_width_min_m": 0.3}, ModelError),
        ({"max_pair_m": 0.1}, ModelError),
        ({"background_min_echo_fraction": 1.5}, ModelError),
        ({"confirm_scans": 0}, ModelError),
        ({"max_hole_beams": -1}, ModelError),
        ({"n_average": 5.0}, InputTypeError),
        ({"alpha": "0.5"}, InputTypeError),
        ({"report_coasting": 1}, InputTypeError),
        ({"gate_m": True}, InputTypeError),
    ],
)
def test_bad_parameters_raise_typed_errors(kwargs, error):
    with pytest.raises(error):
        LaserConfig(**kwargs)


def test_packed_vectors_carry_the_parameters():
    c = LaserConfig(alpha=0.8, clip_m=4.0, leg_centre="minimum")
    p = c.packed(0.01)
    assert p.shape == (K.N_PARAMS,)
    assert (p[K.P_ALPHA], p[K.P_CLIP], p[K.P_METHOD], p[K.P_DTHETA]) == (0.8, 4.0, K.METHOD_MINIMUM, 0.01)
    assert p[K.P_MARGIN] == pytest.approx(0.1)
    q = c.tracker_packed()
    assert q.shape == (T.N_QPARAMS,) and q[T.Q_HALF_PAIR] == 0.4 and q[T.Q_CONFIRM] == 3
    assert np.isfinite(p).all() and np.isfinite(q).all()
