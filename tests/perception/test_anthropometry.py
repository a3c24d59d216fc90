"""ANSUR II body dimensions and their validation."""

import dataclasses

import pytest

from safecobot.errors import ConfigurationError, ModelError
from safecobot.perception import PERCENTILES, PROVENANCE, SEXES, BodyDimensions, body_dimensions


def test_default_is_p50_man_with_section6_values():
    d = body_dimensions()
    assert (d.sex, d.percentile) == ("male", 50)
    assert d.stature == pytest.approx(1.755)
    assert d.acromial_height == pytest.approx(1.439)
    assert d.chest_height == pytest.approx(1.289)
    assert d.biacromial_breadth == pytest.approx(0.415)
    assert d.acromion_radiale_length == pytest.approx(0.335)
    assert d.radiale_stylion_length == pytest.approx(0.267)
    assert d.upper_arm_radius == pytest.approx(0.057)
    assert d.forearm_radius == pytest.approx(0.049)
    assert d.torso_radius == pytest.approx(0.145)
    assert d.calf_radius == pytest.approx(0.062)
    assert d.label == "ANSUR II male P50"


@pytest.mark.parametrize(
    "sex, p, stature, upper_arm, forearm, shoulders, r_forearm",
    [
        ("male", 5, 1.648, 0.307, 0.244, 0.384, 0.044),
        ("male", 95, 1.870, 0.365, 0.295, 0.447, 0.055),
        ("female", 5, 1.525, 0.283, 0.218, 0.335, 0.037),
        ("female", 50, 1.626, 0.311, 0.241, 0.365, 0.042),
        ("female", 95, 1.740, 0.340, 0.268, 0.396, 0.047),
    ],
)
def test_tabulated_bodies(sex, p, stature, upper_arm, forearm, shoulders, r_forearm):
    d = body_dimensions(p, sex)
    assert d.stature == pytest.approx(stature)
    assert d.d3 == pytest.approx(upper_arm)
    assert d.d4 == pytest.approx(forearm)
    assert d.d2 == pytest.approx(shoulders / 2)
    assert d.forearm_radius == pytest.approx(r_forearm)


def test_derived_quantities_of_the_thesis_model():
    d = body_dimensions()
    assert d.d1 == pytest.approx(1.439 - 1.289)
    assert d.arm_reach == pytest.approx(0.335 + 0.267)
    assert d.leg_length == pytest.approx(0.899 - 0.073)
    assert d.leg_spacing == pytest.approx(0.344 - 2 * 0.062)


def test_percentiles_grow_for_every_length():
    for sex in SEXES:
        small, mid, big = (body_dimensions(p, sex) for p in PERCENTILES)
        for f in dataclasses.fields(BodyDimensions):
            if f.name in ("sex", "percentile", "source"):
                continue
            assert getattr(small, f.name) < getattr(mid, f.name) < getattr(big, f.name), f.name


def test_every_number_has_provenance():
    numeric = {f.name for f in dataclasses.fields(BodyDimensions)} - {"sex", "percentile", "source"}
    assert numeric == set(PROVENANCE)
    assert all("ANSUR II" in v for v in PROVENANCE.values())


def test_bad_choices_and_values_raise_configuration_errors():
    # the body of the coworker is a setting of the human model (user-given dimensions), not robot data
    with pytest.raises(ConfigurationError, match="percentile"):
        body_dimensions(75)
    with pytest.raises(ConfigurationError, match="sex"):
        body_dimensions(50, "other")
    d = body_dimensions()
    with pytest.raises(ConfigurationError, match="stature"):
        dataclasses.replace(d, stature=-1.0)
    with pytest.raises(ConfigurationError, match="finite"):
        dataclasses.replace(d, forearm_radius=float("nan"))
    with pytest.raises(ConfigurationError, match="must exceed"):
        dataclasses.replace(d, chest_height=1.5)
    with pytest.raises(ConfigurationError, match=r"span must be a number \[m\], got str") as err:
        dataclasses.replace(d, span="long")
    assert not isinstance(err.value, ModelError)
