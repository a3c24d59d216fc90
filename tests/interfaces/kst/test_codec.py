"""The KST wire format: Java numbers, mm / A-B-C conversions, exact command bytes, reply parsing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.errors import InputShapeError, InputValueError, KstReplyError, NonFiniteError, ProtocolError
from safecobot.interfaces.kst import codec
from safecobot.kinematics.rotations import matrix_from_quaternion_wxyz


@pytest.mark.parametrize(
    "x, text",
    [
        (0.0, "0.0"),
        (-0.0, "-0.0"),
        (1.0, "1.0"),
        (-1.5707963267948966, "-1.5707963267948966"),
        (math.pi, "3.141592653589793"),
        (1.2345e-4, "1.2345E-4"),
        (0.001, "0.001"),
        (1e7, "1.0E7"),
        (9999999.0, "9999999.0"),
        (123456789.0, "1.23456789E8"),
        (100.0, "100.0"),
        (0.5, "0.5"),
        (1e-10, "1.0E-10"),
        (float("nan"), "NaN"),
        (float("inf"), "Infinity"),
        (-float("inf"), "-Infinity"),
        (500.124, "500.124"),
        (12.0, "12.0"),
    ],
)
def test_java_double_matches_java_double_to_string(x, text):
    assert codec.java_double(x) == text


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_java_double_round_trips_through_the_java_parser(x):
    assert codec.parse_java_double(codec.java_double(x)) == x


@pytest.mark.parametrize(
    "token, value",
    [
        ("1e-05", 1e-5),
        ("1E+16", 1e16),
        ("+1.0", 1.0),
        (".5", 0.5),
        ("2.", 2.0),
        ("1.0d", 1.0),
        ("3F", 3.0),
        (" 7 ", 7.0),
        ("-0.0", -0.0),
        ("1.2345E-4", 1.2345e-4),
    ],
)
def test_parse_java_double_accepts_what_java_accepts(token, value):
    assert codec.parse_java_double(token) == value


def test_parse_java_double_nan_and_infinity_parse_like_java():
    assert math.isnan(codec.parse_java_double("NaN"))
    assert codec.parse_java_double("-Infinity") == -math.inf


@pytest.mark.parametrize("token", ["nan", "inf", "1,5", "", "abc", "1e", "--1", "0x1p3", "1.0.0", "Infinityd"])
def test_parse_java_double_rejects_what_java_rejects(token):
    with pytest.raises(ProtocolError):
        codec.parse_java_double(token)


def test_abc_is_intrinsic_zyx():
    a, b, c = 0.3, -0.4, 1.1
    R = codec.matrix_from_abc(a, b, c)
    cz, sz, cy, sy, cx, sx = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    np.testing.assert_allclose(R, Rz @ Ry @ Rx, atol=1e-15)
    np.testing.assert_allclose(codec.abc_from_matrix(R), [a, b, c], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1))
def test_abc_round_trip_of_any_rotation(q):
    R = matrix_from_quaternion_wxyz(q)
    np.testing.assert_allclose(codec.matrix_from_abc(*codec.abc_from_matrix(R)), R, atol=1e-12)  # also near |B| = pi/2


def test_abc_round_trip_next_to_the_gimbal_lock():
    """The case hypothesis found: B a nano-radian from pi/2, where A alone is poorly determined."""
    R = matrix_from_quaternion_wxyz([0.0, 0.5, 5.35806110616419e-10, 0.5])
    np.testing.assert_allclose(codec.matrix_from_abc(*codec.abc_from_matrix(R)), R, atol=1e-12)


def test_abc_at_the_gimbal_lock():
    for b in (math.pi / 2, -math.pi / 2):
        R = codec.matrix_from_abc(0.7, b, -0.2)
        abc = codec.abc_from_matrix(R)
        assert abc[2] == 0.0
        np.testing.assert_allclose(codec.matrix_from_abc(*abc), R, atol=1e-9)


def test_pose_wire_round_trip_in_mm():
    T = np.eye(4)
    T[:3, :3] = codec.matrix_from_abc(math.pi, 0.0, math.pi)
    T[:3, 3] = (0.5, 0.0, 0.6)
    w = codec.wire_from_pose(T)
    np.testing.assert_allclose(w[:3], (500.0, 0.0, 600.0))
    np.testing.assert_allclose(codec.pose_from_wire(w), T, atol=1e-12)
    with pytest.raises(InputShapeError):
        codec.wire_from_pose(np.eye(3))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(InputValueError, match="proper rotation"):
        codec.wire_from_pose(bad)


def test_exact_command_bytes():
    q = [0.1, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]
    assert codec.encode_joint_target(q) == b"jp_0.1_0.0_0.0_-1.5_0.0_1.5_0.0_\n"
    assert codec.encode_joint_target(q, "measured_torques").startswith(b"jpMT_0.1_")
    assert codec.encode_joint_target(q, "force").startswith(b"jpEEfFrelEEF_0.1_")  # not DcSeCarEEfFrelEEF_
    assert codec.encode_joint_target(q, "none").startswith(b"jf_")
    assert codec.encode_rel_vel(0.1) == b"jRelVel_0.1_\n"
    assert codec.encode_cart_speed(0.03) == b"jRelVel_30.0_\n"
    assert codec.encode_offset([0, 0, 0.01]) == b"cArtixanPosition_0.0_0.0_10.0_0.0_0.0_0.0_\n"
    T = codec.pose_from_wire([500, 0, 600, math.pi, 0, math.pi])
    line = codec.encode_ptp_frame(T)
    assert line.startswith(b"cArtixanPosition_500.0_0.0_600.0_") and line.endswith(b"_\n")
    assert codec.encode_ptp_frame(T, "Circ1").startswith(b"cArtixanPositionCirc1_")
    assert codec.encode_cartesian_target(T, "joints").startswith(b"DcSeCarJP_500.0_")
    tool = codec.pose_from_wire([50, 25, 0, 0, 0, 0.5])
    assert codec.encode_tool(tool) == b"TFtrans_50.0_25.0_0.0_0.0_0.0_0.5\n"
    assert (
        codec.encode_impedance(1.0, [0, 0, 0], 900, 80, 50)
        == b"startSmartImpedneceJoints_1.0_0.0_0.0_0.0_900.0_80.0_50.0_\n"
    )
    assert codec.encode_precise_hand_guiding(1, 1.5, [0, 0, 0.1]) == b"preciseHandGuiding1_-1.5_0.0_0.0_0.1\n"
    assert (
        codec.encode_torque_conditions("inJS", [(1, -5, 5), (7, -2.5, 2.5)])
        == b"doPTP!inJS_0.0_-5.0_5.0_6.0_-2.5_2.5_\n"
    )
    assert codec.encode_joint_velocities([0.1] * 7, "pose").startswith(b"velJDCEEfP_0.1_")
    assert codec.encode_get_pin(10) == b"getPin10\n"
    assert codec.encode_set_output(11, True) == b"pin11on\n" and codec.encode_set_output("blue", False) == b"blueOff\n"
    assert codec.DO_PTP_CIRCLE == b"doPTPinCSCircle1_\n"


def test_encoders_refuse_bad_values():
    with pytest.raises(NonFiniteError):
        codec.encode_joint_target([0, 0, 0, float("nan"), 0, 0, 0])
    with pytest.raises(InputShapeError):
        codec.encode_joint_target([0] * 6)
    with pytest.raises(InputShapeError):
        codec.encode_torque_conditions("inJS", [(1, -1)])
    with pytest.raises(InputValueError, match=r"joint must be 1\.\.7"):
        codec.encode_torque_conditions("inJS", [(0, -1, 1)])
    with pytest.raises(InputValueError, match="needs min < max"):
        codec.encode_torque_conditions("inJS", [(1, 1, -1)])
    with pytest.raises(InputValueError, match="flange inputs"):
        codec.encode_get_pin(5)
    with pytest.raises(InputValueError, match="sets outputs"):
        codec.encode_set_output(3, True)
    with pytest.raises(InputValueError, match="feedback must be one of"):
        codec.encode_joint_target([0] * 7, "torques")
    with pytest.raises(InputValueError, match="variant is 1"):
        codec.encode_precise_hand_guiding(3, 1.0, [0, 0, 0])


def test_reply_parsing():
    assert codec.reply_kind("done") == "done" and codec.reply_kind("nak") == "nak"
    assert codec.reply_kind("interrupted") == "interrupted" and codec.reply_kind("1") == "pin"
    np.testing.assert_array_equal(
        codec.parse_values("0.0_-1.5707963267948966_1.2345E-4_", 3), [0.0, -1.5707963267948966, 1.2345e-4]
    )
    T = codec.parse_pose_reply("500.0_0.0_600.0_3.141592653589793_0.0_3.141592653589793_")
    np.testing.assert_allclose(T[:3, 3], (0.5, 0.0, 0.6))
    assert codec.parse_pin_reply("1") is True and codec.parse_pin_reply("0") is False
    for bad, n in (("done", 7), ("1.0_2.0_", 3), ("1.0_x_3.0_", 3), ("NaN_1.0_2.0_", 3)):
        with pytest.raises(KstReplyError):
            codec.parse_values(bad, n)
    with pytest.raises(KstReplyError):
        codec.parse_pin_reply("2")
    assert codec.format_values([0.0, 1.5]) == "0.0_1.5_"


def test_parse_command_classifies_like_the_server():
    c = codec.parse_command("jp_0.1_0_0_0_0_0_0_")
    assert (c.name, c.thread, c.values) == ("jp", "B", (0.1, 0, 0, 0, 0, 0, 0))
    assert codec.parse_command("jp__0.1___0_0_0_0_0_0").values[0] == 0.1  # consecutive _ collapse
    assert codec.parse_command("Eef_pos").thread == "M"
    assert codec.parse_command("Eef_pos ").name == "Eef_pos"
    assert codec.parse_command("doPTPinCSCircle1_").name == "doPTPinCSCircle1"
    assert codec.parse_command("doPTP!inJS_0_-1_1_").values == (0, -1, 1)
    assert codec.parse_command("endNow").name == "end"
    assert codec.parse_command("startSmartImpedanceJoints_1_0_0_0_900_80_50_").thread == "M"
    for bad in (
        "hello",
        "jp_1_2_3",
        "jp_0_0_0_nan_0_0_0_",
        "jp_0_0_0_NaN_0_0_0_",
        "jRelVel_1,5_",
        "getJointsPositions_1",
    ):
        with pytest.raises(ProtocolError):
            codec.parse_command(bad)
