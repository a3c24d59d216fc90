"""PTP motions of :class:`~.client.KstClient` and their waits: joints, lines, circles, arcs, ellipses.

:class:`KstMotions` sends KST's point-to-point motions (``doPTPinJS``, ``doPTPinCS``,
``doPTPinCSRelBase/RelEEF``, ``doPTPinCSCircle1_``, the torque-conditional ``doPTP!...``, the server's blocking motions)
with their setup (``jRelVel``, ``jp_``, ``cArtixanPosition*``), and waits for the motion's final
reply: ``done`` (reached), ``interrupted`` (a torque condition fired) or ``nak`` (refused or failed).
Arcs and ellipses are computed here from the TCP pose (:mod:`.motion`'s geometry), as MATLAB KST does.

**The motion-wait bound.** Before a motion the client reads the joints (``getJointsPositions``,
answered also while the server is busy) and computes the motion's expected duration ``T`` with the
simulated server's own planner (:mod:`.motion`): :func:`~.motion.plan_joint_ptp` for a joint PTP,
:func:`~.motion.line_duration` / :func:`~.motion.circle_duration` (the same path and profile as
:func:`~.motion.plan_line` / :func:`~.motion.plan_circle`, before a slow-down that only lengthens it)
for lines and circles. A blocking wait (:meth:`KstMotions.wait_motion` without ``timeout``, and every
motion with ``wait=True``) then

1. waits for the end until ``T + margin`` after the trigger's acknowledgement, where ``margin`` =
   ``max(MOTION_MARGIN_S, MOTION_MARGIN_REL * T)`` = max(1 s, 25 % of ``T``): the simulator's
   settling time after a profile (0.5 s), the reply gap and the network stay well inside it;
2. if the end has not come, probes with ``getJointsPositions``: a server that does not answer
   within ``timeout`` has frozen (a stopped process, a hung cabinet, a pulled cable) and the wait
   raises :class:`~safecobot.errors.DeviceTimeoutError` naming the motion, at most
   ``T + margin + timeout`` after the trigger;
3. a server that answers is alive and the robot only slower than the model (the smartPad's
   override, T1, a motion paused at the enabling switch, a loaded simulator): the wait goes on,
   probing again every ``margin``, up to ``motion_timeout`` after the trigger (which also bounds the
   few motions whose duration cannot be computed).

Torque-conditional motions may end earlier than ``T``: they end sooner, never later. A wait with
an explicit ``timeout`` waits exactly that long. None of this is a safety function.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import numpy as np

from ...errors import DeviceTimeoutError, InputShapeError, InputValueError, KstNakError, KstReplyError, SafecobotError
from ...kinematics import tcp_pose
from . import checks, codec
from .motion import (
    PLANE_AXES,
    arc_frames,
    circle_duration,
    ellipse_poses,
    line_duration,
    plan_joint_ptp,
    relative_target,
    track_poses,
)
from .state import KstState
from .transport import PendingMotion

log = logging.getLogger(__name__)

#: Home position (all zeros) [rad].
HOME_POSITION = np.zeros(7)
#: Transport position (MATLAB KST's; iiwaPy3's differs: [0, 0, 0, 25 deg, 0, 90 deg, 0]) [rad].
TRANSPORT_POSITION = np.deg2rad([0.0, 25.0, 0.0, 90.0, 0.0, 0.0, 0.0])
#: Smallest margin of a motion wait beyond the expected duration [s].
MOTION_MARGIN_S = 1.0
#: Margin of a motion wait beyond the expected duration, as a fraction of that duration.
MOTION_MARGIN_REL = 0.25
#: Rotation axes of the base-plane arcs: x -> y, x -> z and y -> z turn positively.
_PLANE_NORMAL = {"xy": (0.0, 0.0, 1.0), "xz": (0.0, -1.0, 0.0), "yz": (1.0, 0.0, 0.0)}

#: Setup requests of a motion: (bytes, name for messages, main-thread command).
Setup = list[tuple[bytes, str, bool]]


def motion_margin(expected: float) -> float:
    """Margin [s] of a wait for a motion expected to take ``expected`` s: max(1 s, 25 %)."""
    return max(MOTION_MARGIN_S, MOTION_MARGIN_REL * float(expected))


def _numbers(values) -> str:
    return ", ".join(f"{round(float(v), 6) + 0.0:.4g}" for v in values)  # no 2.1e-19 for a zero, no -0


def _joints_text(q: np.ndarray) -> str:
    return f"to [{_numbers(q)}] rad"


def _point_text(T: np.ndarray) -> str:
    return f"({_numbers(T[:3, 3])}) m"


def _offset(offset, limit: float) -> np.ndarray:
    d = np.asarray(offset, dtype=float)
    if d.shape != (3,):
        raise InputShapeError(f"offset must be a 3-vector in m, got shape {d.shape}")
    if not np.isfinite(d).all() or np.linalg.norm(d) > limit:
        raise InputValueError(f"offset must be a finite 3-vector in m within the robot's reach, got {offset!r}")
    return d


class KstMotions(KstState):
    """PTP motions and the bounded wait for their end (module docstring); builds on :class:`~.state.KstState`."""

    def _init_state(self) -> None:
        super()._init_state()
        self._motion_ended: PendingMotion | None = None  # the motion whose final reply came last

    def _completion(self, reply: str) -> bool:
        motion = self._motion
        if super()._completion(reply):
            self._motion_ended = motion
            return True
        return False

    # ------------------------------------------------------------------ sending and waiting
    def _ptp(
        self,
        setup: Setup,
        trigger: bytes,
        wait: bool,
        name: str,
        target: str,
        duration: Callable[[np.ndarray], float],
        q0: np.ndarray | None = None,
    ) -> bool | None:
        """Send ``setup``, then ``trigger``; wait for the end if ``wait``. ``duration(q0)`` is the
        motion's expected duration [s] from the joints ``q0`` (read now unless given)."""
        what = trigger.decode().strip()
        self._main_thread(what)
        if q0 is None:
            q0 = self.joint_positions()
        expected = self._expected_duration(name, duration, q0)
        for data, w, main in setup:
            self._ack(data, w, main)
        self._ack(trigger, what)  # the immediate done
        self._motion, self._motion_result = PendingMotion(what, name, target, time.monotonic(), expected), None
        if wait:
            return self.wait_motion()
        return None

    def _expected_duration(self, name: str, duration: Callable[[np.ndarray], float], q0: np.ndarray) -> float | None:
        try:
            return float(duration(q0))
        except SafecobotError as exc:  # the server will refuse it too (nak): no bound but motion_timeout
            log.info("%s: no expected duration (%s); its wait is bounded by motion_timeout only", name, exc)
            return None

    def wait_motion(self, timeout: float | None = None) -> bool:
        """Block until the pending motion ends: True if it reached its goal, False if a torque condition
        interrupted it; True at once if none is pending.

        Without ``timeout`` the wait is bounded by the motion's expected duration plus a margin, with a
        liveness probe after that, and ``motion_timeout`` at most (see the module docstring); with
        ``timeout`` [s] it waits that long.

        Raises
        ------
        KstNakError
            The server refused or failed the motion (unreachable, out of limits).
        DeviceTimeoutError
            The end did not come in time. The motion stays pending (:attr:`motion_pending`): a later
            ``wait_motion()`` or :meth:`is_goal_reached` still collects it.
        """
        p = self._motion
        if p is not None:
            if timeout is None:
                self._wait_bounded(p)
            elif not self._await_end(p, time.monotonic() + timeout):
                self._desynced = True
                self.timeouts += 1
                raise DeviceTimeoutError(
                    f"{p.name} {p.target} did not end within {timeout:g} s (wait_motion's timeout); it is still "
                    "pending (the next request resynchronises first)"
                )
        result, self._motion_result = self._motion_result, None
        if result == codec.NAK:
            ended = self._motion_ended
            which = "the motion" if ended is None else f"{ended.name} {ended.target}"
            raise KstNakError(f"the KST server failed {which} (nak): unreachable, out of limits or refused", "")
        if result is None:
            return True
        if self.ack_delay:
            time.sleep(self.ack_delay)
        return result == codec.ACK

    def _await_end(self, p: PendingMotion, deadline: float) -> bool:
        """Read replies until the motion's end (True) or ``deadline`` (``time.monotonic()``, False)."""
        while self._motion is not None:
            line = self._next_line(deadline)
            if line is None:
                return False
            if self._completion(line):
                break
            if self._owed:
                self._owed -= 1  # the late reply of a request that timed out (a liveness probe)
            else:
                log.warning("unexpected reply %r while waiting for the end of %s; ignored", line[:80], p.name)
        return True

    def _wait_bounded(self, p: PendingMotion) -> None:
        cap = p.started + self.motion_timeout
        if p.expected is None:
            if not self._await_end(p, cap):
                self._desynced = True
                self.timeouts += 1
                raise DeviceTimeoutError(
                    f"{p.name} {p.target} did not end within motion_timeout = {self.motion_timeout:g} s "
                    "(its duration could not be computed); it is still pending"
                )
            return
        margin = motion_margin(p.expected)
        due = p.started + p.expected + margin
        probes = 0
        while not self._await_end(p, min(due, cap)):
            if time.monotonic() >= cap:
                self._desynced = True
                self.timeouts += 1
                why = (
                    "the server still answers getJointsPositions, so the robot is slower than expected or paused"
                    if probes
                    else "which is shorter than its expected duration plus margin"
                )
                raise DeviceTimeoutError(
                    f"{p.name} {p.target} did not end within motion_timeout = {self.motion_timeout:g} s "
                    f"(expected {p.expected:.2f} s + margin {margin:.2f} s), {why}; the motion is still pending"
                )
            self._probe(p, p.expected, margin)
            probes += 1
            due = time.monotonic() + margin

    def _probe(self, p: PendingMotion, expected: float, margin: float) -> None:
        """Ask ``getJointsPositions`` during an overdue motion; raise if the server does not answer."""
        self._send(codec.GET_JOINTS)
        deadline = time.monotonic() + self.timeout
        while True:
            line = self._next_line(deadline)
            if line is None:
                self._desynced = True
                self._owed += 1  # the probe's reply may still come
                self.timeouts += 1
                raise DeviceTimeoutError(
                    f"{p.name} {p.target} did not end within {expected + margin:.2f} s (expected {expected:.2f} s "
                    f"+ margin {margin:.2f} s), and the KST server did not answer getJointsPositions within "
                    f"{self.timeout:g} s after that: it has stopped answering (frozen, hung or disconnected). "
                    "The motion is still pending and may still run on the robot; the next request "
                    "resynchronises first"
                )
            if self._completion(line):
                continue
            if self._owed:  # the late reply of an earlier probe comes first
                self._owed -= 1
                continue
            try:
                q = codec.parse_values(line, 7)
            except KstReplyError:
                log.warning("unexpected reply %r to the probe during %s; ignored", line[:80], p.name)
                continue
            self._note_q(q)
            if self._motion is not None:
                log.info(
                    "%s has not ended %.2f s after its start (expected %.2f s); the server answers: waiting on",
                    p.name,
                    time.monotonic() - p.started,
                    expected,
                )
            return

    def is_goal_reached(self) -> bool:
        """Non-blocking: has the pending motion ended? (KST ``nonBlocking_isGoalReached``.)"""
        if self._motion is None:
            return True
        while self._lines or self._fill(None):
            while self._lines:
                reply = self._lines.popleft()
                if not self._completion(reply):
                    log.warning("unexpected reply %r during a motion; ignored", reply[:80])
        return self._motion is None

    @property
    def motion_pending(self) -> bool:
        return self._motion is not None

    # ------------------------------------------------------------------ joint PTP
    def move_joints(self, q, rel_vel: float = 0.1, wait: bool = True) -> bool | None:
        """Joint PTP to ``q`` (7,) [rad] at ``rel_vel`` (0, 1] of the joint speeds (``movePTPJointSpace``).

        Returns True when reached (None with ``wait=False``; then :meth:`wait_motion` or
        :meth:`is_goal_reached`).
        """
        q = checks.joint_target(self.model, q, "PTP target")
        rel = checks.rel_speed(rel_vel, "movePTPJointSpace")
        return self._ptp(
            [(codec.encode_rel_vel(rel), "jRelVel", True), (codec.encode_joint_target(q), "jp", False)],
            codec.DO_PTP_JOINTS,
            wait,
            "movePTPJointSpace",
            _joints_text(q),
            lambda q0: plan_joint_ptp(self.model, q0, q, rel).duration,
        )

    def move_home(self, rel_vel: float = 0.1, wait: bool = True) -> bool | None:
        """Joint PTP to all zeros (``movePTPHomeJointSpace``)."""
        return self.move_joints(HOME_POSITION, rel_vel, wait)

    def move_transport(self, rel_vel: float = 0.1, wait: bool = True) -> bool | None:
        """Joint PTP to :data:`TRANSPORT_POSITION` (``movePTPTransportPositionJointSpace``)."""
        return self.move_joints(TRANSPORT_POSITION, rel_vel, wait)

    # ------------------------------------------------------------------ Cartesian PTP
    def move_line(self, T, speed: float = 0.05, wait: bool = True) -> bool | None:
        """Straight line of the TCP to pose ``T`` (4, 4) [m] at ``speed`` [m/s] (``movePTPLineEEF``)."""
        T = checks.target_pose(self.model, T, "line target")
        speed = checks.cart_speed(speed, "movePTPLineEEF")
        return self._ptp(
            [(codec.encode_cart_speed(speed), "jRelVel", True), (codec.encode_ptp_frame(T), "cArtixanPosition", False)],
            codec.DO_PTP_LINE,
            wait,
            "movePTPLineEEF",
            "to " + _point_text(T),
            lambda q0: line_duration(self.model, q0, T, speed),
        )

    def move_line_relative(self, offset, frame: str = "base", speed: float = 0.05, wait: bool = True) -> bool | None:
        """Straight line by ``offset`` (3,) [m] in the base frame or the TCP frame ("tool"), orientation
        kept (``movePTPLineEefRelBase`` / ``movePTPLineEefRelEef``)."""
        d = _offset(offset, 2 * checks.reach(self.model))
        if frame not in ("base", "tool"):
            raise InputValueError(f"frame must be 'base' or 'tool', got {frame!r}")
        speed = checks.cart_speed(speed, "movePTPLineEefRel")
        trigger = codec.DO_PTP_REL_BASE if frame == "base" else codec.DO_PTP_REL_TOOL
        name = "movePTPLineEefRelBase" if frame == "base" else "movePTPLineEefRelEef"
        return self._ptp(
            [(codec.encode_cart_speed(speed), "jRelVel", True), (codec.encode_offset(d), "cArtixanPosition", False)],
            trigger,
            wait,
            name,
            f"by ({_numbers(d)}) m ({frame} frame)",
            lambda q0: line_duration(self.model, q0, relative_target(tcp_pose(self.model, q0), d, frame), speed),
        )

    def move_circle(self, T_via, T_end, speed: float = 0.05, wait: bool = True) -> bool | None:
        """Circular arc through ``T_via`` to ``T_end`` (positions; orientation start -> end)
        (``movePTPCirc1OrintationInter``)."""
        T_via = checks.target_pose(self.model, T_via, "circle via frame")
        T_end = checks.target_pose(self.model, T_end, "circle end frame")
        speed = checks.cart_speed(speed, "movePTPCirc1OrintationInter")
        return self._ptp(
            [
                (codec.encode_cart_speed(speed), "jRelVel", True),
                (codec.encode_ptp_frame(T_via, "Circ1"), "cArtixanPositionCirc1", False),
                (codec.encode_ptp_frame(T_end, "Circ2"), "cArtixanPositionCirc2", False),
            ],
            codec.DO_PTP_CIRCLE,
            wait,
            "movePTPCirc1OrientationInterpolation",
            f"through {_point_text(T_via)} to {_point_text(T_end)}",
            lambda q0: circle_duration(self.model, q0, T_via, T_end, speed),
        )

    def _arc(self, theta: float, centre, axis) -> tuple[np.ndarray, np.ndarray]:
        return arc_frames(self.tcp_pose(), theta, centre, axis)

    def move_arc(self, theta: float, centre, axis, speed: float = 0.05, wait: bool = True) -> bool | None:
        """Arc of ``theta`` [rad] about ``axis`` (3,) through ``centre`` (3,) [m], orientation kept
        (``movePTPArc_AC``)."""
        via, end = self._arc(theta, centre, axis)
        return self.move_circle(via, end, speed, wait)

    def _plane_arc(self, plane: str, theta: float, centre) -> tuple[np.ndarray, np.ndarray]:
        if plane not in PLANE_AXES:
            raise InputValueError(f"plane must be one of {sorted(PLANE_AXES)}, got {plane!r}")
        c2 = np.asarray(centre, dtype=float)
        if c2.shape != (2,):
            raise InputShapeError(f"the centre of an arc in the {plane} plane has 2 coordinates, got {c2.shape}")
        T0 = self.tcp_pose()
        c = T0[:3, 3].copy()
        i, j = PLANE_AXES[plane]
        c[i], c[j] = c2
        return arc_frames(T0, theta, c, _PLANE_NORMAL[plane])

    def move_arc_in_plane(
        self, plane: str, theta: float, centre, speed: float = 0.05, wait: bool = True
    ) -> bool | None:
        """Arc of ``theta`` [rad] about a centre (2,) [m] in the base "xy", "xz" or "yz" plane at the
        TCP's height/depth (``movePTPArcXY_AC``, ``...XZ_AC``, ``...YZ_AC``)."""
        via, end = self._plane_arc(plane, theta, centre)
        return self.move_circle(via, end, speed, wait)

    def move_ellipse(self, semi_axes, plane: str = "xy", speed: float = 0.05, stream_period: float = 0.004) -> None:
        """One full ellipse of the TCP in a base plane, starting and ending where it is; semi-axes (a, b) [m]
        along the plane's axes (``movePTPEllipseXY/XZ/YZ``). Like MATLAB KST: inverse kinematics here,
        streamed as DirectServo joint targets every ``stream_period`` s."""
        self._main_thread("movePTPEllipse")
        q0 = self.joint_positions()
        T0 = tcp_pose(self.model, q0)
        poses = ellipse_poses(T0, semi_axes, plane, checks.cart_speed(speed, "movePTPEllipse"), stream_period)
        qs = track_poses(self.model, q0, poses, stream_period, "ellipse")
        self.stream_joint_path(qs[1:], stream_period)

    # ------------------------------------------------------------------ torque-conditional PTP
    def move_joints_conditional(self, q, rel_vel: float, conditions, wait: bool = True) -> bool | None:
        """Joint PTP that stops when a joint's external torque leaves its range: ``conditions`` is
        ``{joint 1..7: (min, max)}`` [N m] or (joint, min, max) triples. Returns True if reached,
        False if interrupted (``movePTP_ConditionalTorque_JointSpace``)."""
        q = checks.joint_target(self.model, q, "PTP target")
        data = codec.encode_torque_conditions("inJS", checks.torque_conditions(conditions))
        rel = checks.rel_speed(rel_vel, "conditional PTP")
        return self._ptp(
            [(codec.encode_rel_vel(rel), "jRelVel", True), (codec.encode_joint_target(q), "jp", False)],
            data,
            wait,
            "movePTP_ConditionalTorque_JointSpace",
            _joints_text(q),
            lambda q0: plan_joint_ptp(self.model, q0, q, rel).duration,
        )

    def move_line_conditional(self, T, speed: float, conditions, wait: bool = True) -> bool | None:
        """Straight line that stops when a torque condition fires (``movePTP_ConditionalTorque_LineEEF``)."""
        T = checks.target_pose(self.model, T, "line target")
        data = codec.encode_torque_conditions("inCS", checks.torque_conditions(conditions))
        speed = checks.cart_speed(speed, "conditional line")
        return self._ptp(
            [(codec.encode_cart_speed(speed), "jRelVel", True), (codec.encode_ptp_frame(T), "cArtixanPosition", False)],
            data,
            wait,
            "movePTP_ConditionalTorque_LineEEF",
            "to " + _point_text(T),
            lambda q0: line_duration(self.model, q0, T, speed),
        )

    def move_line_relative_conditional(self, offset, speed: float, conditions, wait: bool = True) -> bool | None:
        """Relative line in the base frame that stops when a torque condition fires
        (``movePTP_ConditionalTorque_LineEefRelBase``). Sent as an absolute line to the current pose +
        offset: the real server's ``doPTP!inCSRelBase`` would move to the offset as absolute coordinates."""
        d = _offset(offset, 2 * checks.reach(self.model))
        return self.move_line_conditional(relative_target(self.tcp_pose(), d, "base"), speed, conditions, wait)

    def move_circle_conditional(self, T_via, T_end, speed: float, conditions, wait: bool = True) -> bool | None:
        """Circle that stops when a torque condition fires
        (``movePTP_ConditionalTorque_Circ1OrientationInterpolation``).

        The simulated server runs the circle; the real LTS server runs a *joint* PTP to the last joint
        target on ``doPTP!CSCircle1``, so the client first sets that target to the current joints:
        on a real robot this then does not move (and returns True) instead of moving somewhere else.
        """
        T_via = checks.target_pose(self.model, T_via, "circle via frame")
        T_end = checks.target_pose(self.model, T_end, "circle end frame")
        data = codec.encode_torque_conditions("CSCircle1", checks.torque_conditions(conditions))
        q_now = self.joint_positions()
        speed = checks.cart_speed(speed, "conditional circle")
        return self._ptp(
            [
                (codec.encode_cart_speed(speed), "jRelVel", True),
                (codec.encode_joint_target(q_now), "jp", False),
                (codec.encode_ptp_frame(T_via, "Circ1"), "cArtixanPositionCirc1", False),
                (codec.encode_ptp_frame(T_end, "Circ2"), "cArtixanPositionCirc2", False),
            ],
            data,
            wait,
            "movePTP_ConditionalTorque_Circ1OrientationInterpolation",
            f"through {_point_text(T_via)} to {_point_text(T_end)}",
            lambda q0: circle_duration(self.model, q0, T_via, T_end, speed),
            q0=q_now,
        )

    def move_arc_conditional(
        self, theta: float, centre, axis, speed: float, conditions, wait: bool = True
    ) -> bool | None:
        """Arc (as :meth:`move_arc`) that stops when a torque condition fires."""
        via, end = self._arc(theta, centre, axis)
        return self.move_circle_conditional(via, end, speed, conditions, wait)

    def move_arc_in_plane_conditional(
        self, plane: str, theta: float, centre, speed: float, conditions, wait: bool = True
    ) -> bool | None:
        """Arc in a base plane (as :meth:`move_arc_in_plane`) that stops when a torque condition fires."""
        via, end = self._plane_arc(plane, theta, centre)
        return self.move_circle_conditional(via, end, speed, conditions, wait)


__all__ = ["KstMotions", "HOME_POSITION", "TRANSPORT_POSITION", "MOTION_MARGIN_S", "MOTION_MARGIN_REL", "motion_margin"]
