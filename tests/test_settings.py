"""control._settings: every way a setting can be wrong is a ConfigurationError naming it."""

import numpy as np
import pytest

from safecobot import _settings as S
from safecobot.errors import ConfigurationError


def test_numbers_within_their_range_pass_as_floats():
    assert S.number("cfg_a", 2, low=0.0) == 2.0 and isinstance(S.number("cfg_a", 2), float)
    assert S.number("cfg_a", np.float32(0.5), low=0.0, high=1.0, low_open=True) == 0.5
    assert S.number("cfg_a", 0.0, low=0.0) == 0.0  # closed end
    assert S.number("cfg_a", np.inf, low=0.0, allow_inf=True) == np.inf


@pytest.mark.parametrize(
    "value,kwargs,match",
    [
        (True, {}, "cfg_a must be a number, got bool True"),
        ("1", {}, "cfg_a must be a number, got str '1'"),
        (None, {}, "cfg_a must be a number, got NoneType"),
        (np.nan, {"allow_inf": True}, "cfg_a must be finite, got nan"),
        (np.inf, {}, "cfg_a must be finite, got inf"),
        (0.0, {"low": 0.0, "low_open": True}, r"cfg_a must be > 0, got 0.0"),
        (-1.0, {"low": 0.0}, r"cfg_a must be >= 0, got -1.0"),
        (2.0, {"high": 1.0, "high_open": True}, r"cfg_a must be < 1, got 2.0"),
        (1.5, {"low": 0.0, "high": 1.0, "low_open": True}, r"cfg_a must be in \(0, 1\], got 1.5"),
    ],
)
def test_bad_numbers_are_configuration_errors(value, kwargs, match):
    with pytest.raises(ConfigurationError, match=match) as err:
        S.number("cfg_a", value, **kwargs)
    assert isinstance(err.value, ValueError)


def test_integers_choices_and_arrays():
    assert S.integer("cfg_n", np.int64(3), low=1) == 3
    for bad in (True, 2.0, "2"):
        with pytest.raises(ConfigurationError, match="cfg_n must be an integer"):
            S.integer("cfg_n", bad)
    with pytest.raises(ConfigurationError, match="cfg_n must be an integer >= 1, got 0"):
        S.integer("cfg_n", 0, low=1)
    assert S.choice("cfg_f", "eef", ("base", "eef")) == "eef"
    with pytest.raises(ConfigurationError, match="cfg_f must be one of 'base', 'eef', got 'tool'"):
        S.choice("cfg_f", "tool", ("base", "eef"))
    a = S.array("cfg_p", [1, 2, 3], (3,))
    assert a.dtype == np.float64 and a.flags.c_contiguous and a.tolist() == [1.0, 2.0, 3.0]
    assert S.array("cfg_m", np.eye(3)[:, :2], (None, 2)).flags.c_contiguous
    with pytest.raises(ConfigurationError, match=r"cfg_p must have shape \(3,\), got \(2,\)"):
        S.array("cfg_p", [1, 2], (3,))
    with pytest.raises(ConfigurationError, match=r"cfg_m must have shape \(any, 2\), got \(3,\)"):
        S.array("cfg_m", [1, 2, 3], (None, 2))
    with pytest.raises(ConfigurationError, match="cfg_p must be finite"):
        S.array("cfg_p", [1, np.nan, 3], (3,))
    with pytest.raises(ConfigurationError, match="cfg_p must be numeric array-like"):
        S.array("cfg_p", ["a", "b", "c"], (3,))
