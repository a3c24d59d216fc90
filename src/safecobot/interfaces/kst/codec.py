"""The KST wire format as pure functions: numbers, units, commands and replies (no sockets).

The KUKA Sunrise Toolbox speaks ASCII lines (the KST 1.7 LTS server and the iiwaPy3 client; sources
in docs/kst.md). This module is the only place where its units exist: Cartesian positions in
**mm** and orientations as KUKA **A-B-C** angles (intrinsic Z-Y'-X'': A about z, B about the new y,
C about the newest x, rad). Everything above it works in SI units with 4x4 homogeneous poses (m).

* numbers: :func:`java_double` prints a float as Java's ``Double.toString`` does (what the server
  sends); :func:`parse_java_double` accepts exactly what ``Double.parseDouble`` accepts (what the
  server reads); the client sends :func:`java_double` text, which round-trips bit-exactly.
* conversions: :func:`abc_from_matrix`, :func:`matrix_from_abc`, :func:`wire_from_pose`,
  :func:`pose_from_wire`.
* commands: ``encode_*`` return one complete line (bytes, ``\\n``-terminated).
* replies: :func:`reply_kind`, :func:`parse_values`, :func:`parse_joint_reply`, ...
* the server's side: :func:`parse_command` classifies a received line into a :class:`Command`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from decimal import Decimal

import numpy as np

from ...errors import InputShapeError, InputTypeError, InputValueError, KstReplyError, NonFiniteError, ProtocolError

#: TCP port of the KST server (hard-coded in every server and client).
DEFAULT_PORT = 30001
#: Robot IP of every KST example.
DEFAULT_ROBOT_IP = "172.31.1.147"
#: Acknowledge / refusal / interrupted-motion replies (without the line end).
ACK, NAK, INTERRUPTED = "done", "nak", "interrupted"
MM_PER_M = 1000.0

# ----------------------------------------------------------------------------- numbers
_JAVA_DOUBLE = re.compile(r"[+-]?(NaN|Infinity|((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?)[fFdD]?)")


def java_double(x: float) -> str:
    """``x`` as Java's ``Double.toString`` prints it (shortest digits that round-trip).

    Decimal notation with at least one fraction digit for 1e-3 <= |x| < 1e7 (``0.0``, ``-1.5``,
    ``3.141592653589793``), else ``d.dddE±n`` (``1.2345E-4``, ``1.0E7``); ``NaN``, ``Infinity``,
    ``-Infinity``; ``-0.0`` keeps its sign.
    """
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Infinity" if x > 0 else "-Infinity"
    a = abs(x)
    if 1e-3 <= a < 1e7 or a == 0.0:
        return repr(x)  # Python's shortest repr is fixed-point here, with ".0" for integers: Java's text
    sign = "-" if x < 0 else ""
    _, digits, exponent = Decimal(repr(a)).as_tuple()
    exp = int(exponent)  # a finite number: never the "n"/"N"/"F" of NaN or infinity
    ds = "".join(map(str, digits)).rstrip("0") or "0"
    e10 = len(digits) + exp - 1  # exponent of the leading digit
    return f"{sign}{ds[0]}.{ds[1:] or '0'}E{e10}"


def parse_java_double(token: str) -> float:
    """A number as Java's ``Double.parseDouble`` reads it (may be NaN or infinite).

    Accepts ``1e-05``, ``1E+16``, ``+1.0``, ``.5``, ``2.``, ``1.0d``, ``NaN``, ``Infinity``
    (surrounding blanks are trimmed, as Java does); rejects ``nan``, ``inf``, ``1,5``, ``0x..``
    (hex floats are legal Java but no KST client sends them) and the empty string.

    Raises
    ------
    ProtocolError
        If ``token`` is not such a number.
    """
    if not isinstance(token, str):
        raise InputTypeError(f"a number token must be str, got {type(token).__name__}")
    t = token.strip(" \t\r\n\x0b\x0c\x00")
    if not _JAVA_DOUBLE.fullmatch(t):
        shown = t if len(t) <= 40 else t[:40] + "..."
        raise ProtocolError(
            f"{shown!r} is not a number in Java's Double.parseDouble syntax "
            "(e.g. 0.5, -1.5E-3, 1e-05; not nan, inf or 1,5)"
        )
    if t[-1] in "fFdD" and not t.endswith("Infinity"):
        t = t[:-1]
    return float(t.replace("Infinity", "inf"))


# ----------------------------------------------------------------------------- units and frames
def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def matrix_from_abc(a: float, b: float, c: float) -> np.ndarray:
    """Rotation matrix (3, 3) of KUKA angles: ``Rz(A) @ Ry(B) @ Rx(C)`` (intrinsic Z-Y'-X'') [rad]."""
    return _rot(2, a) @ _rot(1, b) @ _rot(0, c)


def abc_from_matrix(R) -> np.ndarray:
    """KUKA angles (A, B, C) [rad] of a rotation matrix, B in [-pi/2, pi/2], A and C in (-pi, pi].

    At the gimbal lock (|B| = pi/2) C is set to 0 and A carries the whole rotation about z.
    C is taken from the second row of Rz(-A) R = Ry(B) Rx(C), which is (0, cos C, -sin C) for any B:
    near the lock A is poorly determined, and C computed this way absorbs A's error, so the angles
    always reproduce R to rounding.
    """
    R = np.asarray(R, dtype=float)
    cb = math.hypot(R[0, 0], R[1, 0])
    b = math.atan2(-R[2, 0], cb)
    if cb > 1e-12:
        a = math.atan2(R[1, 0], R[0, 0])
        sa, ca = math.sin(a), math.cos(a)
        c = math.atan2(sa * R[0, 2] - ca * R[1, 2], ca * R[1, 1] - sa * R[0, 1])
    else:
        a, c = math.atan2(-R[0, 1], R[1, 1]), 0.0
    return np.array([a, b, c]) + 0.0  # no -0.0 on the wire


def _pose(T, what: str) -> np.ndarray:
    try:
        T = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise InputTypeError(f"{what} must be a numeric 4x4 homogeneous transform") from None
    if T.shape != (4, 4):
        raise InputShapeError(f"{what} must be a 4x4 homogeneous transform (m), got shape {T.shape}")
    if not np.isfinite(T).all():
        raise NonFiniteError(f"{what} holds NaN or infinity")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0 or not np.allclose(T[3], (0, 0, 0, 1)):
        raise InputValueError(
            f"{what} must be a homogeneous transform with a proper rotation (orthonormal, "
            "det +1) and last row (0, 0, 0, 1)"
        )
    return T


def wire_from_pose(T) -> np.ndarray:
    """(x, y, z [mm], A, B, C [rad]) of a pose (4, 4) [m]."""
    T = _pose(T, "pose")
    return np.concatenate([T[:3, 3] * MM_PER_M, abc_from_matrix(T[:3, :3])])


def pose_from_wire(values) -> np.ndarray:
    """Pose (4, 4) [m] of wire values (x, y, z [mm], A, B, C [rad])."""
    v = np.asarray(values, dtype=float)
    if v.shape != (6,):
        raise InputShapeError(f"a wire pose has 6 values (x, y, z mm, A, B, C rad), got shape {v.shape}")
    if not np.isfinite(v).all():
        raise NonFiniteError("a wire pose holds NaN or infinity")
    T = np.eye(4)
    T[:3, :3] = matrix_from_abc(*v[3:])
    T[:3, 3] = v[:3] / MM_PER_M
    return T


# ----------------------------------------------------------------------------- commands (client -> server)
def _finite(values, what: str, n: int | None = None) -> np.ndarray:
    try:
        v = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputTypeError(f"{what} must be numbers") from None
    if n is not None and v.size != n:
        raise InputShapeError(f"{what} needs {n} values, got {v.size}")
    if not np.isfinite(v).all():
        raise NonFiniteError(f"{what} holds NaN or infinity (value {int(np.flatnonzero(~np.isfinite(v))[0]) + 1})")
    return v


def encode(name: str, values=(), trailing: bool = True) -> bytes:
    """One command line: ``name_v1_v2_..._\\n`` (``name\\n`` without values; no final ``_`` if not trailing)."""
    v = _finite(values, name)
    if not v.size:
        return (name + "\n").encode("ascii")
    body = "_".join(java_double(x) for x in v)
    return f"{name}_{body}{'_' if trailing else ''}\n".encode("ascii")


#: Joint-target prefixes by feedback (the server's DirectServo commands): the reply each one gets.
JOINT_PREFIX = {
    "ack": "jp",
    "external_torques": "jpExT",
    "measured_torques": "jpMT",
    "pose": "jpEEfP",
    "joints": "jpJP",
    "force": "jpEEfFrelEEF",
    "none": "jf",
}
#: Cartesian-target prefixes by feedback; "ack" uses ``DcSeCarJP`` (the server has no acknowledged plain
#: variant: ``DcSeCarW_`` is unhandled and ``DcSeCar_`` is never answered) and drops the joints.
CARTESIAN_PREFIX = {
    "ack": "DcSeCarJP",
    "external_torques": "DcSeCarExT",
    "measured_torques": "DcSeCarMT",
    "pose": "DcSeCarEEfP",
    "joints": "DcSeCarJP",
    "force": "DcSeCarEEfFrelEEF",
    "none": "DcSeCar",
}
#: Joint-velocity prefixes by feedback (the server has no force variant in velocity mode).
VELOCITY_PREFIX = {
    "ack": "velJDC",
    "external_torques": "velJDCExT",
    "measured_torques": "velJDCMT",
    "pose": "velJDCEEfP",
    "joints": "velJDCJP",
}
#: Values in the reply of each feedback kind (None: ``done``; 0: no reply at all).
FEEDBACK_SIZE = {
    "ack": None,
    "external_torques": 7,
    "measured_torques": 7,
    "pose": 6,
    "joints": 7,
    "force": 3,
    "none": 0,
}


def encode_joint_target(q, feedback: str = "ack") -> bytes:
    """``jp_``/``jpExT_``/``jpMT_``/``jpEEfP_``/``jpJP_``/``jpEEfFrelEEF_``/``jf_`` + 7 joint values [rad]."""
    if feedback not in JOINT_PREFIX:
        raise InputValueError(f"feedback must be one of {sorted(JOINT_PREFIX)}, got {feedback!r}")
    return encode(JOINT_PREFIX[feedback], _finite(q, "joint target", 7))


def encode_cartesian_target(T, feedback: str = "ack") -> bytes:
    """``DcSeCar*_`` + x, y, z [mm], A, B, C [rad] of a pose (4, 4) [m] (DirectServo Cartesian)."""
    if feedback not in CARTESIAN_PREFIX:
        raise InputValueError(f"feedback must be one of {sorted(CARTESIAN_PREFIX)}, got {feedback!r}")
    return encode(CARTESIAN_PREFIX[feedback], wire_from_pose(T))


def encode_joint_velocities(qd, feedback: str = "ack") -> bytes:
    """``velJDC*_`` + 7 joint velocities [rad/s]."""
    if feedback not in VELOCITY_PREFIX:
        raise InputValueError(f"feedback must be one of {sorted(VELOCITY_PREFIX)} in velocity mode, got {feedback!r}")
    return encode(VELOCITY_PREFIX[feedback], _finite(qd, "joint velocities", 7))


def encode_ptp_frame(T, which: str = "") -> bytes:
    """``cArtixanPosition{,Circ1,Circ2}_`` + pose (mm, rad): a lin target, a circle's via or end frame."""
    if which not in ("", "Circ1", "Circ2"):
        raise InputValueError(f"which must be '', 'Circ1' or 'Circ2', got {which!r}")
    return encode("cArtixanPosition" + which, wire_from_pose(T))


def encode_offset(d) -> bytes:
    """``cArtixanPosition_dx_dy_dz_0_0_0_`` of an offset (3,) [m] (relative lines)."""
    return encode("cArtixanPosition", np.concatenate([_finite(d, "offset", 3) * MM_PER_M, np.zeros(3)]))


def encode_rel_vel(v: float) -> bytes:
    """``jRelVel_<v>_``: relative joint speed (0..1] for joint PTP, or Cartesian speed in mm/s."""
    return encode("jRelVel", [v])


def encode_cart_speed(speed: float) -> bytes:
    """``jRelVel_<mm/s>_`` of a Cartesian speed [m/s]."""
    return encode("jRelVel", [float(speed) * MM_PER_M])


def encode_tool(T) -> bytes:
    """``TFtrans_x_y_z_a_b_c`` (mm, rad; no final ``_``, as the clients send it) of flange -> TCP (4, 4) [m]."""
    return encode("TFtrans", wire_from_pose(T), trailing=False)


def encode_torque_conditions(trigger: str, conditions) -> bytes:
    """``doPTP!<trigger>_<i>_<min>_<max>...`` of (joint 1..7, min [N m], max [N m]) triples; the
    index goes 0-based on the wire (as MATLAB sends it)."""
    vals = []
    for c in conditions:
        if len(c) != 3:
            raise InputShapeError(f"a torque condition is (joint 1..7, min N m, max N m), got {c!r}")
        j, lo, hi = c
        if isinstance(j, bool) or int(j) != j or not 1 <= int(j) <= 7:
            raise InputValueError(f"torque condition joint must be 1..7, got {j!r}")
        lo, hi = _finite([lo, hi], "torque condition")
        if not lo < hi:
            raise InputValueError(f"torque condition of joint {int(j)} needs min < max, got [{lo}, {hi}] N m")
        vals += [int(j) - 1, lo, hi]
    return encode("doPTP!" + trigger, vals)


def encode_impedance(mass: float, com, c_trans: float, c_rot: float, c_null: float) -> bytes:
    """``startSmartImpedneceJoints_`` (the server's spelling) of tool mass [kg], COM (3,) [m, flange frame]
    and stiffnesses [N/m, N m/rad, null space]; the COM goes as mm."""
    com = _finite(com, "tool centre of mass", 3) * MM_PER_M
    return encode("startSmartImpedneceJoints", [mass, *com, c_trans, c_rot, c_null])


def encode_precise_hand_guiding(variant: int, weight_n: float, com) -> bytes:
    """``preciseHandGuiding{1,2}_<-weight N>_<cx>_<cy>_<cz>`` (COM in m; 1 = 7 R800, 2 = 14 R820)."""
    if variant not in (1, 2):
        raise InputValueError(f"precise hand-guiding variant is 1 (7 R800) or 2 (14 R820), got {variant!r}")
    com = _finite(com, "tool centre of mass", 3)
    return encode(f"preciseHandGuiding{variant}", [-float(weight_n), *com], trailing=False)


def line(text: str) -> bytes:
    """A plain command without values (``getJointsPositions``, ``doPTPinJS``, ``blueOn``, ...)."""
    return (text + "\n").encode("ascii")


GET_JOINTS = line("getJointsPositions")
EEF_POS, EEF_FORCE, EEF_MOMENT = line("Eef_pos"), line("Eef_force"), line("Eef_moment")
TORQUES_EXT, TORQUES_MEASURED = line("Torques_ext_J"), line("Torques_m_J")
END = line("end")
START_SERVO_JOINTS, START_SERVO_CARTESIAN = line("startDirectServoJoints"), line("stDcEEf_")
START_VELOCITY, STOP_SERVO = line("stVelDcJoint_"), line("stopDirectServoJoints")
HAND_GUIDING = line("handGuiding")
#: PTP triggers (the server's blocking motions, each answered twice).
DO_PTP_JOINTS, DO_PTP_LINE = line("doPTPinJS"), line("doPTPinCS")
DO_PTP_REL_BASE, DO_PTP_REL_TOOL = line("doPTPinCSRelBase"), line("doPTPinCSRelEEF")
DO_PTP_CIRCLE = line("doPTPinCSCircle1_")
#: Flange inputs the server knows.
INPUT_PINS = (3, 4, 10, 13, 16)
#: Flange outputs the server knows (``pin<n>on`` / ``pin<n>off``, lowercase).
OUTPUT_PINS = (1, 2, 11, 12)


def encode_get_pin(pin: int) -> bytes:
    """``getPin<n>`` for an input of :data:`INPUT_PINS`."""
    if pin not in INPUT_PINS:
        raise InputValueError(f"the KST server reads flange inputs {INPUT_PINS}, got {pin!r}")
    return line(f"getPin{pin}")


def encode_set_output(output, on: bool) -> bytes:
    """``blueOn``/``blueOff`` (output "blue") or ``pin<n>on``/``pin<n>off`` for :data:`OUTPUT_PINS`."""
    if output == "blue":
        return line("blueOn" if on else "blueOff")
    if output not in OUTPUT_PINS:
        raise InputValueError(f"the KST server sets outputs 'blue' and pins {OUTPUT_PINS}, got {output!r}")
    return line(f"pin{output}{'on' if on else 'off'}")


# ----------------------------------------------------------------------------- replies (server -> client)
def reply_kind(reply: str) -> str:
    """``"done"``, ``"nak"``, ``"interrupted"``, ``"values"`` (a ``v_v_..._`` vector), ``"pin"`` (``0``/``1``)
    or ``"other"`` of one reply line (without its line end)."""
    r = reply.strip()
    if r in (ACK, NAK, INTERRUPTED):
        return r
    if r in ("0", "1"):
        return "pin"
    if "_" in r:
        return "values"
    return "other"


def parse_values(reply: str, n: int | None = None) -> np.ndarray:
    """The numbers of a ``v1_v2_..._`` reply (n of them when given); never NaN.

    Raises
    ------
    KstReplyError
        If the reply is a word (``done``/``nak``...), has another count, a token that is not a
        number, or NaN/infinity (which Java prints for a failed measurement).
    """
    r = reply.strip()
    if reply_kind(r) in (ACK, NAK, INTERRUPTED):
        raise KstReplyError(f"expected {n or 'some'} numbers, got the reply {r!r}")
    tokens = [t for t in r.split("_") if t]
    try:
        v = np.array([parse_java_double(t) for t in tokens])
    except ProtocolError as exc:
        raise KstReplyError(f"reply {r[:80]!r} holds a token that is not a number: {exc}") from None
    if n is not None and v.size != n:
        raise KstReplyError(f"expected {n} numbers, got {v.size} in reply {r[:80]!r}")
    if not np.isfinite(v).all():
        raise KstReplyError(f"reply {r[:80]!r} holds NaN or infinity")
    return v


def parse_joint_reply(reply: str, n: int = 7) -> np.ndarray:
    """Joint positions [rad] or torques [N m] (n,) of a vector reply."""
    return parse_values(reply, n)


def parse_pose_reply(reply: str) -> np.ndarray:
    """Pose (4, 4) [m] of an ``x_y_z_A_B_C_`` reply (mm, rad)."""
    return pose_from_wire(parse_values(reply, 6))


def parse_pin_reply(reply: str) -> bool:
    """State of a flange input from a ``getPin*`` reply (``1`` / ``0``)."""
    r = reply.strip()
    if r not in ("0", "1"):
        raise KstReplyError(f"expected a pin state 0 or 1, got {r[:80]!r}")
    return r == "1"


def format_values(values) -> str:
    """Server side: ``v1_v2_..._`` in Java number format (every value followed by ``_``), no line end."""
    return "".join(java_double(x) + "_" for x in np.asarray(values, dtype=float).reshape(-1))


def format_pose(T) -> str:
    """Server side: ``x_y_z_A_B_C_`` (mm, rad) of a pose (4, 4) [m]."""
    return format_values(wire_from_pose(T))


# ----------------------------------------------------------------------------- server side: classify a line
#: Commands answered by the server's BackgroundTask (also during motions) and by its main thread
#: (only when idle; the server's thread split, docs/kst.md). Lines that are matched whole rather
#: than by their first token:
WHOLE_LINE = {"Eef_pos", "Eef_force", "Eef_moment", "Torques_ext_J", "Torques_m_J"}
#: name -> (thread "B"/"M", number of values or None for "any").
COMMANDS: dict[str, tuple[str, int | None]] = {
    **dict.fromkeys(("jp", "jpExT", "jpMT", "jpEEfP", "jpJP", "jpEEfFrelEEF", "jf"), ("B", 7)),
    **dict.fromkeys(("velJDC", "velJDCExT", "velJDCMT", "velJDCEEfP", "velJDCJP"), ("B", 7)),
    **dict.fromkeys(("cArtixanPosition", "cArtixanPositionCirc1", "cArtixanPositionCirc2"), ("B", 6)),
    **dict.fromkeys(
        ("DcSeCar", "DcSeCarExT", "DcSeCarMT", "DcSeCarEEfP", "DcSeCarJP", "DcSeCarEEfFrelEEF", "DcSeCarW"), ("B", 6)
    ),
    "stopDirectServoJoints": ("B", 0),
    "getJointsPositions": ("B", 0),
    "end": ("B", None),
    "blueOn": ("B", 0),
    "blueOff": ("B", 0),
    **{f"pin{p}{s}": ("B", 0) for p in OUTPUT_PINS for s in ("on", "off")},
    **{f"getPin{p}": ("B", 0) for p in INPUT_PINS},
    "TFtrans": ("M", None),
    "startDirectServoJoints": ("M", 0),
    "stDcEEf": ("M", 0),
    "stVelDcJoint": ("M", 0),
    "startSmartImpedneceJoints": ("M", None),
    "startSmartImpedanceJoints": ("M", None),
    "handGuiding": ("M", 0),
    "preciseHandGuiding1": ("M", 4),
    "preciseHandGuiding2": ("M", 4),
    "doPTPinJS": ("M", 0),
    "doPTPinCS": ("M", 0),
    "doPTPinCSRelBase": ("M", 0),
    "doPTPinCSRelEEF": ("M", 0),
    "doPTPinCSCircle1": ("M", 0),
    "doPTP!inJS": ("M", None),
    "doPTP!inCS": ("M", None),
    "doPTP!inCSRelBase": ("M", None),
    "doPTP!CSCircle1": ("M", None),
    "doPTP!inCSCircle1": ("M", None),
    "jRelVel": ("M", 1),
    **dict.fromkeys(WHOLE_LINE, ("M", 0)),
}


@dataclass(frozen=True)
class Command:
    """One received command line, classified.

    Attributes
    ----------
    name : str
        Canonical name (the first ``_`` token, or the whole line for ``Eef_pos`` etc.).
    thread : str
        ``"B"`` (BackgroundTask: answered at once, also during motions) or ``"M"`` (main thread).
    values : tuple of float
        The numbers after the name (finite; NaN/infinity are refused).
    text : str
        The line as received (without its line end), for logs.
    """

    name: str
    thread: str
    values: tuple
    text: str


def parse_command(text: str) -> Command:
    """Classify one received line (without its line end) as the KST server would, strictly.

    Tokens are split on ``_`` with consecutive ``_`` collapsed (``StringTokenizer``); the first is
    the command name, matched exactly (``end`` also by prefix, as the server does), the rest are
    numbers in Java syntax.

    Raises
    ------
    ProtocolError
        For an unknown command, a value that is not a number, NaN or infinity, or the wrong number
        of values. (The real server ignores the first and dies or goes deaf on the others.)
    """
    stripped = text.strip()
    if stripped in WHOLE_LINE:
        return Command(stripped, "M", (), text)
    tokens = [t for t in stripped.split("_") if t]
    if not tokens:
        raise ProtocolError("blank command")
    name = tokens[0]
    if name not in COMMANDS and name.startswith("end"):
        name = "end"
    if name not in COMMANDS:
        shown = name if len(name) <= 40 else name[:40] + "..."
        raise ProtocolError(f"unknown command {shown!r}")
    thread, count = COMMANDS[name]
    if name == "end":
        return Command("end", thread, (), text)
    values = []
    for i, tok in enumerate(tokens[1:]):
        v = parse_java_double(tok)
        if not math.isfinite(v):
            raise ProtocolError(f"{name}: value {i + 1} is {tok!r}; only finite numbers are accepted")
        values.append(v)
    if count is not None and len(values) != count:
        raise ProtocolError(f"{name} takes {count} values, got {len(values)}")
    return Command(name, thread, tuple(values), text)


__all__ = [
    "DEFAULT_PORT",
    "DEFAULT_ROBOT_IP",
    "ACK",
    "NAK",
    "INTERRUPTED",
    "MM_PER_M",
    "java_double",
    "parse_java_double",
    "matrix_from_abc",
    "abc_from_matrix",
    "wire_from_pose",
    "pose_from_wire",
    "encode",
    "encode_joint_target",
    "encode_cartesian_target",
    "encode_joint_velocities",
    "encode_ptp_frame",
    "encode_offset",
    "encode_rel_vel",
    "encode_cart_speed",
    "encode_tool",
    "encode_torque_conditions",
    "encode_impedance",
    "encode_precise_hand_guiding",
    "encode_get_pin",
    "encode_set_output",
    "line",
    "JOINT_PREFIX",
    "CARTESIAN_PREFIX",
    "VELOCITY_PREFIX",
    "FEEDBACK_SIZE",
    "INPUT_PINS",
    "OUTPUT_PINS",
    "reply_kind",
    "parse_values",
    "parse_joint_reply",
    "parse_pose_reply",
    "parse_pin_reply",
    "format_values",
    "format_pose",
    "Command",
    "parse_command",
    "COMMANDS",
    "WHOLE_LINE",
]
