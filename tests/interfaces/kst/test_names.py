"""The KST and iiwaPy3 names of KstClient: the alias table the client had when its names were attached
with ``setattr`` at import (restated here from that code), compared with the statically declared ones.

* every old name exists, is declared in the body of :class:`KstNames` (no ``setattr`` anywhere), and
  ``KST_NAMES`` lists exactly the old names;
* a plain alias is the very function of its Pythonic method;
* a name that binds an argument sends the same requests and returns the same values as the old
  implementation (each restated below as a lambda on the Pythonic methods), on a scripted peer;
* the ``gen_*`` names are :mod:`~safecobot.interfaces.kst.general`'s functions on the client's model;
* mypy sees every name with its signature.
"""

from __future__ import annotations

import ast
import inspect
import math
from pathlib import Path

import numpy as np
import pytest
from kst_helpers import ScriptedPeer

from safecobot import robots
from safecobot.interfaces import kst
from safecobot.interfaces.kst import KST_NAMES, KstClient, general
from safecobot.interfaces.kst.motions import HOME_POSITION, TRANSPORT_POSITION
from safecobot.interfaces.kst.names import KstNames

#: name -> the Pythonic method it was ``setattr`` to (the same function object).
OLD_DIRECT = {
    "directKinematics": "gen_DirectKinematics",
    "eventFunctionAtDoubleHit": "event_at_double_hit",
    "gen_partialJacobean": "gen_partialJacobian",
    "gen_partialJacobeian": "gen_partialJacobian",
    "getEEFCartesianOrientation": "tcp_rotation",
    "getEEFCartesianPosition": "tcp_position",
    "getEEFCartizianOrientation": "tcp_rotation",
    "getEEFCartizianPosition": "tcp_position",
    "getEEFOrientationQuat": "tcp_quaternion_wxyz",
    "getEEFOrientationR": "tcp_rotation",
    "getEEFPos": "tcp_pose",
    "getEEF_Force": "tcp_force",
    "getEEF_Moment": "tcp_moment",
    "getExternalTorqueAtJoint": "external_torque_at_joint",
    "getJointsExternalTorques": "external_torques",
    "getJointsMeasuredTorques": "measured_torques",
    "getJointsPos": "joint_positions",
    "getMeasuredTorqueAtJoint": "measured_torque_at_joint",
    "movePTPArc_AC": "move_arc",
    "movePTPCirc1OrientationInterpolation": "move_circle",
    "movePTPCirc1OrintationInter": "move_circle",
    "movePTPHomeJointSpace": "move_home",
    "movePTPJointSpace": "move_joints",
    "movePTPLineEEF": "move_line",
    "movePTPTransportPositionJointSpace": "move_transport",
    "movePTP_ConditionalTorque_Arc_AC": "move_arc_conditional",
    "movePTP_ConditionalTorque_Circ1OrientationInterpolation": "move_circle_conditional",
    "movePTP_ConditionalTorque_JointSpace": "move_joints_conditional",
    "movePTP_ConditionalTorque_LineEEF": "move_line_conditional",
    "movePTP_ConditionalTorque_LineEefRelBase": "move_line_relative_conditional",
    "moveWaitForDTWhenInterrupted": "move_line_wait_double_hit",
    "netEstablishConnection": "connect",
    "netTurnOffServer": "close",
    "net_establishConnection": "connect",
    "net_pingIIWA": "ping",
    "net_turnOffServer": "close",
    "net_updateDelay": "update_delay",
    "nonBlocking_isGoalReached": "is_goal_reached",
    "performEventFunctionAtDoubleHit": "wait_double_hit",
    "preciseHandGuiding": "start_precise_hand_guiding",
    "realTime_moveOnPathInJointSpace": "stream_joint_path",
    "realTime_startDirectServoCartesian": "start_cartesian_servo",
    "realTime_startDirectServoJoints": "start_joint_servo",
    "realTime_startImpedanceJoints": "start_impedance",
    "realTime_startVelControlJoints": "start_velocity_control",
    "realTime_stopDirectServoCartesian": "stop_servo",
    "realTime_stopDirectServoJoints": "stop_servo",
    "realTime_stopImpedanceJoints": "stop_servo",
    "realTime_stopVelControlJoints": "stop_servo",
    "sendEEfPosition": "send_pose",
    "sendJointsPositions": "send_joint_positions",
    "sendJointsVelocities": "send_joint_velocities",
    "startHandGuiding": "start_hand_guiding",
    "startPreciseHandGuiding": "start_precise_hand_guiding",
}


def _nb(target):  # the old ``_nb``: the target with wait=False
    return lambda c, *a, **k: getattr(c, target)(*a, **k, wait=False)


def _plane(target, plane, nonblocking=False):  # the old ``_plane``
    def f(c, theta, centre, *a, **k):
        if nonblocking:
            k["wait"] = False
        return getattr(c, target)(plane, theta, centre, *a, **k)

    return f


def _fb(target, feedback):  # the old ``_fb``
    return lambda c, x: getattr(c, target)(x, feedback=feedback)


#: name -> the old implementation, restated on the Pythonic methods.
OLD_BOUND = {
    **{f"getPin{n}State": (lambda c, n=n: c.input_pin(n)) for n in (3, 4, 10, 13, 16)},
    **{f"movePTPArc{p}_AC": _plane("move_arc_in_plane", p.lower()) for p in ("XY", "XZ", "YZ")},
    **{f"nonBlocking_movePTPArc{p}_AC": _plane("move_arc_in_plane", p.lower(), True) for p in ("XY", "XZ", "YZ")},
    **{
        f"movePTP_ConditionalTorque_Arc{p}_AC": _plane("move_arc_in_plane_conditional", p.lower())
        for p in ("XY", "XZ", "YZ")
    },
    **{
        f"movePTPEllipse{p}": (lambda plane: lambda c, semi_axes, speed=0.05: c.move_ellipse(semi_axes, plane, speed))(
            p.lower()
        )
        for p in ("XY", "XZ", "YZ")
    },
    "movePTPLineEefRelBase": lambda c, offset, speed=0.05, wait=True: c.move_line_relative(offset, "base", speed, wait),
    "movePTPLineEefRelEef": lambda c, offset, speed=0.05, wait=True: c.move_line_relative(offset, "tool", speed, wait),
    "movePTP_ConditionalTorque_HomeJointSpace": lambda c, rel_vel, conditions: c.move_joints_conditional(
        HOME_POSITION, rel_vel, conditions
    ),
    "movePTP_ConditionalTorque_TransportPositionJointSpace": lambda c, rel_vel, conditions: c.move_joints_conditional(
        TRANSPORT_POSITION, rel_vel, conditions
    ),
    "nonBlocking_movePTPJointSpace": _nb("move_joints"),
    "nonBlocking_movePTPHomeJointSpace": _nb("move_home"),
    "nonBlocking_movePTPTransportPositionJointSpace": _nb("move_transport"),
    "nonBlocking_movePTPLineEEF": _nb("move_line"),
    "nonBlocking_movePTPArc_AC": _nb("move_arc"),
    "nonBlocking_movePTPCirc1OrientationInterpolation": _nb("move_circle"),
    **{
        name: _fb("send_joint_positions", fb)
        for name, fb in {
            "sendJointsPositionsGetMTorque": "measured_torques",
            "sendJointsPositionsMTorque": "measured_torques",
            "sendJointsPositionsGetExTorque": "external_torques",
            "sendJointsPositionsExTorque": "external_torques",
            "sendJointsPositionsGetActualJpos": "joints",
            "sendJointsPositionsGetActualEEFpos": "pose",
            "sendJointsPositionsGetEEF_Force_rel_EEF": "force",
        }.items()
    },
    **{
        name: _fb("send_pose", fb)
        for name, fb in {
            "sendEEfPositionGetMTorque": "measured_torques",
            "sendEEfPositionMTorque": "measured_torques",
            "sendEEfPositionGetExTorque": "external_torques",
            "sendEEfPositionExTorque": "external_torques",
            "sendEEfPositionGetActualJpos": "joints",
            "sendEEfPositionGetActualEEFpos": "pose",
            "sendEEfPositionGetEEF_Force_rel_EEF": "force",
        }.items()
    },
    **{
        name: _fb("send_joint_velocities", fb)
        for name, fb in {
            "sendJointsVelocitiesExTorques": "external_torques",
            "sendJointsVelocitiesMTorques": "measured_torques",
            "sendJointsVelocitiesGetActualJpos": "joints",
            "sendJointsVelocitiesGetActualEEfPos": "pose",
        }.items()
    },
    **{
        f"set{'Blue' if o == 'blue' else f'Pin{o}'}{state}": (lambda c, o=o, on=on: c.set_output(o, on))
        for o in ("blue", 1, 2, 11, 12)
        for state, on in (("On", True), ("Off", False))
    },
}

#: The general-purpose methods the old class defined itself.
OLD_GEN = (
    "gen_DirectKinematics",
    "gen_partialJacobian",
    "gen_InverseKinematics",
    "gen_MassMatrix",
    "gen_CoriolisMatrix",
    "gen_CentrifugalMatrix",
    "gen_GravityVector",
    "gen_InverseDynamics",
    "gen_DirectDynamics",
    "gen_NullSpaceMatrix",
)
OLD_NAMES = set(OLD_DIRECT) | set(OLD_BOUND) | set(OLD_GEN)


def test_every_old_name_is_declared_statically_and_listed():
    assert len(OLD_DIRECT) == 54 and len(OLD_BOUND) == 55 and len(OLD_NAMES) == 119
    assert tuple(sorted(OLD_NAMES)) == KST_NAMES
    tree = ast.parse(Path(inspect.getsourcefile(KstNames)).read_text())
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "KstNames"]
    declared = {n.name for n in cls.body if isinstance(n, ast.FunctionDef)}
    declared |= {t.id for n in cls.body if isinstance(n, ast.Assign) for t in n.targets if isinstance(t, ast.Name)}
    assert declared == OLD_NAMES
    for name in OLD_NAMES:
        assert name in vars(KstNames), name
        assert inspect.isfunction(inspect.getattr_static(KstClient, name)), name
    for path in Path(kst.__file__).parent.glob("*.py"):  # nothing attaches names at import
        calls = [n for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.Call)]
        assert not [c for c in calls if isinstance(c.func, ast.Name) and c.func.id == "setattr"], path.name


def test_plain_aliases_are_the_pythonic_methods_themselves():
    for name, target in OLD_DIRECT.items():
        assert inspect.getattr_static(KstClient, name) is inspect.getattr_static(KstClient, target), name


def test_bound_names_have_explicit_signatures():
    for name in OLD_BOUND:
        params = inspect.signature(getattr(KstClient, name)).parameters.values()
        assert all(p.kind is p.POSITIONAL_OR_KEYWORD for p in params), name  # no *args, **kwargs
        assert getattr(KstClient, name).__doc__, name


def _calls(peer: ScriptedPeer) -> dict[str, tuple]:
    """Arguments for every bound name, valid against the scripted peer's pose and joints."""
    q, T = peer.q + 0.01, peer.tcp.copy()
    T1 = T.copy()
    T1[2, 3] -= 0.02
    via, end = T.copy(), T.copy()
    via[:3, 3] += (0.02, 0.02, 0.0)
    end[:3, 3] += (0.04, 0.0, 0.0)
    p = T[:3, 3]
    centres = {"XY": p[[0, 1]] + (0.03, 0.0), "XZ": p[[0, 2]] + (0.03, 0.0), "YZ": p[[1, 2]] + (0.03, 0.0)}
    cond = {1: (-300.0, 300.0)}
    out: dict[str, tuple] = {}
    for name in OLD_BOUND:
        if name.startswith("sendJointsPositions"):
            out[name] = (q,)
        elif name.startswith("sendEEfPosition"):
            out[name] = (T,)
        elif name.startswith("sendJointsVelocities"):
            out[name] = (np.full(7, 0.01),)
        elif name.startswith(("getPin", "setBlue", "setPin")):
            out[name] = ()
        elif name.startswith("movePTPEllipse"):
            out[name] = ((0.004, 0.003), 0.1)
        elif name.startswith("movePTPLineEefRel"):
            out[name] = ([0.0, 0.0, -0.01], 0.1)
        elif name.startswith("movePTP_ConditionalTorque_Arc"):
            out[name] = (math.pi / 4, centres[name[29:31]], 0.1, cond)
        elif name.startswith(("movePTPArc", "nonBlocking_movePTPArc")) and name[-5:-3] in centres:
            out[name] = (math.pi / 4, centres[name[-5:-3]], 0.1)
        elif name.startswith("movePTP_ConditionalTorque"):
            out[name] = (0.5, cond)
        elif name == "nonBlocking_movePTPJointSpace":
            out[name] = (q, 0.5)
        elif name in ("nonBlocking_movePTPHomeJointSpace", "nonBlocking_movePTPTransportPositionJointSpace"):
            out[name] = (0.5,)
        elif name == "nonBlocking_movePTPLineEEF":
            out[name] = (T1, 0.1)
        elif name == "nonBlocking_movePTPArc_AC":
            out[name] = (math.pi / 4, p + (0.0, 0.0, 0.03), (1.0, 0.0, 0.0), 0.1)
        elif name == "nonBlocking_movePTPCirc1OrientationInterpolation":
            out[name] = (via, end, 0.1)
    assert set(out) == set(OLD_BOUND)
    return out


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return a == b


@pytest.mark.sockets
def test_bound_names_send_and_return_what_the_old_implementation_did():
    peer = ScriptedPeer()
    c = KstClient(*peer.address, timeout=2.0, ack_delay=0.0)
    try:
        for name, args in _calls(peer).items():
            peer.take()
            new = getattr(c, name)(*args)
            c.wait_motion()  # a non-blocking motion's end (at once otherwise)
            sent_new = peer.take()
            old = OLD_BOUND[name](c, *args)
            c.wait_motion()
            sent_old = peer.take()
            assert sent_new == sent_old and sent_new, (name, sent_new, sent_old)
            assert _same(new, old), (name, new, old)
        assert c.timeouts == 0
    finally:
        c.close()
        peer.close()


def test_gen_names_are_the_general_functions_on_the_clients_model():
    tool = np.eye(4)
    tool[2, 3] = 0.1
    model = robots.iiwa14().with_tool(tool)
    c = KstClient(model=model, connect=False)
    q, qd, qdd = robots.HOME + 0.1, np.full(7, 0.2), np.full(7, -0.3)
    for name, args in (
        ("gen_DirectKinematics", (q,)),
        ("gen_partialJacobian", (q, 4, [0.0, 0.0, 0.1])),
        ("gen_MassMatrix", (q,)),
        ("gen_CoriolisMatrix", (q, qd)),
        ("gen_CentrifugalMatrix", (q,)),
        ("gen_GravityVector", (q,)),
        ("gen_InverseDynamics", (q, qd, qdd)),
        ("gen_DirectDynamics", (q, qd, qdd)),
        ("gen_NullSpaceMatrix", (q,)),
    ):
        new, ref = getattr(c, name)(*args), getattr(general, name)(model, *args)
        for a, b in zip(new if isinstance(new, tuple) else (new,), ref if isinstance(ref, tuple) else (ref,)):
            np.testing.assert_array_equal(a, b, err_msg=name)
    T, _ = general.gen_DirectKinematics(model, q)
    assert c.gen_InverseKinematics(robots.HOME, T).success
    np.testing.assert_array_equal(c.directKinematics(q)[0], T)
    np.testing.assert_array_equal(c.gen_partialJacobeian(q, 4, [0, 0, 0.1]), c.gen_partialJacobean(q, 4, [0, 0, 0.1]))


@pytest.mark.slow
def test_mypy_sees_every_name_with_its_signature(tmp_path, monkeypatch):
    api = pytest.importorskip("mypy.api")
    import safecobot

    monkeypatch.setenv("MYPYPATH", str(Path(safecobot.__file__).parents[1]))
    lines = ["from safecobot.interfaces.kst import KstClient", ""]
    lines += [f"reveal_type(KstClient.{name})" for name in sorted(OLD_NAMES)]
    lines += ["c = KstClient(connect=False)", "c.setBlueOn(1)", "c.movePTPArcXY_AC(1.0)"]  # two wrong calls
    snippet = tmp_path / "uses_kst_names.py"
    snippet.write_text("\n".join(lines) + "\n")
    out, err, _ = api.run(
        [str(snippet), "--cache-dir", str(tmp_path / "cache"), "--follow-imports", "silent", "--no-error-summary"]
    )
    revealed = [line for line in out.splitlines() if "Revealed type is" in line]
    errors = [line for line in out.splitlines() if ": error:" in line]
    assert len(revealed) == len(OLD_NAMES), out + err
    assert all('Revealed type is "def ' in line for line in revealed), out  # a function type, never Any
    assert len(errors) == 2 and all(f":{len(lines) - k}:" in e for k, e in zip((1, 0), errors)), errors
