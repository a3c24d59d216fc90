"""Soft real-time streaming of :class:`~.client.KstClient`: DirectServo, SmartServo impedance, velocity.

:class:`KstStreaming` enters and leaves the server's servo modes (``startDirectServoJoints``,
``stDcEEf_``, ``stVelDcJoint_``, ``startSmartImpedneceJoints``, ``stopDirectServoJoints``) and
streams targets with the feedback the caller asks for (``jp*``, ``DcSeCar*``, ``velJDC*``, spec
§3.3). Every joint target is checked against the position limits, every streamed step and every
velocity against the speed limits, before it is sent (:class:`~safecobot.errors.JointLimitError`).
The joints that a streamed reply carries are kept as the newest feedback (what the Robot protocol's
``joint_positions`` returns within the same control cycle).
"""

from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

from ...errors import ConfigurationError, InputShapeError, InputValueError, JointLimitError, KstNakError, KstStateError
from . import checks, codec
from .transport import KstTransport

#: Seconds a streamed step may count as elapsed at most when checking it against the speed limits.
MAX_STEP_TIME = 0.05
#: Tolerance of the streamed-step speed check (timing jitter of a paced loop).
SPEED_SLACK = 1.02
#: The client's modes: idle and the four servo modes.
MODES = ("idle", "servo_joints", "servo_cartesian", "velocity", "impedance")
STREAMING_MODES = MODES[1:]
#: Largest tool mass of the impedance mode [kg] (Sunrise's load validation refuses 10 kg and more).
MAX_IMPEDANCE_MASS = 10.0


class KstStreaming(KstTransport):
    """Servo modes and streamed targets (see the module docstring); builds on :class:`~.transport.KstTransport`."""

    def _init_state(self) -> None:
        super()._init_state()
        self._last_target: np.ndarray | None = None
        self._last_target_t = 0.0
        self._interval = self.period  # mean interval between streamed targets [s]
        self._cmd_q: np.ndarray | None = None
        self._cmd_qd = np.zeros(7)
        self._q_hist: deque[tuple[float, np.ndarray]] = deque(maxlen=2)
        self._feedback_t = -math.inf
        self._stream_q_t = -math.inf  # when a streamed target's reply last carried the joints
        self._cycle = self.period  # mean interval of the caller's control cycle (Robot protocol steps) [s]

    # ------------------------------------------------------------------ joint feedback
    def _note_q(self, q: np.ndarray) -> float:
        t = time.monotonic()
        self._q_hist.append((t, q))
        self._feedback_t = t
        return t

    def _ask_joints(self) -> np.ndarray:
        """Measured joints (7,) [rad] by ``getJointsPositions`` (answered also during motions and servo modes)."""
        q = self._values(codec.GET_JOINTS, 7, "getJointsPositions")
        self._note_q(q)
        return q

    @property
    def last_target(self) -> np.ndarray | None:
        """The joint target streamed last in this servo mode [rad] (the measured position at its start), or None."""
        return None if self._last_target is None else self._last_target.copy()

    # ------------------------------------------------------------------ modes
    def _start(self, data: bytes, mode: str, what: str) -> None:
        self._main_thread(what)
        self._ack(data, what)
        self.mode = mode
        self._stream_q_t = -math.inf  # a new stream: its first joints are asked for
        q = self._ask_joints()
        self._last_target, self._last_target_t = q, time.monotonic()
        self._interval = self.period
        self._cmd_q = q
        self._cmd_qd = np.zeros(7)

    def start_joint_servo(self) -> None:
        """Enter DirectServo joint-position mode (``realTime_startDirectServoJoints``)."""
        self._start(codec.START_SERVO_JOINTS, "servo_joints", "startDirectServoJoints")

    def start_cartesian_servo(self) -> None:
        """Enter DirectServo Cartesian mode (``realTime_startDirectServoCartesian``)."""
        self._start(codec.START_SERVO_CARTESIAN, "servo_cartesian", "stDcEEf_")

    def start_velocity_control(self) -> None:
        """Enter joint-velocity mode (``realTime_startVelControlJoints``)."""
        self._start(codec.START_VELOCITY, "velocity", "stVelDcJoint_")

    def start_impedance(
        self, tool_mass: float, tool_com, c_trans: float = 900.0, c_rot: float = 80.0, c_null: float = 50.0
    ) -> None:
        """Enter SmartServo Cartesian impedance mode (``realTime_startImpedanceJoints``): tool mass [kg], its
        centre of mass (3,) [m, flange frame], translational [N/m], rotational [N m/rad] and null-space
        stiffness. Sent with the server's spelling ``startSmartImpedneceJoints``.

        Raises
        ------
        ConfigurationError
            A tool mass outside [0, 10) kg or a stiffness out of range (the mode's settings).
        """
        mass = float(tool_mass)
        if not (math.isfinite(mass) and 0 <= mass < MAX_IMPEDANCE_MASS):
            raise ConfigurationError(
                f"tool mass must lie in [0, {MAX_IMPEDANCE_MASS:g}) kg (Sunrise's load validation), got {tool_mass}"
            )
        if not (0 <= c_trans <= 5000 and 0 <= c_rot <= 300 and c_null >= 0):
            raise ConfigurationError(
                f"stiffness out of range: translation 0..5000 N/m, rotation 0..300 N m/rad, null space "
                f">= 0; got {c_trans}, {c_rot}, {c_null}"
            )
        self._start(
            codec.encode_impedance(mass, tool_com, c_trans, c_rot, c_null), "impedance", "startSmartImpedneceJoints"
        )

    def stop_servo(self) -> None:
        """Leave any servo mode (``stopDirectServoJoints``); in impedance mode both ``done`` are read."""
        if self.mode == "idle":
            return
        mode = self.mode
        self._ack(codec.STOP_SERVO, "stopDirectServoJoints")
        self.mode = "idle"
        self._last_target = None
        self._stream_q_t = -math.inf
        if mode == "impedance":
            reply = self._readline(self.timeout, "the impedance stop's second done")
            self._check_word(reply, codec.ACK, "the impedance stop's second done")
        time.sleep(self.ack_delay)

    # ------------------------------------------------------------------ streamed targets
    def _check_step(self, q: np.ndarray, what: str) -> None:
        """Refuse a streamed target that moves a joint faster than its limit. The time a step may take is
        the larger of the time since the last target and the stream's recent mean interval (so the jitter
        of a paced loop, one short interval after a long one, is not a jump), at least ``period``."""
        now = time.monotonic()
        if self._last_target is not None:
            interval = min(now - self._last_target_t, MAX_STEP_TIME)
            elapsed = min(max(interval, self._interval, self.period), MAX_STEP_TIME)
            self._interval += 0.2 * (interval - self._interval)
            step = np.abs(q - self._last_target)
            limit = self.model.qd_max * elapsed * SPEED_SLACK
            bad = np.flatnonzero(step > limit)
            if bad.size:
                j = bad[0]
                raise JointLimitError(
                    f"{what}: joint {j + 1} would jump {step[j]:.4g} rad in {elapsed * 1e3:.1f} ms, "
                    f"above its speed limit {self.model.qd_max[j]:.4g} rad/s; nothing was sent"
                )
        self._last_target, self._last_target_t = q, now

    def _streaming_reply(self, data: bytes, feedback: str, what: str) -> np.ndarray | None:
        size = codec.FEEDBACK_SIZE[feedback]
        if size == 0:
            if self._desynced:
                self.resync(patience=self.stream_timeout)
            self._send(data)
            return None
        reply = self._exchange(data, what, self.stream_timeout)
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused {what} (nak)", what)
        if size is None:
            self._check_word(reply, codec.ACK, what)
            return None
        if feedback == "pose":
            return codec.parse_pose_reply(reply)
        v = codec.parse_values(reply, size)
        if feedback == "joints":
            self._stream_q_t = self._note_q(v)
        return v

    def send_joint_positions(self, q, feedback: str = "ack") -> np.ndarray | None:
        """Stream a joint target (7,) [rad] (servo or impedance mode; else it sets the next PTP target).

        ``feedback``: "ack" (``jp_``, returns None), "joints", "measured_torques", "external_torques"
        (7,), "pose" (4, 4), "force" (3,) [N] or "none" (``jf_``, no reply at all).
        """
        q = checks.joint_target(self.model, q, "joint target")
        prefix = codec.JOINT_PREFIX.get(feedback)
        if prefix is None:
            raise InputValueError(f"feedback must be one of {sorted(codec.JOINT_PREFIX)}, got {feedback!r}")
        if self.mode in ("servo_joints", "impedance"):
            self._check_step(q, "joint target")
            self._cmd_q = q
        return self._streaming_reply(codec.encode_joint_target(q, feedback), feedback, prefix)

    def send_pose(self, T, feedback: str = "ack") -> np.ndarray | None:
        """Stream a TCP pose (4, 4) [m] in DirectServo Cartesian mode (feedback as
        :meth:`send_joint_positions`; "ack" sends ``DcSeCarJP_`` and drops the joints)."""
        T = checks.target_pose(self.model, T, "Cartesian target")
        if feedback == "ack":
            self._streaming_reply(codec.encode_cartesian_target(T, "joints"), "joints", "DcSeCarJP")
            return None
        prefix = codec.CARTESIAN_PREFIX.get(feedback)
        if prefix is None:
            raise InputValueError(f"feedback must be one of {sorted(codec.CARTESIAN_PREFIX)}, got {feedback!r}")
        return self._streaming_reply(codec.encode_cartesian_target(T, feedback), feedback, prefix)

    def send_joint_velocities(self, qd, feedback: str = "ack") -> np.ndarray | None:
        """Stream joint velocities (7,) [rad/s] in velocity mode (feedback: "ack", "joints", "pose",
        "measured_torques", "external_torques")."""
        qd = checks.joint_velocities(self.model, qd, "joint velocities")
        prefix = codec.VELOCITY_PREFIX.get(feedback)
        if prefix is None:
            raise InputValueError(f"feedback must be one of {sorted(codec.VELOCITY_PREFIX)}, got {feedback!r}")
        self._cmd_qd = qd
        return self._streaming_reply(codec.encode_joint_velocities(qd, feedback), feedback, prefix)

    def _streaming_feedback(self, kind: str) -> np.ndarray | None:
        """A torque vector through the streaming channel when a servo mode is active (else None)."""
        if self.mode in ("servo_joints", "impedance") and self._cmd_q is not None:
            return self._streaming_reply(codec.encode_joint_target(self._cmd_q, kind), kind, "jp feedback")
        if self.mode == "velocity":
            return self._streaming_reply(codec.encode_joint_velocities(self._cmd_qd, kind), kind, "velJDC feedback")
        if self.mode == "servo_cartesian":
            raise KstStateError("torques in DirectServo Cartesian mode come with send_pose(..., feedback=...)")
        return None

    def stream_joint_path(self, path, dt: float) -> None:
        """Stream joint positions (k, 7) [rad] every ``dt`` s in DirectServo and stop
        (KST ``realTime_moveOnPathInJointSpace``); every point is checked before the first is sent."""
        qs = np.asarray(path, dtype=float)
        if qs.ndim != 2 or qs.shape[1] != 7:
            raise InputShapeError(f"path must have shape (k, 7), got {qs.shape}")
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise InputValueError(f"the path's time step must be a finite number > 0 s, got {dt}")
        for k, q in enumerate(qs):
            checks.joint_target(self.model, q, f"path point {k}")
        self.start_joint_servo()
        try:
            nxt = time.perf_counter()
            for q in qs:
                self.send_joint_positions(q)
                nxt += dt
                pause = nxt - time.perf_counter()
                if pause > 0:
                    time.sleep(pause)
                else:  # late: go on from now (bunched targets would exceed the speed the path was planned for)
                    nxt = time.perf_counter()
        finally:
            self.stop_servo()


__all__ = ["KstStreaming", "MODES", "STREAMING_MODES", "MAX_STEP_TIME", "SPEED_SLACK"]
