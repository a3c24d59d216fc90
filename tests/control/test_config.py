"""AvoidanceConfig: defaults, validation, derived tau."""

from __future__ import annotations

import dataclasses
import re

import pytest

from safecobot.control import AvoidanceConfig
from safecobot.errors import ConfigurationError, ModelError


def test_defaults_are_valid_frozen_and_documented():
    cfg = AvoidanceConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.k1 = 1.0  # type: ignore[misc]
    doc = AvoidanceConfig.__doc__
    documented = set()
    for names in re.findall(r"^    (\w+(?:, \w+)*) : float$", doc, re.M):
        documented.update(names.split(", "))
    for f in dataclasses.fields(cfg):
        assert f.name in documented, f"{f.name} is not documented"
    assert cfg.l1 < cfg.l2 and 0 <= cfg.k2 < 1 and cfg.tau == pytest.approx(cfg.v_max / (5 * cfg.a_max))


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("dt", 0.0, "dt must be > 0"),
        ("d1", -0.1, "d1 must be > 0"),
        ("damping", 0.0, "damping must be > 0"),
        ("k1", -1.0, "k1 must be >= 0"),
        ("k2", 1.0, r"k2 must lie in \[0, 1\)"),
        ("k2", -0.1, r"k2 must lie in \[0, 1\)"),
        ("l1", 0.6, "l1 < l2"),
        ("v_rel_filter", -0.01, "v_rel_filter must be >= 0"),
        ("kp", float("nan"), "kp must be finite"),
        ("v_max", float("inf"), "v_max must be finite"),
        ("ki", "4", "ki must be a number"),
        ("kp", True, "kp must be a number"),
    ],
)
def test_bad_values_raise_configuration_errors(field, value, match):
    # a field of a config dataclass is a setting: ConfigurationError (also a ValueError), whatever was wrong
    with pytest.raises(ConfigurationError, match=match) as err:
        AvoidanceConfig(**{field: value})
    assert isinstance(err.value, ValueError) and not isinstance(err.value, ModelError)


def test_integers_become_floats():
    cfg = AvoidanceConfig(kp=3, ki=2)
    assert isinstance(cfg.kp, float) and cfg.kp == 3.0
