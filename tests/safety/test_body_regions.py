"""ISO/TS 15066 Annex A tables in SI units, and which regions a contact with each capsule can meet."""

import numpy as np
import pytest

from safecobot.errors import ConfigurationError, InputTypeError, InputValueError, NonFiniteError
from safecobot.perception import body_dimensions, human_capsules
from safecobot.perception.human_capsules import CAPSULE_NAMES
from safecobot.safety import body_regions as br


def test_table_a2_rows_in_si_units():
    assert len(br.SPECIFIC_AREAS) == 29
    sternum = next(a for a in br.SPECIFIC_AREAS if a.area == "sternum")
    assert (sternum.region, sternum.pressure, sternum.force) == ("chest", 1.2e6, 140.0)  # 120 N/cm^2
    shin = next(a for a in br.SPECIFIC_AREAS if a.area == "middle of shin")
    assert (shin.pressure, shin.force) == (2.2e6, 130.0)
    assert {a.region for a in br.SPECIFIC_AREAS} == set(br.REGION_NAMES)


def test_regions_take_the_most_sensitive_specific_area_and_table_a3():
    chest = br.region("chest")
    assert (chest.stiffness, chest.mass) == (25e3, 40.0)  # 25 N/mm
    assert (chest.pressure, chest.force) == (1.2e6, 140.0)  # sternum, not the pectoral muscle
    assert (chest.transient_pressure, chest.transient_force) == (2.4e6, 280.0)
    hand = br.region("hands_fingers")
    assert (hand.stiffness, hand.mass, hand.force) == (75e3, 0.6, 140.0)
    assert hand.pressure == 1.9e6  # back of the non-dominant hand
    back = br.region("back_shoulders")
    assert (back.pressure, back.force, back.stiffness) == (1.6e6, 210.0, 35e3)
    legs = br.region("lower_legs")
    assert (legs.stiffness, legs.mass, legs.transient_force) == (60e3, 75.0, 260.0)
    assert [r.name for r in br.REGIONS] == list(br.REGION_NAMES) and len(br.REGIONS) == 12


def test_skull_and_face_are_never_permissible_the_neck_only_through_the_head_zone():
    for name in ("skull_forehead", "face"):
        r = br.region(name)
        assert not r.permissible and r.transient_force == 0.0 and r.transient_pressure == 0.0
    assert br.region("neck").permissible and br.region("neck").transient_force == 300.0
    assert set(br.ZONES["head"]) == {"skull_forehead", "face", "neck"}
    assert not any(set(br.ZONES[z]) & {"skull_forehead", "face", "neck"} for z in br.ZONE_NAMES if z != "head")


def test_zones_cover_the_regions_each_capsule_can_present():
    assert set(br.CAPSULE_ZONES) == set(CAPSULE_NAMES)
    assert set(br.ZONES["forearm"]) == {"lower_arms_wrists", "hands_fingers"}  # the hand beyond the wrist
    assert set(br.ZONES["trunk"]) == {"chest", "abdomen", "pelvis", "back_shoulders"}
    everything_but_head = set(br.REGION_NAMES) - set(br.ZONES["head"])
    assert set(br.ZONES["person"]) == everything_but_head
    assert br.ZONE_REGIONS.shape == (6, 12) and br.ZONE_REGIONS.sum(axis=1).tolist() == [3, 4, 1, 2, 2, 9]


def test_table_zones_follow_the_capsule_order_then_untracked_people():
    names = [br.ZONE_NAMES[z] for z in br.table_zones(7, 5)]
    assert names == ["trunk", "upper_arm", "forearm", "upper_arm", "forearm", "person", "person"]
    assert [br.ZONE_NAMES[z] for z in br.table_zones(8, 7)][5:] == ["leg", "leg", "person"]
    assert br.table_zones(2, 0).tolist() == [br.PERSON, br.PERSON]
    for k, tracked in ((4, 5), (7, 3), (-1, 0)):
        with pytest.raises(InputValueError):
            br.table_zones(k, tracked)


def test_the_head_begins_at_the_shoulders_of_the_capsule_model():
    """head_start measured up the torso axis lands on the shoulder joints of the perception's model."""
    for sex in ("male", "female"):
        d = body_dimensions(95, sex)
        caps = human_capsules(d, (0.3, -0.2), 0.4, np.tile([0.0, 0.0, -1.0], (2, 2, 1)))
        h = br.head_start(d.stature, d.acromial_height, d.trochanterion_height, d.torso_radius)
        torso_bottom, shoulder = caps.start[0], caps.start[CAPSULE_NAMES.index("upper_arm_left")]
        assert torso_bottom[2] + h == pytest.approx(shoulder[2], abs=1e-12)
        assert 0.0 < h < np.linalg.norm(caps.end[0] - caps.start[0])
    with pytest.raises(ConfigurationError, match="acromial_height"):
        br.head_start(1.7, 1.8, 0.9, 0.14)


def test_contact_zones_turn_upright_rows_into_head_above_the_shoulders():
    zones = br.table_zones(7, 5)[[0, 0, 1, 2, 5]]  # torso low, torso high, upper arm, forearm, person
    height = np.array([0.2, 0.45, 0.9, 0.9, 0.45])
    z = br.contact_zones(zones, height, head_from=0.40)
    assert z.tolist() == [br.TRUNK, br.HEAD, br.UPPER_ARM, br.FOREARM, br.HEAD]
    # a grown occupancy capsule: the head may have come down by the margin
    z = br.contact_zones(zones, height, head_from=0.40, margin=0.25)
    assert z.tolist() == [br.HEAD, br.HEAD, br.UPPER_ARM, br.FOREARM, br.HEAD]


def test_contact_zones_refuse_bad_input():
    with pytest.raises(InputValueError, match="zones"):
        br.contact_zones(np.array([9]), [0.1], 0.4)
    with pytest.raises(InputTypeError, match="zones"):
        br.contact_zones(np.array([0.5]), [0.1], 0.4)
    with pytest.raises(NonFiniteError, match="axis_height"):
        br.contact_zones(np.array([0]), [np.nan], 0.4)
    with pytest.raises(InputValueError, match="margin"):
        br.contact_zones(np.array([0]), [0.1], 0.4, margin=-0.1)
    with pytest.raises(InputValueError, match="region must be one of"):
        br.region("elbow")
    with pytest.raises(InputValueError, match="zone must be one of"):
        br.zone_index("arm")
