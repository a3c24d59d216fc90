"""``KstClient``: a robust client of the KUKA Sunrise Toolbox server, and a ``Robot`` backend.

Every method group of KST (thesis Appendix B) in SI units (m, rad, s, N, N m; poses as 4x4
transforms, quaternions w-first); millimetres and A-B-C angles exist only in :mod:`.codec`. The
KST names (MATLAB's and iiwaPy3's, e.g. ``movePTPJointSpace``, ``getJointsPos``,
``realTime_startDirectServoJoints``) are aliases of the Pythonic methods: **same SI arguments**.

What it does that the original clients do not (spec §6):

* line framing (:class:`~.framing.LineSplitter`): several replies in one ``recv`` or one reply in
  several are both fine;
* a timeout on every blocking call, raising :class:`~safecobot.errors.DeviceTimeoutError`; the next
  request first **resynchronises** (drains late replies, then probes with ``getJointsPositions``);
* ``TCP_NODELAY``; ``sendall``; connect errors raise;
* the spellings and prefixes the real server understands (``startSmartImpedneceJoints``,
  ``jpEEfFrelEEF_`` for joints + force, ``DcSeCarJP_`` instead of the unhandled ``DcSeCarW_``),
  both ``done`` of an impedance stop read, ``getPin*``'s extra empty line skipped;
* main-thread requests that the server would not answer during a motion or servo mode are refused
  with :class:`~safecobot.errors.KstStateError` instead of hanging;
* every joint target is checked against the position limits, every streamed step and velocity
  against the speed limits, before anything is sent (:class:`~safecobot.errors.JointLimitError`);
  cached feedback older than ``stale_after`` raises :class:`~safecobot.errors.StaleFeedbackError`.

None of this is a safety function: the robot's own safety configuration (Sunrise) is.
"""

from __future__ import annotations

import logging
import math
import select
import socket
import time
from collections import deque

import numpy as np

from ..._checks import finite_joint_vector
from ...dynamics import christoffel, coriolis_matrix, forward_dynamics, gravity_torques, inverse_dynamics, mass_matrix
from ...errors import (
    ConnectionClosedError,
    DeviceTimeoutError,
    FramingError,
    JointLimitError,
    KstNakError,
    KstReplyError,
    KstStateError,
    ModelError,
    StaleFeedbackError,
)
from ...kinematics import inverse, jacobian, null_space_projector, tcp_pose, tcp_pose_and_jacobian
from ...kinematics.rotations import quaternion_wxyz_from_matrix
from ...robots import iiwa14
from ...robots.model import RobotModel
from . import codec
from .codec import _pose
from .framing import LineSplitter
from .interaction import DoubleHitDetector
from .motion import MAX_CART_SPEED, arc_frames, ellipse_poses, track_poses

log = logging.getLogger(__name__)

#: Transport position (MATLAB KST's; iiwaPy3's differs: [0, 0, 0, 25 deg, 0, 90 deg, 0]) [rad].
TRANSPORT_POSITION = np.deg2rad([0.0, 25.0, 0.0, 90.0, 0.0, 0.0, 0.0])
HOME_POSITION = np.zeros(7)
#: Seconds a streamed step may count as elapsed at most when checking it against the speed limits.
_MAX_STEP_TIME = 0.05
_SPEED_SLACK = 1.02
_MODES = ("idle", "servo_joints", "servo_cartesian", "velocity", "impedance")
_STREAMING_MODES = _MODES[1:]


class KstClient:
    """Client of a KST server (the real ``MatlabToolboxServer`` or ``safecobot serve kst``).

    Parameters
    ----------
    host, port : str, int
        Server address (the robot's default IP 172.31.1.147, port 30001).
    model : RobotModel, optional
        The robot (default ``iiwa14()``): limits for the checks, kinematics and dynamics for the
        general-purpose methods and the TCP. Its ``tool`` is the TCP; a non-identity tool is sent as
        ``TFtrans`` on connect so that the server's poses refer to the same TCP.
    timeout : float
        Timeout of every request [s] (connect included).
    motion_timeout : float
        Longest wait for a PTP motion's end [s].
    period : float
        Control period of the Robot protocol's ``step()`` [s] (servo streaming rate).
    stale_after : float
        Age beyond which cached streaming feedback is refused [s].
    ack_delay : float
        Pause after a main-thread acknowledgement before the next request [s]; works around the
        real server's race that erases a command arriving just after an ACK (spec §6.2).
    nodelay : bool
        Set TCP_NODELAY (off only to measure what Nagle costs).
    connect : bool
        Connect now.

    Notes
    -----
    One client is one request/reply stream: use it from one thread at a time. ``requests`` counts
    the messages sent (each a round trip unless it is a target streamed with ``feedback="none"``),
    ``timeouts`` and ``resyncs`` the replies that did not come and the resynchronisations after them.
    """

    def __init__(
        self,
        host: str = codec.DEFAULT_ROBOT_IP,
        port: int = codec.DEFAULT_PORT,
        *,
        model: RobotModel | None = None,
        timeout: float = 3.0,
        motion_timeout: float = 300.0,
        period: float = 1e-3,
        stale_after: float = 0.1,
        ack_delay: float = 0.005,
        nodelay: bool = True,
        connect: bool = True,
    ) -> None:
        if not isinstance(host, str) or not host.strip():
            raise ModelError(f"the KST host must be a non-empty host name or IP address, got {host!r}")
        if isinstance(port, bool) or not isinstance(port, (int, np.integer)) or not 1 <= port <= 65535:
            raise ModelError(f"the KST port must be an integer in 1..65535, got {port!r}")
        self.model = iiwa14() if model is None else model
        if self.model.n != 7:
            raise ModelError(f"KST drives 7-joint robots; the model has {self.model.n} joints")
        for name, v in (
            ("timeout", timeout),
            ("motion_timeout", motion_timeout),
            ("period", period),
            ("stale_after", stale_after),
        ):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ModelError(f"{name} must be a finite number > 0 s, got {v!r}")
        self.host, self.port = host, int(port)
        self.timeout, self.motion_timeout = float(timeout), float(motion_timeout)
        self.period, self.stale_after, self.ack_delay = float(period), float(stale_after), float(ack_delay)
        self.nodelay = bool(nodelay)
        self._sock: socket.socket | None = None
        self._splitter = LineSplitter()
        self._lines: deque[str] = deque()
        self._desynced = False
        self.mode = "idle"
        self._motion: str | None = None  # the pending PTP trigger, until its final reply
        self._motion_result: str | None = None
        self._t0 = time.monotonic()
        self._last_target: np.ndarray | None = None
        self._last_target_t = 0.0
        self._interval = float(period)  # mean interval between streamed targets [s]
        self._cmd_q: np.ndarray | None = None
        self._cmd_qd = np.zeros(7)
        self._q_hist: deque = deque(maxlen=2)
        self._feedback_t = -math.inf
        self._stream_q_t = -math.inf  # when a streamed target's reply last carried the joints
        self._flange_model: tuple[RobotModel, RobotModel] | None = None  # (model, its TCP at the flange)
        self._owed = 0
        self.resyncs = 0
        self.timeouts = 0
        self.requests = 0  # messages sent to the server (each a round trip but a "none"-feedback target)
        if connect:
            self.connect()

    # ================================================================== networking
    @property
    def connected(self) -> bool:
        return self._sock is not None

    def connect(self) -> KstClient:
        """Open the connection (TCP_NODELAY) and send the TCP as ``TFtrans`` if the model has a tool.

        Raises
        ------
        DeviceTimeoutError, ConnectionClosedError
            If the server cannot be reached within ``timeout``.
        """
        if self._sock is not None:
            return self
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
        except TimeoutError:
            raise DeviceTimeoutError(
                f"no KST server answered at {self.host}:{self.port} within {self.timeout} s "
                "(is MatlabToolboxServer running on the pad? firewall?)"
            ) from None
        except OSError as exc:
            raise ConnectionClosedError(f"cannot connect to the KST server at {self.host}:{self.port}: {exc}") from None
        if self.nodelay:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        self._splitter.clear()
        self._lines.clear()
        self._desynced = False
        self._owed = 0
        self.mode, self._motion = "idle", None
        self._t0 = time.monotonic()
        if not np.allclose(self.model.tool, np.eye(4)):
            self.set_tool(self.model.tool)
        return self

    def close(self) -> None:
        """Send ``end`` (the server stops its session; no reply) and close the socket."""
        if self._sock is None:
            return
        try:
            self._sock.sendall(codec.END)
        except OSError:
            pass
        self.disconnect()

    def disconnect(self) -> None:
        """Close the socket without ``end`` (our simulated server then waits for the next client)."""
        if self._sock is not None:
            try:
                self._sock.close()
            except OSError:
                pass
        self._sock = None
        self.mode, self._motion = "idle", None

    def __enter__(self) -> KstClient:
        return self.connect()

    def __exit__(self, *exc) -> None:
        self.close()

    def ping(self) -> float:
        """Round-trip time of one always-answered request (``getJointsPositions``) [s]."""
        t = time.perf_counter()
        self.joint_positions()
        return time.perf_counter() - t

    def update_delay(self, n: int = 100) -> np.ndarray:
        """Round-trip times of ``n`` requests [s] (KST ``net_updateDelay`` without the plot)."""
        if int(n) < 1:
            raise ModelError(f"n must be >= 1, got {n}")
        return np.array([self.ping() for _ in range(int(n))])

    # ------------------------------------------------------------------ line I/O
    def _require(self) -> socket.socket:
        if self._sock is None:
            raise ConnectionClosedError("not connected to a KST server (call connect())")
        return self._sock

    def _send(self, data: bytes) -> None:
        sock = self._require()
        self.requests += 1
        try:
            sock.sendall(data)
        except OSError as exc:
            self.disconnect()
            raise ConnectionClosedError(f"sending to the KST server failed: {exc}") from None

    def _fill(self, deadline: float | None) -> bool:
        """Receive once (until ``deadline``, None = just what is there); False if nothing came."""
        sock = self._require()
        wait = 0.0 if deadline is None else max(0.0, deadline - time.monotonic())
        ready, _, _ = select.select([sock], [], [], wait)
        if not ready:
            return False
        try:
            data = sock.recv(65536)
        except OSError as exc:
            self.disconnect()
            raise ConnectionClosedError(f"receiving from the KST server failed: {exc}") from None
        if not data:
            self.disconnect()
            raise ConnectionClosedError("the KST server closed the connection")
        for item in self._splitter.feed(data):
            if isinstance(item, FramingError):
                log.warning("KST reply dropped: %s", item)
            elif item.strip():  # empty lines (getPin's second line end) carry nothing
                self._lines.append(item.strip())
        return True

    def _readline(self, timeout: float, what: str) -> str:
        deadline = time.monotonic() + timeout
        while not self._lines:
            if not self._fill(deadline) and time.monotonic() >= deadline:
                self._desynced = True
                self._owed += 1  # its reply may still come: resync() discards it
                self.timeouts += 1
                raise DeviceTimeoutError(
                    f"no reply to {what} within {timeout:g} s (the next request resynchronises first)"
                )
        return self._lines.popleft()

    def _completion(self, reply: str) -> bool:
        """Take ``reply`` as the end of the pending motion if it is one."""
        if self._motion is not None and reply in (codec.ACK, codec.INTERRUPTED, codec.NAK):
            self._motion_result, self._motion = reply, None
            return True
        return False

    def _exchange(self, data: bytes, what: str, timeout: float | None = None) -> str:
        if self._desynced:
            self.resync()
        self._send(data)
        while True:
            reply = self._readline(self.timeout if timeout is None else timeout, what)
            if not self._completion(reply):
                return reply

    def _ack(self, data: bytes, what: str, main_thread: bool = False) -> None:
        if self._motion is not None:
            raise KstStateError(
                f"{what}: a non-blocking motion is running; its end would be indistinguishable "
                "from this request's 'done' (wait_motion() or is_goal_reached() first)"
            )
        reply = self._exchange(data, what)
        self._check_word(reply, codec.ACK, what)
        if main_thread and self.ack_delay:
            time.sleep(self.ack_delay)

    @staticmethod
    def _check_word(reply: str, word: str, what: str) -> None:
        if reply == word:
            return
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused {what} (nak)", what)
        raise KstReplyError(f"{what}: expected {word!r}, got {reply[:80]!r}")

    def _values(self, data: bytes, n: int, what: str) -> np.ndarray:
        reply = self._exchange(data, what)
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused {what} (nak)", what)
        return codec.parse_values(reply, n)

    def resync(self, quiet: float = 0.05) -> None:
        """Bring replies back in step after a timeout.

        Discards the replies still owed to requests that timed out (waiting for them at most
        ``max(timeout, 1 s)``: the real server may have dropped them), drains whatever else arrives
        until the line is ``quiet`` s silent, then probes with ``getJointsPositions`` (always answered)
        and drains once more.

        Raises
        ------
        DeviceTimeoutError
            If the server does not answer the probe (it is deaf: restart the app on the pad).
        """
        self.resyncs += 1
        self._desynced = False
        end = time.monotonic() + max(self.timeout, 1.0)

        def take() -> bool:
            if not self._lines:
                return False
            reply = self._lines.popleft()
            if not self._completion(reply) and self._owed:
                self._owed -= 1
            return True

        while self._owed and time.monotonic() < end:  # the late replies of the requests that timed out
            if not take():
                self._fill(end)
        self._owed = 0

        def drain() -> None:
            while time.monotonic() < end:
                while take():
                    pass
                if not self._fill(time.monotonic() + quiet):
                    return

        drain()
        self._send(codec.GET_JOINTS)
        while True:
            try:
                reply = self._readline(max(0.0, end - time.monotonic()) + self.timeout, "the resynchronisation probe")
            except DeviceTimeoutError:
                self._owed = 0
                raise DeviceTimeoutError(
                    "resynchronisation failed: the KST server does not answer "
                    "getJointsPositions (is it deaf? restart the app on the pad)"
                ) from None
            if self._completion(reply):
                continue
            try:
                codec.parse_values(reply, 7)
                break
            except KstReplyError:
                continue
        drain()
        log.info("KST replies resynchronised")

    def _main_thread(self, what: str) -> None:
        """Refuse requests the server's main thread would not answer now."""
        if self._motion is not None:
            raise KstStateError(
                f"{what}: the server answers it only after the running motion ends "
                "(use joint_positions() or streaming feedback)"
            )
        if self.mode != "idle":
            raise KstStateError(
                f"{what}: the server answers it only after {self.mode} stops "
                "(use the send_* feedback variants or joint_positions())"
            )

    # ================================================================== checks
    def _joints(self, q, what: str) -> np.ndarray:
        q = finite_joint_vector(q, 7, what).copy()
        self.model.check_limits(q=q, what=what, consequence="nothing was sent")
        return q

    def _velocities(self, qd, what: str) -> np.ndarray:
        qd = finite_joint_vector(qd, 7, what).copy()
        bad = np.flatnonzero(np.abs(qd) > self.model.qd_max)
        if bad.size:
            j = bad[0]
            raise JointLimitError(
                f"{what}: joint {j + 1} at {qd[j]:.6g} rad/s exceeds its limit "
                f"{self.model.qd_max[j]:.6g} rad/s; nothing was sent"
            )
        return qd

    def _reach(self) -> float:
        m = self.model
        return float(np.abs(m.d).sum() + np.abs(m.a).sum() + np.linalg.norm(m.tcp_offset[:3, 3])) + 0.05

    def _target_pose(self, T, what: str) -> np.ndarray:
        T = _pose(T, what)
        r = float(np.linalg.norm(T[:3, 3]))
        if r > self._reach():
            raise ModelError(
                f"{what}: TCP position {r:.4g} m from the base is beyond the robot's reach "
                f"({self._reach():.2f} m); this API takes metres, not millimetres"
            )
        return T

    def _speed(self, speed: float, what: str) -> float:
        speed = float(speed)
        if not (math.isfinite(speed) and 0 < speed <= MAX_CART_SPEED):
            raise ModelError(
                f"{what}: Cartesian speed must lie in (0, {MAX_CART_SPEED}] m/s, got {speed} "
                "(this API takes m/s, not mm/s)"
            )
        return speed

    @staticmethod
    def _rel(rel: float, what: str) -> float:
        rel = float(rel)
        if not (math.isfinite(rel) and 0 < rel <= 1):
            raise ModelError(f"{what}: relative joint speed must lie in (0, 1], got {rel}")
        return rel

    def _check_step(self, q: np.ndarray, what: str) -> None:
        """Refuse a streamed target that moves a joint faster than its limit. The time a step may take is
        the larger of the time since the last target and the stream's recent mean interval (so the jitter
        of a paced loop, one short interval after a long one, is not a jump), at least ``period``."""
        now = time.monotonic()
        if self._last_target is not None:
            interval = min(now - self._last_target_t, _MAX_STEP_TIME)
            elapsed = min(max(interval, self._interval, self.period), _MAX_STEP_TIME)
            self._interval += 0.2 * (interval - self._interval)
            step = np.abs(q - self._last_target)
            limit = self.model.qd_max * elapsed * _SPEED_SLACK
            bad = np.flatnonzero(step > limit)
            if bad.size:
                j = bad[0]
                raise JointLimitError(
                    f"{what}: joint {j + 1} would jump {step[j]:.4g} rad in {elapsed * 1e3:.1f} ms, "
                    f"above its speed limit {self.model.qd_max[j]:.4g} rad/s; nothing was sent"
                )
        self._last_target, self._last_target_t = q, now

    # ================================================================== getters
    def joint_positions(self) -> np.ndarray:
        """Measured joint positions (7,) [rad].

        While a servo or velocity mode streams, the reply to the last streamed target carries the
        joints; within two periods of it (this control cycle: ``step`` received it and then waited for
        the cycle) that measurement is returned without a request, so a controller's cycle costs one
        round trip less. Otherwise ``getJointsPositions`` asks (answered also during motions).
        """
        if self.mode in _STREAMING_MODES and time.monotonic() - self._stream_q_t <= 2.0 * self.period:
            return self._q_hist[-1][1].copy()
        q = self._values(codec.GET_JOINTS, 7, "getJointsPositions")
        self._note_q(q)
        return q

    def _note_q(self, q: np.ndarray) -> float:
        t = time.monotonic()
        self._q_hist.append((t, q))
        self._feedback_t = t
        return t

    def tcp_pose(self) -> np.ndarray:
        """TCP pose (4, 4) [m] in the base frame (``Eef_pos``)."""
        self._main_thread("Eef_pos")
        return codec.parse_pose_reply(self._exchange(codec.EEF_POS, "Eef_pos"))

    def tcp_position(self) -> np.ndarray:
        """TCP position (3,) [m] (KST ``getEEFCartesianPosition``)."""
        return self.tcp_pose()[:3, 3].copy()

    def tcp_rotation(self) -> np.ndarray:
        """TCP orientation as a rotation matrix (3, 3) (KST ``getEEFOrientationR``)."""
        return self.tcp_pose()[:3, :3].copy()

    def tcp_quaternion_wxyz(self) -> np.ndarray:
        """TCP orientation as a unit quaternion (w, x, y, z) (KST ``getEEFOrientationQuat``)."""
        return quaternion_wxyz_from_matrix(self.tcp_rotation())

    def _getter(self, data: bytes, n: int, what: str) -> np.ndarray:
        self._main_thread(what)
        reply = self._exchange(data, what)
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused {what} (nak)", what)
        return codec.parse_values(reply, n)

    def tcp_force(self) -> np.ndarray:
        """External force at the TCP (3,) [N], TCP frame (``Eef_force``)."""
        return self._getter(codec.EEF_FORCE, 3, "Eef_force")

    def tcp_moment(self) -> np.ndarray:
        """External moment at the TCP (3,) [N m], TCP frame (``Eef_moment``)."""
        return self._getter(codec.EEF_MOMENT, 3, "Eef_moment")

    def external_torques(self) -> np.ndarray:
        """External joint torques (7,) [N m] (``Torques_ext_J``; during streaming the ``*ExT`` variant)."""
        fb = self._streaming_feedback("external_torques")
        return fb if fb is not None else self._getter(codec.TORQUES_EXT, 7, "Torques_ext_J")

    def measured_torques(self) -> np.ndarray:
        """Measured joint torques (7,) [N m] (``Torques_m_J``; during streaming the ``*MT`` variant)."""
        fb = self._streaming_feedback("measured_torques")
        return fb if fb is not None else self._getter(codec.TORQUES_MEASURED, 7, "Torques_m_J")

    def measured_torque_at_joint(self, k: int) -> float:
        """Measured torque of joint k = 1..7 [N m]."""
        return float(self.measured_torques()[self._joint_index(k)])

    def external_torque_at_joint(self, k: int) -> float:
        """External torque of joint k = 1..7 [N m]."""
        return float(self.external_torques()[self._joint_index(k)])

    @staticmethod
    def _joint_index(k) -> int:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= int(k) <= 7:
            raise ModelError(f"joint number must be an int 1..7, got {k!r}")
        return int(k) - 1

    def input_pin(self, pin: int) -> bool:
        """State of a media-flange input (3, 4, 10, 13, 16) (``getPin<n>``)."""
        reply = self._exchange(codec.encode_get_pin(pin), f"getPin{pin}")
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused getPin{pin} (nak)", f"getPin{pin}")
        return codec.parse_pin_reply(reply)

    # ================================================================== setters
    def set_output(self, output, on: bool) -> None:
        """Media-flange output: ``"blue"`` (LED) or pin 1, 2, 11, 12 (``blueOn``, ``pin1on``, ...)."""
        data = codec.encode_set_output(output, bool(on))
        self._ack(data, data.decode().strip())

    def set_tool(self, T_flange_tcp) -> None:
        """Attach a tool on the server (``TFtrans``): later poses refer to this TCP; the model follows."""
        self._main_thread("TFtrans")
        T = _pose(T_flange_tcp, "tool")
        self._ack(codec.encode_tool(T), "TFtrans", main_thread=True)
        if not np.allclose(self.model.tool, T):
            self.model = self.model.with_tool(T)

    # ================================================================== PTP motions
    def _ptp(self, setup: list[tuple[bytes, str, bool]], trigger: bytes, wait: bool):
        self._main_thread(trigger.decode().strip())
        for data, what, main in setup:
            self._ack(data, what, main)
        what = trigger.decode().strip()
        self._ack(trigger, what)  # the immediate done
        self._motion, self._motion_result = what, None
        if wait:
            return self.wait_motion()
        return None

    def wait_motion(self, timeout: float | None = None) -> bool:
        """Block until the pending motion ends: True if it reached its goal, False if a torque condition
        interrupted it. Raises :class:`KstNakError` if the server failed it."""
        if self._motion is not None:
            what = self._motion
            timeout = self.motion_timeout if timeout is None else timeout
            while self._motion is not None:
                try:
                    reply = self._readline(timeout, f"the end of {what}")
                except DeviceTimeoutError:
                    self._owed -= 1  # the motion's end is tracked as pending, not as an owed reply
                    raise
                if not self._completion(reply):
                    log.warning("unexpected reply %r while waiting for the end of %s; ignored", reply[:80], what)
        result, self._motion_result = self._motion_result, None
        if result == codec.NAK:
            raise KstNakError("the KST server failed the motion (nak): unreachable, out of limits or refused", "")
        if result is None:
            return True
        if self.ack_delay:
            time.sleep(self.ack_delay)
        return result == codec.ACK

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
    def last_target(self) -> np.ndarray | None:
        """The joint target streamed last in this servo mode [rad] (the measured position at its start), or None."""
        return None if self._last_target is None else self._last_target.copy()

    @property
    def motion_pending(self) -> bool:
        return self._motion is not None

    def move_joints(self, q, rel_vel: float = 0.1, wait: bool = True):
        """Joint PTP to ``q`` (7,) [rad] at ``rel_vel`` (0, 1] of the joint speeds (``movePTPJointSpace``)."""
        q = self._joints(q, "PTP target")
        rel = self._rel(rel_vel, "movePTPJointSpace")
        return self._ptp(
            [(codec.encode_rel_vel(rel), "jRelVel", True), (codec.encode_joint_target(q), "jp", False)],
            codec.DO_PTP_JOINTS,
            wait,
        )

    def move_home(self, rel_vel: float = 0.1, wait: bool = True):
        """Joint PTP to all zeros (``movePTPHomeJointSpace``)."""
        return self.move_joints(HOME_POSITION, rel_vel, wait)

    def move_transport(self, rel_vel: float = 0.1, wait: bool = True):
        """Joint PTP to :data:`TRANSPORT_POSITION` (``movePTPTransportPositionJointSpace``)."""
        return self.move_joints(TRANSPORT_POSITION, rel_vel, wait)

    def move_line(self, T, speed: float = 0.05, wait: bool = True):
        """Straight line of the TCP to pose ``T`` (4, 4) [m] at ``speed`` [m/s] (``movePTPLineEEF``)."""
        T = self._target_pose(T, "line target")
        speed = self._speed(speed, "movePTPLineEEF")
        return self._ptp(
            [(codec.encode_cart_speed(speed), "jRelVel", True), (codec.encode_ptp_frame(T), "cArtixanPosition", False)],
            codec.DO_PTP_LINE,
            wait,
        )

    def move_line_relative(self, offset, frame: str = "base", speed: float = 0.05, wait: bool = True):
        """Straight line by ``offset`` (3,) [m] in the base frame or the TCP frame ("tool"), orientation
        kept (``movePTPLineEefRelBase`` / ``movePTPLineEefRelEef``)."""
        d = np.asarray(offset, dtype=float)
        if d.shape != (3,) or not np.isfinite(d).all() or np.linalg.norm(d) > 2 * self._reach():
            raise ModelError(f"offset must be a finite 3-vector in m within the robot's reach, got {offset!r}")
        if frame not in ("base", "tool"):
            raise ModelError(f"frame must be 'base' or 'tool', got {frame!r}")
        speed = self._speed(speed, "movePTPLineEefRel")
        trigger = codec.DO_PTP_REL_BASE if frame == "base" else codec.DO_PTP_REL_TOOL
        return self._ptp(
            [(codec.encode_cart_speed(speed), "jRelVel", True), (codec.encode_offset(d), "cArtixanPosition", False)],
            trigger,
            wait,
        )

    def move_circle(self, T_via, T_end, speed: float = 0.05, wait: bool = True):
        """Circular arc through ``T_via`` to ``T_end`` (positions; orientation start -> end)
        (``movePTPCirc1OrintationInter``)."""
        T_via, T_end = self._target_pose(T_via, "circle via frame"), self._target_pose(T_end, "circle end frame")
        speed = self._speed(speed, "movePTPCirc1OrintationInter")
        return self._ptp(
            [
                (codec.encode_cart_speed(speed), "jRelVel", True),
                (codec.encode_ptp_frame(T_via, "Circ1"), "cArtixanPositionCirc1", False),
                (codec.encode_ptp_frame(T_end, "Circ2"), "cArtixanPositionCirc2", False),
            ],
            codec.DO_PTP_CIRCLE,
            wait,
        )

    def _arc(self, theta: float, centre, axis) -> tuple[np.ndarray, np.ndarray]:
        return arc_frames(self.tcp_pose(), theta, centre, axis)

    def move_arc(self, theta: float, centre, axis, speed: float = 0.05, wait: bool = True):
        """Arc of ``theta`` [rad] about ``axis`` (3,) through ``centre`` (3,) [m], orientation kept (``movePTPArc_AC``)."""
        via, end = self._arc(theta, centre, axis)
        return self.move_circle(via, end, speed, wait)

    def _plane_arc(self, plane: str, theta: float, centre) -> tuple[np.ndarray, np.ndarray]:
        c2 = np.asarray(centre, dtype=float)
        if c2.shape != (2,):
            raise ModelError(f"the centre of an arc in the {plane} plane has 2 coordinates, got {c2.shape}")
        T0 = self.tcp_pose()
        c = T0[:3, 3].copy()
        i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[plane]
        c[i], c[j] = c2
        axis = {"xy": (0, 0, 1), "xz": (0, -1, 0), "yz": (1, 0, 0)}[plane]  # x->y, x->z, y->z turn positively
        return arc_frames(T0, theta, c, axis)

    def move_arc_in_plane(self, plane: str, theta: float, centre, speed: float = 0.05, wait: bool = True):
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
        poses = ellipse_poses(T0, semi_axes, plane, self._speed(speed, "movePTPEllipse"), stream_period)
        qs = track_poses(self.model, q0, poses, stream_period, "ellipse")
        self.stream_joint_path(qs[1:], stream_period)

    def stream_joint_path(self, path, dt: float) -> None:
        """Stream joint positions (k, 7) [rad] every ``dt`` s in DirectServo and stop
        (KST ``realTime_moveOnPathInJointSpace``)."""
        qs = np.asarray(path, dtype=float)
        if qs.ndim != 2 or qs.shape[1] != 7:
            raise ModelError(f"path must have shape (k, 7), got {qs.shape}")
        for k, q in enumerate(qs):
            self._joints(q, f"path point {k}")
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

    # ------------------------------------------------------------------ torque-conditional PTP
    def _conditions(self, conditions) -> list:
        if isinstance(conditions, dict):
            conditions = [(j, lo, hi) for j, (lo, hi) in conditions.items()]
        return list(conditions)

    def move_joints_conditional(self, q, rel_vel: float, conditions, wait: bool = True):
        """Joint PTP that stops when a joint's external torque leaves its range: ``conditions`` is
        ``{joint 1..7: (min, max)}`` [N m] or (joint, min, max) triples. Returns True if reached,
        False if interrupted (``movePTP_ConditionalTorque_JointSpace``)."""
        q = self._joints(q, "PTP target")
        data = codec.encode_torque_conditions("inJS", self._conditions(conditions))
        return self._ptp(
            [
                (codec.encode_rel_vel(self._rel(rel_vel, "conditional PTP")), "jRelVel", True),
                (codec.encode_joint_target(q), "jp", False),
            ],
            data,
            wait,
        )

    def move_line_conditional(self, T, speed: float, conditions, wait: bool = True):
        """Straight line that stops when a torque condition fires (``movePTP_ConditionalTorque_LineEEF``)."""
        T = self._target_pose(T, "line target")
        data = codec.encode_torque_conditions("inCS", self._conditions(conditions))
        return self._ptp(
            [
                (codec.encode_cart_speed(self._speed(speed, "conditional line")), "jRelVel", True),
                (codec.encode_ptp_frame(T), "cArtixanPosition", False),
            ],
            data,
            wait,
        )

    def move_line_relative_conditional(self, offset, speed: float, conditions, wait: bool = True):
        """Relative line in the base frame that stops when a torque condition fires
        (``movePTP_ConditionalTorque_LineEefRelBase``). Sent as an absolute line to the current pose +
        offset: the real server's ``doPTP!inCSRelBase`` would move to the offset as absolute coordinates."""
        T = self.tcp_pose()
        T[:3, 3] += np.asarray(offset, dtype=float).reshape(3)
        return self.move_line_conditional(T, speed, conditions, wait)

    def move_circle_conditional(self, T_via, T_end, speed: float, conditions, wait: bool = True):
        """Circle that stops when a torque condition fires (``movePTP_ConditionalTorque_Circ1OrientationInterpolation``).

        The simulated server runs the circle; the real LTS server runs a *joint* PTP to the last joint
        target on ``doPTP!CSCircle1``, so the client first sets that target to the current joints:
        on a real robot this then does not move (and returns True) instead of moving somewhere else.
        """
        T_via, T_end = self._target_pose(T_via, "circle via frame"), self._target_pose(T_end, "circle end frame")
        data = codec.encode_torque_conditions("CSCircle1", self._conditions(conditions))
        q_now = self.joint_positions()
        return self._ptp(
            [
                (codec.encode_cart_speed(self._speed(speed, "conditional circle")), "jRelVel", True),
                (codec.encode_joint_target(q_now), "jp", False),
                (codec.encode_ptp_frame(T_via, "Circ1"), "cArtixanPositionCirc1", False),
                (codec.encode_ptp_frame(T_end, "Circ2"), "cArtixanPositionCirc2", False),
            ],
            data,
            wait,
        )

    def move_arc_conditional(self, theta: float, centre, axis, speed: float, conditions, wait: bool = True):
        """Arc (as :meth:`move_arc`) that stops when a torque condition fires."""
        via, end = self._arc(theta, centre, axis)
        return self.move_circle_conditional(via, end, speed, conditions, wait)

    def move_arc_in_plane_conditional(
        self, plane: str, theta: float, centre, speed: float, conditions, wait: bool = True
    ):
        """Arc in a base plane (as :meth:`move_arc_in_plane`) that stops when a torque condition fires."""
        via, end = self._plane_arc(plane, theta, centre)
        return self.move_circle_conditional(via, end, speed, conditions, wait)

    # ================================================================== soft real-time streaming
    def _start(self, data: bytes, mode: str, what: str) -> None:
        self._main_thread(what)
        self._ack(data, what)
        self.mode = mode
        self._stream_q_t = -math.inf  # a new stream: its first joints are asked for
        q = self.joint_positions()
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
        stiffness. Sent with the server's spelling ``startSmartImpedneceJoints``."""
        mass = float(tool_mass)
        if not (math.isfinite(mass) and 0 <= mass < 10.0):
            raise ModelError(f"tool mass must lie in [0, 10) kg (Sunrise's load validation), got {tool_mass}")
        if not (0 <= c_trans <= 5000 and 0 <= c_rot <= 300 and c_null >= 0):
            raise ModelError(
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

    def _streaming_reply(self, data: bytes, feedback: str, what: str):
        size = codec.FEEDBACK_SIZE[feedback]
        if size == 0:
            if self._desynced:
                self.resync()
            self._send(data)
            return None
        reply = self._exchange(data, what)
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

    def send_joint_positions(self, q, feedback: str = "ack"):
        """Stream a joint target (7,) [rad] (servo or impedance mode; else it sets the next PTP target).

        ``feedback``: "ack" (``jp_``, returns None), "joints", "measured_torques", "external_torques"
        (7,), "pose" (4, 4), "force" (3,) [N] or "none" (``jf_``, no reply at all).
        """
        q = self._joints(q, "joint target")
        if self.mode in ("servo_joints", "impedance"):
            self._check_step(q, "joint target")
            self._cmd_q = q
        prefix = codec.JOINT_PREFIX.get(feedback)
        if prefix is None:
            raise ModelError(f"feedback must be one of {sorted(codec.JOINT_PREFIX)}, got {feedback!r}")
        return self._streaming_reply(codec.encode_joint_target(q, feedback), feedback, prefix)

    def send_pose(self, T, feedback: str = "ack"):
        """Stream a TCP pose (4, 4) [m] in DirectServo Cartesian mode (feedback as
        :meth:`send_joint_positions`; "ack" sends ``DcSeCarJP_`` and drops the joints)."""
        T = self._target_pose(T, "Cartesian target")
        if feedback == "ack":
            self._streaming_reply(codec.encode_cartesian_target(T, "joints"), "joints", "DcSeCarJP")
            return None
        prefix = codec.CARTESIAN_PREFIX.get(feedback)
        if prefix is None:
            raise ModelError(f"feedback must be one of {sorted(codec.CARTESIAN_PREFIX)}, got {feedback!r}")
        return self._streaming_reply(codec.encode_cartesian_target(T, feedback), feedback, prefix)

    def send_joint_velocities(self, qd, feedback: str = "ack"):
        """Stream joint velocities (7,) [rad/s] in velocity mode (feedback: "ack", "joints", "pose",
        "measured_torques", "external_torques")."""
        qd = self._velocities(qd, "joint velocities")
        prefix = codec.VELOCITY_PREFIX.get(feedback)
        if prefix is None:
            raise ModelError(f"feedback must be one of {sorted(codec.VELOCITY_PREFIX)}, got {feedback!r}")
        self._cmd_qd = qd
        return self._streaming_reply(codec.encode_joint_velocities(qd, feedback), feedback, prefix)

    def _streaming_feedback(self, kind: str):
        """A torque vector through the streaming channel when a servo mode is active (else None)."""
        if self.mode in ("servo_joints", "impedance") and self._cmd_q is not None:
            return self._streaming_reply(codec.encode_joint_target(self._cmd_q, kind), kind, "jp feedback")
        if self.mode == "velocity":
            return self._streaming_reply(codec.encode_joint_velocities(self._cmd_qd, kind), kind, "velJDC feedback")
        if self.mode == "servo_cartesian":
            raise KstStateError("torques in DirectServo Cartesian mode come with send_pose(..., feedback=...)")
        return None

    # ================================================================== the Robot protocol
    def time(self) -> float:
        """Seconds since the connection was opened (KST has no controller clock on the wire)."""
        return time.monotonic() - self._t0

    def latest_joint_positions(self) -> np.ndarray:
        """The newest joint feedback (7,) [rad] without a request.

        Raises
        ------
        StaleFeedbackError
            If it is older than ``stale_after`` (or there is none).
        """
        if not self._q_hist:
            raise StaleFeedbackError("no joint feedback received yet")
        age = time.monotonic() - self._feedback_t
        if age > self.stale_after:
            raise StaleFeedbackError(
                f"the newest joint feedback is {age * 1e3:.0f} ms old (limit "
                f"{self.stale_after * 1e3:.0f} ms): the stream stalled"
            )
        return self._q_hist[-1][1].copy()

    def joint_velocities(self) -> np.ndarray:
        """Joint velocities (7,) [rad/s] estimated from the last two joint feedbacks (KST sends none)."""
        if len(self._q_hist) < 2:
            self.joint_positions()
            time.sleep(self.period)
            self.joint_positions()
        (t0, q0), (t1, q1) = self._q_hist
        if time.monotonic() - t1 > self.stale_after:
            self.joint_positions()
            (t0, q0), (t1, q1) = self._q_hist
        return (q1 - q0) / max(t1 - t0, 1e-6)

    def flange_wrench(self) -> np.ndarray:
        """Force [N] and torque [N m] the flange exerts on the tool, flange frame (6,): minus the external
        wrench that the controller estimates from the external joint torques."""
        tau = self.external_torques()
        q = self._q_hist[-1][1] if self._q_hist else self.joint_positions()
        if self._flange_model is None or self._flange_model[0] is not self.model:  # the model or its tool changed
            self._flange_model = (self.model, self.model.with_tool(np.eye(4)))
        m = self._flange_model[1]
        T_fl = tcp_pose(m, q)
        J = jacobian(m, q)
        w, *_ = np.linalg.lstsq(J.T, tau, rcond=1e-6)
        R = T_fl[:3, :3]
        return -np.concatenate([R.T @ w[:3], R.T @ w[3:]])

    def command_joint_positions(self, q) -> None:
        """Joint target (7,) [rad] for the next ``step()``; enters DirectServo joints if idle."""
        q = self._joints(q, "command_joint_positions")
        if self.mode not in ("servo_joints", "impedance"):
            if self.mode != "idle":
                self.stop_servo()
            self.start_joint_servo()
        self._check_step(q, "command_joint_positions")
        self._cmd_q = q

    def command_joint_velocities(self, qd) -> None:
        """Joint velocities (7,) [rad/s] for the next ``step()``; enters velocity mode if idle."""
        qd = self._velocities(qd, "command_joint_velocities")
        if self.mode != "velocity":
            if self.mode != "idle":
                self.stop_servo()
            self.start_velocity_control()
        self._cmd_qd = qd

    def set_digital_output(self, index: int, value: bool) -> None:
        """Digital output 0..3 = media-flange pins 1, 2, 11, 12."""
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= int(index) < 4:
            raise ModelError(f"digital output index must be 0..3 (flange pins 1, 2, 11, 12), got {index!r}")
        self.set_output(codec.OUTPUT_PINS[int(index)], value)

    def step(self) -> None:
        """Send the current command with joint feedback and wait for the next period."""
        due = getattr(self, "_next_step", None)
        if self.mode in ("servo_joints", "impedance") and self._cmd_q is not None:
            self._streaming_reply(codec.encode_joint_target(self._cmd_q, "joints"), "joints", "jpJP")
        elif self.mode == "velocity":
            self._streaming_reply(codec.encode_joint_velocities(self._cmd_qd, "joints"), "joints", "velJDCJP")
        else:
            self.joint_positions()
        now = time.perf_counter()
        due = now + self.period if due is None or now - due > 5 * self.period else due + self.period
        if due > now:
            time.sleep(due - now)
        self._next_step = due

    # ================================================================== general purpose (local)
    def gen_DirectKinematics(self, q) -> tuple[np.ndarray, np.ndarray]:
        """TCP pose (4, 4) [m] and geometric Jacobian (6, 7) at the TCP, base frame."""
        return tcp_pose_and_jacobian(self.model, q)

    def gen_partialJacobian(self, q, link: int, point) -> np.ndarray:
        """Jacobian (6, 7) of ``point`` (3,) [m] given in the frame of ``link`` (1..7)."""
        return jacobian(self.model, q, link=link, point=point)

    def gen_InverseKinematics(self, q0, T, **kwargs):
        """Joint positions reaching TCP pose ``T`` from ``q0`` (see :func:`safecobot.kinematics.inverse`)."""
        return inverse(self.model, T, q0, **kwargs)

    def gen_MassMatrix(self, q) -> np.ndarray:
        return mass_matrix(self.model, q)

    def gen_CoriolisMatrix(self, q, qd) -> np.ndarray:
        """C (7, 7) with ``C qd`` = all velocity torques (Coriolis and centrifugal)."""
        return coriolis_matrix(self.model, q, qd)

    def gen_CentrifugalMatrix(self, q) -> np.ndarray:
        """Cc (7, 7) with ``Cc[k, i] = c_ii^k``: ``Cc @ qd**2`` is the centrifugal part of the velocity torques."""
        G = christoffel(self.model, q)
        return np.einsum("kii->ki", G).copy()

    def gen_GravityVector(self, q) -> np.ndarray:
        return gravity_torques(self.model, q)

    def gen_InverseDynamics(self, q, qd, qdd) -> np.ndarray:
        return inverse_dynamics(self.model, q, qd, qdd)

    def gen_DirectDynamics(self, q, qd, tau) -> np.ndarray:
        return forward_dynamics(self.model, q, qd, tau)

    def gen_NullSpaceMatrix(self, q) -> np.ndarray:
        """``I - J^+ J`` (7, 7) of the TCP Jacobian."""
        return null_space_projector(jacobian(self.model, q))

    # ================================================================== physical interaction
    def start_hand_guiding(self) -> None:
        """KUKA hand-guiding until the flange button ends it (``startHandGuiding``; LTS server: returns at once)."""
        self._main_thread("handGuiding")
        self._send(codec.HAND_GUIDING)
        self._check_word(self._readline(self.motion_timeout, "handGuiding"), codec.ACK, "handGuiding")

    def start_precise_hand_guiding(self, tool_mass: float, tool_com) -> None:
        """KST's precise hand-guiding (``startPreciseHandGuiding``) with the tool's mass [kg] and COM (3,)
        [m, flange frame]; the variant follows the model (1 = 7 R800, 2 = 14 R820)."""
        self._main_thread("preciseHandGuiding")
        mass = float(tool_mass)
        com = np.asarray(tool_com, dtype=float)
        if not (math.isfinite(mass) and mass >= 0) or com.shape != (3,) or np.linalg.norm(com) > 0.5:
            raise ModelError("precise hand-guiding needs a tool mass >= 0 kg and a COM (3,) within 0.5 m of the flange")
        variant = 1 if self.model.name.startswith("iiwa7") else 2
        data = codec.encode_precise_hand_guiding(variant, mass * 9.81, com)
        self._send(data)
        self._check_word(self._readline(self.motion_timeout, "preciseHandGuiding"), codec.ACK, "preciseHandGuiding")

    def event_at_double_hit(self) -> None:
        """Default event of :meth:`wait_double_hit` (KST ``eventFunctionAtDoubleHit``): logs it."""
        log.info("double hit detected at the end-effector")

    def wait_double_hit(
        self,
        callback=None,
        axis: int = 2,
        timeout: float | None = None,
        detector: DoubleHitDetector | None = None,
        poll: float = 0.005,
    ) -> bool:
        """Poll the TCP force until the operator taps the tool twice along ``axis`` (0, 1, 2 = TCP x, y, z),
        then call ``callback`` (default :meth:`event_at_double_hit`). Returns False on ``timeout`` [s]
        (``performEventFunctionAtDoubleHit``)."""
        if axis not in (0, 1, 2):
            raise ModelError(f"axis must be 0, 1 or 2, got {axis!r}")
        det = detector or DoubleHitDetector()
        t0 = time.monotonic()
        while timeout is None or time.monotonic() - t0 < timeout:
            f = self.tcp_force()
            if det.feed(f[axis], time.monotonic() - t0):
                (callback or self.event_at_double_hit)()
                return True
            time.sleep(poll)
        return False

    def move_line_wait_double_hit(
        self,
        T,
        speed: float = 0.05,
        torque_limit: float = 10.0,
        conditions=None,
        axis: int = 2,
        max_interruptions: int = 10,
        timeout: float | None = None,
    ) -> bool:
        """Line that stops on contact (external torque beyond ``torque_limit`` N m on any joint, or
        ``conditions``), waits until the contact is released and the operator taps the tool twice along
        ``axis``, and goes on once the second tap is released too (a motion resumed under the hand
        would stop on it again); True once the target is reached, False if the contact is not
        released or no double hit came within ``timeout`` s (``moveWaitForDTWhenInterrupted``)."""
        if conditions is None:
            if not torque_limit > 0:
                raise ModelError(f"torque_limit must be > 0 N m, got {torque_limit}")
            conditions = [(j, -torque_limit, torque_limit) for j in range(1, 8)]
        for _ in range(int(max_interruptions) + 1):
            baseline = float(self.tcp_force()[axis])
            if self.move_line_conditional(T, speed, conditions):
                return True
            det = DoubleHitDetector(baseline=baseline)
            deadline = None if timeout is None else time.monotonic() + timeout
            if not (
                self._released(axis, baseline, 0.5 * det.threshold, deadline)
                and self.wait_double_hit(
                    axis=axis, detector=det, timeout=None if deadline is None else max(0.0, deadline - time.monotonic())
                )
                and self._released(axis, baseline, 0.5 * det.threshold, deadline)
            ):
                return False
        return False

    def _released(self, axis: int, baseline: float, band: float, deadline: float | None) -> bool:
        """Poll the TCP force until it is within ``band`` N of ``baseline`` along ``axis`` (the hand is
        off the tool); False if ``deadline`` (time.monotonic) passes first."""
        while abs(self.tcp_force()[axis] - baseline) > band:
            if deadline is not None and time.monotonic() > deadline:
                return False
            time.sleep(0.005)
        return True


# ====================================================================== KST names
def _nb(name: str):
    target = getattr(KstClient, name)

    def f(self, *args, **kwargs):
        kwargs["wait"] = False
        return target(self, *args, **kwargs)

    f.__doc__ = f"Non-blocking :meth:`{name}` (returns after the ACK; poll ``nonBlocking_isGoalReached``)."
    return f


def _plane(name: str, plane: str, nonblocking: bool = False):
    target = getattr(KstClient, name)

    def f(self, theta, centre, *args, **kwargs):
        if nonblocking:
            kwargs["wait"] = False
        return target(self, plane, theta, centre, *args, **kwargs)

    f.__doc__ = f":meth:`{name}` in the {plane} plane."
    return f


def _fb(name: str, feedback: str):
    target = getattr(KstClient, name)

    def f(self, x):
        return target(self, x, feedback=feedback)

    f.__doc__ = f":meth:`{name}` with feedback={feedback!r}."
    return f


def _setter(output, on: bool):
    def f(self):
        self.set_output(output, on)

    return f


def _pin(n: int):
    def f(self):
        return self.input_pin(n)

    return f


_ALIASES = {
    # networking
    "net_establishConnection": "connect",
    "netEstablishConnection": "connect",
    "net_turnOffServer": "close",
    "netTurnOffServer": "close",
    "net_pingIIWA": "ping",
    "net_updateDelay": "update_delay",
    # soft real-time
    "realTime_startDirectServoJoints": "start_joint_servo",
    "realTime_stopDirectServoJoints": "stop_servo",
    "realTime_startDirectServoCartesian": "start_cartesian_servo",
    "realTime_stopDirectServoCartesian": "stop_servo",
    "realTime_startVelControlJoints": "start_velocity_control",
    "realTime_stopVelControlJoints": "stop_servo",
    "realTime_startImpedanceJoints": "start_impedance",
    "realTime_stopImpedanceJoints": "stop_servo",
    "realTime_moveOnPathInJointSpace": "stream_joint_path",
    "sendJointsPositions": "send_joint_positions",
    "sendEEfPosition": "send_pose",
    "sendJointsVelocities": "send_joint_velocities",
    # PTP
    "movePTPJointSpace": "move_joints",
    "movePTPHomeJointSpace": "move_home",
    "movePTPTransportPositionJointSpace": "move_transport",
    "movePTPLineEEF": "move_line",
    "movePTPCirc1OrintationInter": "move_circle",
    "movePTPCirc1OrientationInterpolation": "move_circle",
    "movePTPArc_AC": "move_arc",
    "nonBlocking_isGoalReached": "is_goal_reached",
    "movePTP_ConditionalTorque_JointSpace": "move_joints_conditional",
    "movePTP_ConditionalTorque_LineEEF": "move_line_conditional",
    "movePTP_ConditionalTorque_LineEefRelBase": "move_line_relative_conditional",
    "movePTP_ConditionalTorque_Circ1OrientationInterpolation": "move_circle_conditional",
    "movePTP_ConditionalTorque_Arc_AC": "move_arc_conditional",
    # getters
    "getJointsPos": "joint_positions",
    "getEEFPos": "tcp_pose",
    "getEEF_Force": "tcp_force",
    "getEEF_Moment": "tcp_moment",
    "getEEFCartesianPosition": "tcp_position",
    "getEEFCartizianPosition": "tcp_position",
    "getEEFCartesianOrientation": "tcp_rotation",
    "getEEFCartizianOrientation": "tcp_rotation",
    "getEEFOrientationR": "tcp_rotation",
    "getEEFOrientationQuat": "tcp_quaternion_wxyz",
    "getJointsExternalTorques": "external_torques",
    "getJointsMeasuredTorques": "measured_torques",
    "getMeasuredTorqueAtJoint": "measured_torque_at_joint",
    "getExternalTorqueAtJoint": "external_torque_at_joint",
    # general purpose (thesis / MATLAB spellings)
    "directKinematics": "gen_DirectKinematics",
    "gen_partialJacobeian": "gen_partialJacobian",
    "gen_partialJacobean": "gen_partialJacobian",
    # physical interaction
    "startHandGuiding": "start_hand_guiding",
    "startPreciseHandGuiding": "start_precise_hand_guiding",
    "preciseHandGuiding": "start_precise_hand_guiding",
    "performEventFunctionAtDoubleHit": "wait_double_hit",
    "eventFunctionAtDoubleHit": "event_at_double_hit",
    "moveWaitForDTWhenInterrupted": "move_line_wait_double_hit",
}
for _alias, _target in _ALIASES.items():
    setattr(KstClient, _alias, getattr(KstClient, _target))

for _alias, _target in {
    "nonBlocking_movePTPJointSpace": "move_joints",
    "nonBlocking_movePTPHomeJointSpace": "move_home",
    "nonBlocking_movePTPTransportPositionJointSpace": "move_transport",
    "nonBlocking_movePTPLineEEF": "move_line",
    "nonBlocking_movePTPArc_AC": "move_arc",
    "nonBlocking_movePTPCirc1OrientationInterpolation": "move_circle",
}.items():
    setattr(KstClient, _alias, _nb(_target))

for _p in ("XY", "XZ", "YZ"):
    setattr(KstClient, f"movePTPArc{_p}_AC", _plane("move_arc_in_plane", _p.lower()))
    setattr(KstClient, f"nonBlocking_movePTPArc{_p}_AC", _plane("move_arc_in_plane", _p.lower(), True))
    setattr(KstClient, f"movePTP_ConditionalTorque_Arc{_p}_AC", _plane("move_arc_in_plane_conditional", _p.lower()))
    setattr(
        KstClient,
        f"movePTPEllipse{_p}",
        (lambda plane: lambda self, semi_axes, speed=0.05: self.move_ellipse(semi_axes, plane, speed))(_p.lower()),
    )

KstClient.movePTPLineEefRelBase = lambda self, offset, speed=0.05, wait=True: self.move_line_relative(
    offset, "base", speed, wait
)
KstClient.movePTPLineEefRelEef = lambda self, offset, speed=0.05, wait=True: self.move_line_relative(
    offset, "tool", speed, wait
)
KstClient.movePTP_ConditionalTorque_HomeJointSpace = lambda self, rel_vel, conditions: self.move_joints_conditional(
    HOME_POSITION, rel_vel, conditions
)
KstClient.movePTP_ConditionalTorque_TransportPositionJointSpace = lambda self, rel_vel, conditions: (
    self.move_joints_conditional(TRANSPORT_POSITION, rel_vel, conditions)
)

for _alias, _fbk in {
    "sendJointsPositionsGetMTorque": "measured_torques",
    "sendJointsPositionsMTorque": "measured_torques",
    "sendJointsPositionsGetExTorque": "external_torques",
    "sendJointsPositionsExTorque": "external_torques",
    "sendJointsPositionsGetActualJpos": "joints",
    "sendJointsPositionsGetActualEEFpos": "pose",
    "sendJointsPositionsGetEEF_Force_rel_EEF": "force",
}.items():
    setattr(KstClient, _alias, _fb("send_joint_positions", _fbk))
for _alias, _fbk in {
    "sendEEfPositionGetMTorque": "measured_torques",
    "sendEEfPositionMTorque": "measured_torques",
    "sendEEfPositionGetExTorque": "external_torques",
    "sendEEfPositionExTorque": "external_torques",
    "sendEEfPositionGetActualJpos": "joints",
    "sendEEfPositionGetActualEEFpos": "pose",
    "sendEEfPositionGetEEF_Force_rel_EEF": "force",
}.items():
    setattr(KstClient, _alias, _fb("send_pose", _fbk))
for _alias, _fbk in {
    "sendJointsVelocitiesExTorques": "external_torques",
    "sendJointsVelocitiesMTorques": "measured_torques",
    "sendJointsVelocitiesGetActualJpos": "joints",
    "sendJointsVelocitiesGetActualEEfPos": "pose",
}.items():
    setattr(KstClient, _alias, _fb("send_joint_velocities", _fbk))
for _o in ("blue", 1, 2, 11, 12):
    _n = "Blue" if _o == "blue" else f"Pin{_o}"
    setattr(KstClient, f"set{_n}On", _setter(_o, True))
    setattr(KstClient, f"set{_n}Off", _setter(_o, False))
for _i in codec.INPUT_PINS:
    setattr(KstClient, f"getPin{_i}State", _pin(_i))

#: Every KST / iiwaPy3 method name the client answers to.
KST_NAMES = tuple(sorted(n for n in dir(KstClient) if not n.startswith("_") and any(c.isupper() for c in n)))

__all__ = ["KstClient", "KST_NAMES", "TRANSPORT_POSITION", "HOME_POSITION"]
