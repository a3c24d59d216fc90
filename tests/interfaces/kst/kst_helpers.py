"""Helpers of the KST tests: the twin, a raw line reader, an iiwaPy3-style socket, a scripted KST
peer that records what a client sends, and force pulses on the twin's tool."""

from __future__ import annotations

import contextlib
import socket
import threading
import time

import numpy as np

from safecobot import robots
from safecobot.interfaces.kst import codec
from safecobot.kinematics import tcp_pose
from safecobot.sim import TwinRobot
from waiting import settle  # re-exported for the KST tests


def make_twin(q0=None, hooks=()) -> TwinRobot:
    q0 = robots.HOME if q0 is None else q0
    twin = TwinRobot(robots.iiwa14(), q0=q0, hooks=tuple(hooks))
    twin.command_joint_positions(q0)
    return twin


class Raw:
    """A raw client socket with a line reader (what MATLAB's fgets does), for byte-level tests."""

    def __init__(self, address, timeout: float = 2.0) -> None:
        self.sock = socket.create_connection(address, timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.buf = b""

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def line(self, timeout: float = 2.0) -> str:
        end = time.monotonic() + timeout
        while b"\n" not in self.buf:
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no line within {timeout} s (have {self.buf!r})")
            self.sock.settimeout(left)
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            if not data:
                raise ConnectionError(f"closed by the server (have {self.buf!r})")
            self.buf += data
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode()

    def ask(self, data: bytes, timeout: float = 2.0) -> str:
        self.send(data)
        return self.line(timeout)

    def silent(self, wait: float = 0.15) -> bool:
        """True if nothing arrives within ``wait`` seconds."""
        if self.buf:
            return False
        self.sock.settimeout(wait)
        try:
            data = self.sock.recv(65536)
        except TimeoutError:
            return True
        self.buf += data
        return not data

    def close(self) -> None:
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class IiwaPy3Socket:
    """The original iiwaPy3 ``mySock`` wire behaviour, from iiwaPy3's ``python_client``: ``send`` (not
    sendall) of the text, one ``recv(1024)`` per reply, no timeout on the socket (the test passes one
    so that a hang fails instead of blocking forever), Senders messages with a double line end."""

    def __init__(self, address, hang_timeout: float = 5.0) -> None:
        self.sock = socket.create_connection(address)
        self.sock.settimeout(hang_timeout)  # iiwaPy3 has none: a hang would block forever

    def send(self, text: str) -> None:
        self.sock.send(text.encode())

    def receive(self) -> str:
        return self.sock.recv(1024).decode("utf-8")

    # the iiwaPy3 helpers as they go on the wire (iiwaPy3 ``python_client``)
    def ptp_send(self, cmd: str) -> str:
        self.send(cmd + "\n")
        msg = self.receive()
        time.sleep(0.05)
        return msg

    def senders_send(self, data: str) -> str:
        self.send(data + "\n")  # data already ends in \n: the double line end
        return self.receive()

    def getters_send(self, cmd: str, size: int) -> list[float]:
        self.send(cmd + "\n")
        msg = self.receive()
        out = []
        for tok in msg.split("_")[:size]:
            with contextlib.suppress(ValueError):
                out.append(float(tok))
        return out

    def real_time_send(self, cmd: str) -> str:
        self.send(cmd + "\n")
        msg = self.receive()
        time.sleep(0.3)
        return msg

    def close(self) -> None:
        self.send("end\n")
        time.sleep(0.2)
        self.sock.close()


def iiwapy3_joints(q) -> str:
    """iiwaPy3's joint formatting: ``str(math.ceil(v * 10000) / 10000)`` (iiwaPy3's number format)."""
    import math

    return "_".join(str(math.ceil(v * 10000) / 10000) for v in np.asarray(q, dtype=float)) + "_"


def executed_velocity(controller, duration: float = 0.1, timeout: float = 30.0) -> np.ndarray:
    """Joint velocities (7,) [rad/s] that the server's controller executed over ``duration`` s of its own
    (simulated) time, from two of its snapshots: independent of how fast wall-clock time passes."""
    a = controller.snapshot()
    b = settle(controller.snapshot, lambda s: s.time - a.time >= duration, timeout)
    return (b.q - a.q) / (b.time - a.time)


class ScriptedPeer:
    """A KST peer on loopback that records every request line and answers as the protocol says (spec
    §3), from fixed data: the joints ``q``, the TCP pose at ``q`` (iiwa 14, flange), zero torques and
    forces. Commands get ``done``; a PTP trigger gets ``done`` at once and its final ``done``
    ``motion_s`` later (never if ``final`` is False); ``getPin*`` gets ``1``; ``jf_`` and ``end``
    get nothing. ``freeze_on_trigger``: after a trigger's first ``done`` it answers nothing more (a
    stopped server). It is no KST server (no robot, no limits): only the wire, for client tests."""

    def __init__(self, q=None, motion_s: float = 0.0, final: bool = True, freeze_on_trigger: bool = False) -> None:
        self.q = np.array(robots.HOME if q is None else q, dtype=float)
        self.tcp = tcp_pose(robots.iiwa14(), self.q)
        self.motion_s, self.final, self.freeze_on_trigger = motion_s, final, freeze_on_trigger
        self.lines: list[str] = []
        self.frozen = threading.Event()
        self._impedance = False
        self._lock = threading.Lock()
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.address = self.listener.getsockname()
        self._conn: socket.socket | None = None
        threading.Thread(target=self._serve, daemon=True).start()

    def take(self) -> list[str]:
        """The request lines received since the last call."""
        with self._lock:
            out, self.lines = self.lines, []
        return out

    def _send(self, text: str) -> None:
        if self.frozen.is_set() or self._conn is None:
            return
        with contextlib.suppress(OSError):
            self._conn.sendall(text.encode())

    def _reply(self, line: str) -> None:
        name = (
            line
            if line in ("Eef_pos", "Eef_force", "Eef_moment", "Torques_ext_J", "Torques_m_J")
            else line.split("_")[0]
        )
        values = ""
        if name == "getJointsPositions" or name in ("jpJP", "velJDCJP", "DcSeCarJP"):
            values = codec.format_values(self.q)
        elif name.endswith(("ExT", "MT")) or name.startswith("Torques_"):
            values = codec.format_values(np.zeros(7))
        elif name.endswith("EEfP") or name == "Eef_pos":
            values = codec.format_pose(self.tcp)
        elif name.endswith("EEfFrelEEF") or name in ("Eef_force", "Eef_moment"):
            values = codec.format_values(np.zeros(3))
        if values:
            self._send(values + "\n")
        elif name.startswith("getPin"):
            self._send("1\n\n")
        elif name.startswith("doPTP"):
            self._send("done\n")
            if self.freeze_on_trigger:
                self.frozen.set()
            elif self.final:
                threading.Timer(self.motion_s, self._send, ("done\n",)).start()
        elif name == "stopDirectServoJoints":
            self._send("done\n")
            if self._impedance:
                self._send("done\n")
            self._impedance = False
        elif name not in ("jf", "DcSeCar"):  # the targets streamed without a reply
            self._impedance = self._impedance or name == "startSmartImpedneceJoints"
            self._send("done\n")

    def _serve(self) -> None:
        conn, _ = self.listener.accept()
        self._conn = conn
        buf = b""
        while True:
            try:
                data = conn.recv(65536)
            except OSError:
                return
            if not data:
                return
            buf += data
            while b"\n" in buf:
                raw, buf = buf.split(b"\n", 1)
                line = raw.decode().strip()
                if not line:
                    continue
                with self._lock:
                    self.lines.append(line)
                if line == "end":
                    conn.close()
                    return
                self._reply(line)

    def close(self) -> None:
        self.frozen.set()
        for s in (self._conn, self.listener):
            if s is not None:
                s.close()


class Taps:
    """A twin hook: force pulses on the tool body, at sim times set by the test, or (``on_motion``) at
    offsets from the moment the robot starts moving; ``after_rest`` pulses at offsets from the
    moment the arm is at rest again after the last of those (the operator taps once the robot has
    stopped, not at a fixed time that a slow stop could overrun)."""

    def __init__(self) -> None:
        self.pulses: list[tuple[float, float, np.ndarray]] = []
        self.after_rest: list[tuple[float, float, np.ndarray]] = []
        self.on_motion = False
        self.t_motion: float | None = None
        self.t_rest: float | None = None
        self.body = None

    def __call__(self, data, t: float) -> None:
        if self.body is None:
            import mujoco

            self.body = mujoco.mj_name2id(data.model, mujoco.mjtObj.mjOBJ_BODY, "tool")
        t0 = 0.0
        if self.on_motion:
            if self.t_motion is None and np.abs(data.qvel[:7]).max() > 0.01:
                self.t_motion = t
            if self.t_motion is None:
                data.xfrc_applied[self.body, :3] = 0.0
                return
            t0 = self.t_motion
        f = np.zeros(3)
        for a, b, force in self.pulses:
            if t0 + a <= t < t0 + b:
                f = force
        if self.after_rest:
            end = t0 + max((b for _, b, _ in self.pulses), default=0.0)
            if self.t_rest is None and t > end and np.abs(data.qvel[:7]).max() < 1e-3:
                self.t_rest = t
            for a, b, force in self.after_rest if self.t_rest is not None else ():
                if self.t_rest + a <= t < self.t_rest + b:
                    f = force
        data.xfrc_applied[self.body, :3] = f


def peer_lines(peer: ScriptedPeer, n: int, timeout: float = 5.0) -> list[str]:
    """The next ``n`` request lines the peer received (waiting for them at most ``timeout`` s)."""
    got: list[str] = []
    settle(lambda: got.extend(peer.take()) or len(got), lambda k: k >= n, timeout)
    return got
