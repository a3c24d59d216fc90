"""AvoidanceConfig: defaults, validation, derived tau."""

from __future__ import annotations

import dataclasses
import re

import pytest

from safecobot.control import AvoidanceConfig
from safecobot.errors import InputTypeError, ModelError, NonFiniteError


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
    "field,value,error",
    [
        ("dt", 0.0, ModelError),
        ("d1", -0.1, ModelError),
        ("damping", 0.0, ModelError),
        ("k1", -1.0, ModelError),
        ("k2", 1.0, ModelError),
        ("k2", -0.1, ModelError),
        ("l1", 0.6, ModelError),
        ("v_rel_filter", -0.01, ModelError),
        ("kp", float("nan"), NonFiniteError),
        ("v_max", float("inf"), NonFiniteError),
        ("ki", "4", InputTypeError),
        ("kp", True, InputTypeError),
    ],
)
def test_bad_values_raise_typed_errors(field, value, error):
    with pytest.raises(error, match=field):
        AvoidanceConfig(**{field: value})


def test_integers_become_floats():
    cfg = AvoidanceConfig(kp=3, ki=2)
    assert isinstance(cfg.kp, float) and cfg.kp == 3.0
