"""A simulated KUKA Sunrise Toolbox server (``MatlabToolboxServer``) on TCP, backed by any Robot.

It answers as the KST 1.7 LTS server does (its threads, commands and replies; docs/kst.md), so our
:class:`~.client.KstClient`, the original iiwaPy3 and the MATLAB KST class work against it unchanged:

* **two threads share the work like the real server's.** The *reader* thread (the real
  ``BackgroundTask``) reads lines and answers the fast commands at once - streaming targets and
  their feedback, ``getJointsPositions``, pins, ``stopDirectServoJoints`` - also during motions and
  servo modes. Everything else goes to the *main* thread, which answers only while idle: during a
  PTP or a servo mode those commands wait and are answered, in order, when it ends.
* a PTP trigger gets ``done`` at once and a second ``done`` (or ``interrupted``, or ``nak`` if the
  motion failed) when the motion ends, at least ``min_reply_gap`` later, so that the two never
  arrive in one ``recv`` (iiwaPy3 cannot split them). Motions take the time of jerk-limited
  profiles (:mod:`.motion`); the robot is stepped in real time by :class:`~.controller.SunriseController`.
* every reply is one ``sendall``; numbers are printed as Java does; ``getPin*`` answers ``1\\n\\n``.
* an impedance stop answers ``done`` twice after the real server's spelling
  ``startSmartImpedneceJoints`` (MATLAB, iiwaPy, our client) and once after iiwaPy3's
  ``startSmartImpedanceJoints`` (which reads one), unless ``impedance_stop`` says otherwise.

Where the real server hangs or goes deaf - an unknown command, a number it cannot parse, a
command without a handler, a target outside the joint limits - this one answers ``nak``, logs why
(logger ``safecobot.interfaces.kst.server``) and keeps serving. Unlike the real one it binds to
loopback unless told otherwise, and accepts a new client after one leaves (the real server ends
after its one client). ``DcSeCarW_`` (sent by iiwaPy3's and MATLAB's ``sendEEfPosition``, unhandled
by the real server) is treated like ``DcSeCar_`` and acknowledged with ``done``.
"""

from __future__ import annotations

import contextlib
import logging
import math
import queue
import socket
import threading
import time

import numpy as np

from ...errors import ConfigurationError, FramingError, ProtocolError, SafecobotError
from ...robots.protocol import Robot
from .._lifecycle import ServerLifecycle, bind_listener
from . import codec
from .codec import Command, format_pose, format_values, parse_command, pose_from_wire
from .controller import Mode, MotionResult, SunriseController
from .framing import DEFAULT_MAX_LINE, LineSplitter
from .motion import plan_circle, plan_joint_ptp, plan_line, relative_target

log = logging.getLogger(__name__)

#: Smallest time between the two replies of a PTP trigger [s] (the original iiwaPy3 client needs them apart).
MIN_REPLY_GAP = 0.06
#: Largest tool centre-of-mass distance for precise hand-guiding [m] and impedance tool mass [kg].
MAX_COM_NORM, MAX_TOOL_MASS = 0.5, 10.0
#: Outputs of the media flange -> digital output index of the Robot protocol.
OUTPUT_INDEX = {"pin1": 0, "pin2": 1, "pin11": 2, "pin12": 3}


class _Session:
    """One connected client: its socket, the lock that keeps replies whole, and its state."""

    def __init__(self, sock: socket.socket, peer) -> None:
        self.sock = sock
        self.peer = f"{peer[0]}:{peer[1]}" if isinstance(peer, tuple) else str(peer)
        self.send_lock = threading.Lock()
        self.closed = threading.Event()
        self.impedance_spelling = ""
        self.replies = 0
        self.naks = 0

    def send(self, text: str) -> None:
        """One reply, one ``sendall`` (``text`` includes its line end)."""
        if self.closed.is_set():
            return
        with self.send_lock:
            try:
                self.sock.sendall(text.encode("ascii"))
                self.replies += 1
            except OSError as exc:
                log.info("client %s: send failed (%s)", self.peer, exc)
                self.closed.set()


class KstServer(ServerLifecycle):
    """Simulated KST server.

    Parameters
    ----------
    robot : Robot
        The robot behind the server (e.g. the twin; see ``safecobot serve kst``). The server's
        controller thread steps it in real time and is the only code that touches it.
    host : str
        Address to bind (default loopback: the simulator is not exposed on a network by accident).
    port : int
        TCP port (30001 as the real server; 0 picks a free one, see :attr:`address`).
    impedance_stop : {"auto", "faithful", "lenient"}
        Replies to ``stopDirectServoJoints`` in impedance mode: two ``done`` (faithful), one (lenient),
        or by the start command's spelling (auto, see the module docstring).
    min_reply_gap : float
        Smallest gap between the two replies of a PTP trigger [s].
    limiter : {"lts", "none"}
        DirectServo joint displacement limiter (:class:`~.controller.SunriseController`).
    max_line : int
        Longest accepted request line [bytes]; longer ones are answered ``nak``.
    """

    def __init__(
        self,
        robot: Robot,
        host: str = "127.0.0.1",
        port: int = codec.DEFAULT_PORT,
        *,
        impedance_stop: str = "auto",
        min_reply_gap: float = MIN_REPLY_GAP,
        limiter: str = "lts",
        max_line: int = DEFAULT_MAX_LINE,
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ConfigurationError(f"port must be an int in 0..65535, got {port!r}")
        if impedance_stop not in ("auto", "faithful", "lenient"):
            raise ConfigurationError(f"impedance_stop must be 'auto', 'faithful' or 'lenient', got {impedance_stop!r}")
        if robot.model.n != 7:
            raise ConfigurationError(f"the KST protocol carries 7 joints; this robot has {robot.model.n}")
        self.controller = SunriseController(robot, limiter=limiter)
        self.model = robot.model
        self._bind = (host, port)
        self.impedance_stop = impedance_stop
        self.min_reply_gap = float(min_reply_gap)
        self.max_line = int(max_line)
        self._listener: socket.socket | None = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._main_queue: queue.Queue = queue.Queue()
        self._session: _Session | None = None
        self.rel_vel: float | None = None  # KST jRelVel
        self.ptp_frame: np.ndarray | None = None  # EEFpos (6 wire values)
        self.circ1: np.ndarray | None = None
        self.circ2: np.ndarray | None = None
        self.sessions = 0
        self.naks = 0
        self.mode_changes = 0

    # ------------------------------------------------------------------ lifecycle
    @property
    def address(self) -> tuple[str, int]:
        """(host, port) the server listens on (the real port when constructed with port 0)."""
        return self._bind if self._listener is None else self._listener.getsockname()[:2]

    @property
    def running(self) -> bool:
        return bool(self._threads) and not self._stop.is_set()

    @property
    def connected(self) -> bool:
        return self._session is not None and not self._session.closed.is_set()

    def start(self) -> KstServer:
        """Bind, start the controller, the accept loop and the main thread (returns self)."""
        if self._threads:
            return self
        listener = bind_listener(self._bind, 4)
        listener.settimeout(0.2)
        self._listener = listener
        self._stop.clear()
        self.controller.start()
        self._threads = [
            threading.Thread(target=self._accept_loop, name="kst-accept", daemon=True),
            threading.Thread(target=self._main_loop, name="kst-main", daemon=True),
        ]
        for t in self._threads:
            t.start()
        log.info("KST simulator listening on %s:%d", *self.address)
        return self

    def stop(self, timeout: float = 2.0) -> None:
        """Stop every thread and close every socket (idempotent)."""
        if not self._threads:
            return
        self._stop.set()
        s = self._session
        if s is not None:
            self._end_session(s, "server stopping")
        self.controller.stop()
        for t in self._threads:
            if t is not threading.current_thread():
                t.join(timeout)
        self._threads = []
        if self._listener is not None:
            self._listener.close()
        self._listener = None

    # ------------------------------------------------------------------ accepting
    def _accept_loop(self) -> None:
        while not self._stop.is_set():
            listener = self._listener
            if listener is None:  # stopped
                break
            try:
                sock, peer = listener.accept()
            except TimeoutError:
                continue
            except OSError:
                break
            old = self._session
            if old is not None:
                old.closed.wait(0.5)  # a client that just sent end or closed is still being wound up
            if self.connected:
                log.warning("refusing %s: a client is connected already (the KST server serves one)", peer)
                sock.close()
                continue
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.settimeout(0.2)
            session = _Session(sock, peer)
            self._session = session
            self.sessions += 1
            log.info("client %s connected", session.peer)
            threading.Thread(target=self._read_loop, args=(session,), name="kst-reader", daemon=True).start()

    def _end_session(self, s: _Session, why: str) -> None:
        if s.closed.is_set() and self._session is not s:
            return
        s.closed.set()
        with contextlib.suppress(OSError):
            s.sock.close()
        if self.controller.leave_mode():
            log.info("servo mode ended because the client left")
        if self._session is s:
            self._session = None
        log.info("client %s disconnected: %s (%d replies, %d nak)", s.peer, why, s.replies, s.naks)

    # ------------------------------------------------------------------ the reader thread (BackgroundTask)
    def _read_loop(self, s: _Session) -> None:
        splitter = LineSplitter(self.max_line)
        while not self._stop.is_set() and not s.closed.is_set():
            try:
                data = s.sock.recv(65536)
            except TimeoutError:
                continue
            except OSError as exc:
                self._end_session(s, f"receive failed: {exc}")
                return
            if not data:
                self._end_session(s, "closed by the client")
                return
            for item in splitter.feed(data):
                if isinstance(item, FramingError):
                    self._nak(s, f"{item}", "")
                elif item.strip():
                    try:
                        self._dispatch(s, item)
                    except Exception:  # a bug triggered by one line must not make us deaf
                        log.exception("internal error handling %r", item[:80])
                        self._nak(s, "internal error", item)
                if s.closed.is_set():
                    return

    def _nak(self, s: _Session, why: str, text: str) -> None:
        s.naks += 1
        self.naks += 1
        shown = text if len(text) <= 80 else text[:80] + "..."
        log.warning("client %s: nak for %r: %s", s.peer, shown, why)
        s.send("nak\n")

    def _dispatch(self, s: _Session, text: str) -> None:
        try:
            cmd = parse_command(text)
        except ProtocolError as exc:
            self._nak(s, str(exc), text)
            return
        if cmd.thread == "M":
            self._main_queue.put((s, cmd))
            return
        try:
            self._background(s, cmd)
        except SafecobotError as exc:
            self._nak(s, str(exc), text)

    def _feedback(self, s: _Session, kind: str) -> None:
        snap = self.controller.snapshot()
        if kind == "done":
            s.send("done\n")
        elif kind == "ExT":
            s.send(format_values(snap.tau_external) + "\n")
        elif kind == "MT":
            s.send(format_values(snap.tau_measured) + "\n")
        elif kind == "EEfP":
            s.send(format_pose(snap.tcp) + "\n")
        elif kind == "JP":
            s.send(format_values(snap.q) + "\n")
        elif kind == "EEfFrelEEF":
            s.send(format_values(snap.tcp_wrench()[:3]) + "\n")

    def _background(self, s: _Session, cmd: Command) -> None:
        name, v, ctl = cmd.name, np.array(cmd.values), self.controller
        if name == "end":
            log.info("client %s sent end", s.peer)
            self._end_session(s, "end")
            return
        if name.startswith("jp") or name == "jf":
            ctl.set_joint_target(v)
            if name != "jf":
                self._feedback(s, {"jp": "done"}.get(name, name[2:]))
            return
        if name.startswith("velJDC"):
            ctl.set_joint_velocity(v)
            self._feedback(s, name[6:] or "done")
            return
        if name.startswith("DcSeCar"):
            ctl.set_cartesian_target(pose_from_wire(v))
            suffix = name[7:]
            if suffix:
                self._feedback(s, "done" if suffix == "W" else suffix)
            return
        if name == "cArtixanPosition":
            self.ptp_frame = v
        elif name == "cArtixanPositionCirc1":
            self.circ1 = v
        elif name == "cArtixanPositionCirc2":
            self.circ2 = v
        elif name == "stopDirectServoJoints":
            ctl.leave_mode()
        elif name == "getJointsPositions":
            self._feedback(s, "JP")
            return
        elif name.startswith("getPin"):
            s.send("1\n\n")  # the universal/noFlange LTS server always reads 1
            return
        elif name in ("blueOn", "blueOff"):
            pass  # no LED on the universal flange (LTS: a no-op)
        elif name.startswith("pin"):
            on = name.endswith("on")
            ctl.set_digital_output(OUTPUT_INDEX[name[:-2] if on else name[:-3]], on)
        s.send("done\n")

    # ------------------------------------------------------------------ the main thread
    def _main_loop(self) -> None:
        while not self._stop.is_set():
            try:
                s, cmd = self._main_queue.get(timeout=0.2)
            except queue.Empty:
                continue
            if s.closed.is_set():
                log.info("dropping %r of client %s, which has left", cmd.text[:60], s.peer)
                continue
            try:
                self._main(s, cmd)
            except SafecobotError as exc:
                self._nak(s, str(exc), cmd.text)
            except Exception:
                log.exception("internal error in the main thread handling %r", cmd.text[:80])
                self._nak(s, "internal error", cmd.text)

    def _main(self, s: _Session, cmd: Command) -> None:
        name, v, ctl = cmd.name, cmd.values, self.controller
        snap = ctl.snapshot()
        if name == "Eef_pos":
            s.send(format_pose(snap.tcp) + "\n")
        elif name == "Eef_force":
            s.send(format_values(snap.tcp_wrench()[:3]) + "\n")
        elif name == "Eef_moment":
            s.send(format_values(snap.tcp_wrench()[3:]) + "\n")
        elif name == "Torques_ext_J":
            s.send(format_values(snap.tau_external) + "\n")
        elif name == "Torques_m_J":
            s.send(format_values(snap.tau_measured) + "\n")
        elif name == "jRelVel":
            if not (math.isfinite(v[0]) and v[0] > 0):
                raise ProtocolError(f"jRelVel must be > 0, got {v[0]}")
            self.rel_vel = v[0]
            s.send("done\n")
        elif name == "TFtrans":
            if len(v) != 6:
                raise ProtocolError(
                    f"TFtrans takes 6 values (x, y, z mm, a, b, c rad), got {len(v)} "
                    "(the real server terminates here; this one keeps the old tool)"
                )
            ctl.set_tool(pose_from_wire(v))
            s.send("done\n")
        elif name in (
            "startDirectServoJoints",
            "stDcEEf",
            "stVelDcJoint",
            "startSmartImpedneceJoints",
            "startSmartImpedanceJoints",
        ):
            self._servo(s, name, v)
        elif name == "handGuiding":
            s.send("done\n")  # LTS/noFlange: no hand-guiding button, an immediate done
        elif name.startswith("preciseHandGuiding"):
            w, com = v[0], np.array(v[1:])
            if w > 0 or np.linalg.norm(com) > MAX_COM_NORM:
                raise ProtocolError(
                    f"precise hand-guiding needs weight <= 0 N (sent negated) and a COM within "
                    f"{MAX_COM_NORM} m of the flange; got {w} N, |COM| {np.linalg.norm(com):.3g} m"
                )
            s.send("done\n")  # LTS: no green button, an immediate done
        elif name.startswith("doPTP"):
            self._ptp(s, name, v)
        else:  # pragma: no cover - parse_command knows no other main-thread command
            raise ProtocolError(f"no handler for {name}")

    def _servo(self, s: _Session, name: str, v) -> None:
        ctl = self.controller
        mode = {
            "startDirectServoJoints": Mode.SERVO_JOINTS,
            "stDcEEf": Mode.SERVO_CARTESIAN,
            "stVelDcJoint": Mode.VELOCITY,
        }.get(name, Mode.IMPEDANCE)
        if mode is Mode.IMPEDANCE:
            vals = list(v) + [0.0] * (7 - len(v))
            if len(v) != 7:
                log.warning(
                    "impedance start with %d values instead of 7: the missing ones are 0 (as the real server does)",
                    len(v),
                )
            mass, c_trans, c_rot, c_null = vals[0], vals[4], vals[5], vals[6]
            com_m = np.array(vals[1:4]) / codec.MM_PER_M
            if (
                len(v) > 7
                or not 0 <= mass < MAX_TOOL_MASS
                or np.linalg.norm(com_m) > MAX_COM_NORM
                or min(c_trans, c_rot, c_null) < 0
            ):
                raise ProtocolError(
                    f"impedance start refused: tool mass must lie in [0, {MAX_TOOL_MASS}) kg "
                    f"(Load Mass Validation), |COM| <= {MAX_COM_NORM} m, stiffnesses >= 0 and at most 7 "
                    f"values; got {list(v)}"
                )
            s.impedance_spelling = name
        ctl.enter(mode)  # before the reply: a client may stream at once, and one that leaves ends the mode
        s.send("done\n")
        self.mode_changes += 1
        log.info("client %s: %s started", s.peer, mode.value)
        ctl.wait_mode_end(s.closed)
        if s.closed.is_set() and ctl.leave_mode():  # the client left while the mode was starting
            log.info("servo mode ended because the client left")
        log.info("client %s: %s ended", s.peer, mode.value)
        if mode is Mode.IMPEDANCE:
            faithful = {"faithful": True, "lenient": False}.get(
                self.impedance_stop, s.impedance_spelling == "startSmartImpedneceJoints"
            )
            if faithful:
                time.sleep(0.01)
                s.send("done\n")  # the real server's main thread acknowledges the loop's end again

    def _ptp(self, s: _Session, name: str, v) -> None:
        ctl = self.controller
        acked = time.monotonic()
        s.send("done\n")
        try:
            traj, conditions, check = self._plan(name, v)
        except SafecobotError as exc:
            self._gap(acked)
            self._nak(s, f"motion refused: {exc}", name)
            return
        result, message = ctl.run(traj, conditions, check, self._stop)  # a client that leaves: it finishes
        self._gap(acked)
        if result is MotionResult.DONE:
            s.send("done\n")
        elif result is MotionResult.INTERRUPTED:
            s.send("interrupted\n")
        else:
            self._nak(s, f"motion failed: {message}", name)

    def _gap(self, since: float) -> None:
        wait = self.min_reply_gap - (time.monotonic() - since)
        if wait > 0:
            time.sleep(wait)

    def _plan(self, name: str, v):
        ctl = self.controller
        q0 = ctl._cmd.copy()
        T0 = ctl.snapshot().tcp
        conditions: list = []
        if name.startswith("doPTP!"):
            if len(v) % 3:
                raise ProtocolError(f"{name}: torque conditions come in (index, min, max) triples, got {len(v)} values")
            for i in range(0, len(v), 3):
                j = v[i]
                if j != int(j) or not 0 <= j <= 6 or not v[i + 1] < v[i + 2]:
                    raise ProtocolError(f"{name}: bad torque condition (joint index {j} must be 0..6, min < max)")
                conditions.append((int(j), v[i + 1], v[i + 2]))
            if not conditions:
                return _Hold(q0), [], False  # no triple: ACK, then an immediate done, no motion
        if self.rel_vel is None:
            raise ProtocolError("no jRelVel was sent before the motion")
        kind = name.replace("doPTP!", "").replace("doPTP", "")
        if kind in ("inJS", "CSCircle1") and name.startswith("doPTP!") and kind == "CSCircle1":
            kind = "inCSCircle1"  # the real server runs a joint PTP here; this one runs the circle it names
        if kind == "inJS":
            return plan_joint_ptp(self.model, q0, ctl.joint_target, self.rel_vel), conditions, bool(conditions)
        speed = self.rel_vel / codec.MM_PER_M
        model = ctl.kin_model
        if kind in ("inCS", "inCSRelBase", "inCSRelEEF"):
            if self.ptp_frame is None:
                raise ProtocolError(f"{name}: no cArtixanPosition target was sent")
            if kind == "inCS":
                target = pose_from_wire(self.ptp_frame)
            else:
                d = np.asarray(self.ptp_frame[:3]) / codec.MM_PER_M
                target = relative_target(T0, d, "base" if kind == "inCSRelBase" else "tool")
            return plan_line(model, q0, target, speed, ctl.period), conditions, False
        if kind == "inCSCircle1":
            if self.circ1 is None or self.circ2 is None:
                raise ProtocolError(f"{name}: the circle's via and end frames (cArtixanPositionCirc1/2) were not sent")
            return (
                plan_circle(model, q0, pose_from_wire(self.circ1), pose_from_wire(self.circ2), speed, ctl.period),
                conditions,
                False,
            )
        raise ProtocolError(f"no motion handler for {name}")  # pragma: no cover


class _Hold:
    """A zero-length trajectory (stay where the robot is)."""

    def __init__(self, q) -> None:
        self.target = np.asarray(q, dtype=float)
        self.duration = 0.0

    def sample(self, t: float):
        return self.target.copy()


__all__ = ["KstServer", "MIN_REPLY_GAP"]
