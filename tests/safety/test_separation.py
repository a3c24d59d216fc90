"""The protective separation distance and its terms as per-cycle evidence."""

import numpy as np
import pytest

from safecobot.errors import ConfigurationError, InputTypeError, InputValueError, NonFiniteError
from safecobot.safety import (
    SEPARATION_DTYPE,
    SeparationMargins,
    constant_deceleration_stop,
    protective_distance,
    separation_terms,
    ssm_speed_limit,
)


def test_the_spec_worked_numbers():
    """v_h 1.6 m/s, T_r 0.2 s, T_s 0.4 s, v_r 0.5 m/s, B 0.1 m: S_h + S_r + B = 0.96 + 0.10 + 0.10."""
    none = SeparationMargins(0.0, 0.0, 0.0)
    row = separation_terms(1.6, 0.5, 0.2, 0.4, 0.1, none)
    assert row.dtype == SEPARATION_DTYPE and row.shape == ()
    assert (row["s_h"], row["s_r"], row["s_s"]) == (pytest.approx(0.96), pytest.approx(0.10), 0.1)
    assert row["s_p"] == pytest.approx(1.16)
    row = separation_terms(1.6, 0.5, 0.2, 0.4, 0.1)
    assert (row["c"], row["z_d"], row["z_r"]) == (0.10, 0.12, 0.01)
    assert row["s_p"] == pytest.approx(1.16 + 0.23)


def test_the_terms_add_up_and_broadcast():
    rng = np.random.default_rng(2)
    v_h, v_r = rng.uniform(-1, 2, 50), rng.uniform(-1, 2, 50)
    t_s, b = rng.uniform(0, 0.5, 50), rng.uniform(0, 0.3, 50)
    rows = separation_terms(v_h, v_r, 0.15, t_s, b, SeparationMargins(0.2, 0.1, 0.02))
    total = rows["s_h"] + rows["s_r"] + rows["s_s"] + rows["c"] + rows["z_d"] + rows["z_r"]
    assert rows.shape == (50,) and np.allclose(rows["s_p"], total)
    assert np.all(rows["v_h"] >= 0.0) and np.all(rows["v_r"] >= 0.0)  # moving away counts as 0
    assert np.allclose(rows["s_h"], np.maximum(v_h, 0) * (0.15 + t_s))
    assert np.all(rows["t_r"] == 0.15)


def test_s_p_never_falls_when_a_speed_or_time_grows():
    base = separation_terms(1.0, 0.5, 0.1, 0.3, 0.08)["s_p"]
    for args in (
        (1.2, 0.5, 0.1, 0.3, 0.08),
        (1.0, 0.6, 0.1, 0.3, 0.08),
        (1.0, 0.5, 0.2, 0.3, 0.08),
        (1.0, 0.5, 0.1, 0.4, 0.08),
    ):
        assert separation_terms(*args)["s_p"] > base


def test_the_constant_deceleration_form_by_hand():
    """S_p = v_h (T_r + T_s) + v_r T_r + v_r^2 / (2 a) + C + Z_d + Z_r, T_s = v_r / a (speeds away count as 0)."""
    margins = SeparationMargins(0.1, 0.12, 0.01)
    rng = np.random.default_rng(4)
    v_h, v_r = rng.uniform(-0.5, 2.0, 40), rng.uniform(-0.5, 1.5, 40)
    ours = protective_distance(v_h, v_r, 0.15, 3.0, margins)
    h, r = np.maximum(v_h, 0.0), np.maximum(v_r, 0.0)
    by_hand = h * (0.15 + r / 3.0) + r * 0.15 + r**2 / 6.0 + 0.1 + 0.12 + 0.01
    assert np.allclose(ours, by_hand, rtol=1e-14, atol=1e-15)
    t_s, b = constant_deceleration_stop(np.array([0.9, -0.2]), 3.0)
    assert t_s.tolist() == [pytest.approx(0.3), 0.0] and b.tolist() == [pytest.approx(0.135), 0.0]


def test_bad_input_is_refused_with_the_parameter_named():
    with pytest.raises(ConfigurationError, match="intrusion"):
        SeparationMargins(intrusion=-0.1)
    with pytest.raises(ConfigurationError, match="deceleration"):
        constant_deceleration_stop(1.0, 0.0)
    with pytest.raises(ConfigurationError, match="reaction_time"):
        protective_distance(1.0, 1.0, -0.1, 3.0)
    with pytest.raises(InputValueError, match="t_s"):
        separation_terms(1.0, 1.0, 0.1, -0.3, 0.1)
    with pytest.raises(InputValueError, match="braking"):
        separation_terms(1.0, 1.0, 0.1, 0.3, -0.1)
    with pytest.raises(NonFiniteError, match="v_h"):
        separation_terms(np.nan, 1.0, 0.1, 0.3, 0.1)
    with pytest.raises(InputValueError, match="broadcast"):
        separation_terms(np.ones(3), np.ones(2), 0.1, 0.3, 0.1)
    with pytest.raises(InputTypeError, match="margins"):
        separation_terms(1.0, 1.0, 0.1, 0.3, 0.1, margins=(0.1, 0.1, 0.1))


def test_the_ssm_speed_limit_is_the_speed_whose_s_p_fills_the_distance():
    margins = SeparationMargins()
    d = np.linspace(-0.2, 3.0, 81)
    v_h = 1.6
    v = ssm_speed_limit(d, v_h, 0.15, 3.0, margins)
    assert np.all(v >= 0.0) and np.all(np.diff(v) >= 0.0)
    static = protective_distance(v_h, 0.0, 0.15, 3.0, margins)
    assert np.all(v[d <= static] == 0.0) and np.all(v[d > static] > 0.0)
    fits = d > static
    assert np.allclose(protective_distance(v_h, v[fits], 0.15, 3.0, margins), d[fits], rtol=1e-12)
    # a slower human or a harder brake leaves the robot more speed
    assert np.all(ssm_speed_limit(d, 0.8, 0.15, 3.0, margins) >= v)
    assert np.all(ssm_speed_limit(d, v_h, 0.15, 6.0, margins) >= v)
    with pytest.raises(ConfigurationError, match="deceleration"):
        ssm_speed_limit(1.0, 1.6, 0.15, -1.0)
    with pytest.raises(NonFiniteError, match="distance"):
        ssm_speed_limit(np.nan, 1.6, 0.15, 3.0)
    with pytest.raises(InputValueError, match="broadcast"):
        ssm_speed_limit(np.ones(3), np.ones(2), 0.15, 3.0)
