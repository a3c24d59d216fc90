"""AvoidanceInfo: fields read the record buffer, copies are detached, dicts are plain."""

from __future__ import annotations

import json

import numpy as np

from safecobot.control import LIMIT_EEF, LIMIT_POSITION, LIMIT_VELOCITY, AvoidanceInfo
from safecobot.control import _kernels as K


def test_fields_read_their_slots():
    buf = np.zeros(K.INFO_LEN)
    buf[K.I_DMIN] = 0.12
    buf[K.I_R1 : K.I_R1 + 3] = [1, 2, 3]
    buf[K.I_ROBOT_CAP] = 2
    buf[K.I_LIMITED] = LIMIT_VELOCITY | LIMIT_EEF
    buf[K.I_IN_ZONE] = 1.0
    info = AvoidanceInfo(buf)
    assert info.d_min == 0.12 and info.robot_capsule == 2 and isinstance(info.robot_capsule, int)
    np.testing.assert_array_equal(info.r1, [1, 2, 3])
    assert info.limited_velocity and info.limited_eef and not info.limited_position
    assert info.in_safety_zone is True
    r1 = info.r1
    r1[0] = 99.0  # vectors are copies
    assert info.r1[0] == 1.0
    kept = info.copy()
    buf[K.I_DMIN] = 0.5
    assert info.d_min == 0.5 and kept.d_min == 0.12
    assert LIMIT_POSITION == 2


def test_as_dict_is_json_serialisable():
    buf = np.arange(K.INFO_LEN, dtype=float)
    buf[K.I_LIMITED] = 3
    d = AvoidanceInfo(buf).as_dict()
    json.dumps(d)
    assert d["d_min"] == 0.0 and d["r1"] == [1.0, 2.0, 3.0] and d["limited"] == 3
