"""Getters and setters of :class:`~.client.KstClient`: joints, torques, TCP, flange pins and outputs, tool.

:class:`KstState` reads the robot's state (``getJointsPositions``, ``Eef_pos``, ``Eef_force``,
``Eef_moment``, ``Torques_ext_J``, ``Torques_m_J``, ``getPin*``) and sets outputs and the tool
(``blueOn``, ``pin<n>on``, ``TFtrans``), in SI units: poses (4, 4) [m] of the TCP in the base frame,
forces [N] and moments [N m] at the TCP in the TCP frame, torques [N m]. During a servo mode the
torques come through the streaming channel (the main-thread getters would not be answered). It also
makes :meth:`KstState.connect` send the model's tool, and measures round trips (``net_pingIIWA``).
"""

from __future__ import annotations

import time
from typing import Self

import numpy as np

from ...errors import InputValueError, KstNakError
from ...kinematics.rotations import quaternion_wxyz_from_matrix
from . import checks, codec
from .codec import _pose
from .streaming import STREAMING_MODES, KstStreaming


class KstState(KstStreaming):
    """Getters, setters and the tool (see the module docstring); builds on :class:`~.streaming.KstStreaming`."""

    def connect(self) -> Self:
        """Open the connection (TCP_NODELAY) and send the TCP as ``TFtrans`` if the model has a tool.

        Raises
        ------
        DeviceTimeoutError
            If nothing answers at ``host:port`` within ``timeout``.
        DeviceConnectionError
            If the connection is refused or the host cannot be reached or resolved.
        """
        if self._sock is not None:
            return self
        super().connect()
        if not np.allclose(self.model.tool, np.eye(4)):
            self.set_tool(self.model.tool)
        return self

    def ping(self) -> float:
        """Round-trip time of one always-answered request (``getJointsPositions``) [s]."""
        t = time.perf_counter()
        self.joint_positions()
        return time.perf_counter() - t

    def update_delay(self, n: int = 100) -> np.ndarray:
        """Round-trip times of ``n`` requests [s] (KST ``net_updateDelay`` without the plot)."""
        if int(n) < 1:
            raise InputValueError(f"n must be >= 1, got {n}")
        return np.array([self.ping() for _ in range(int(n))])

    # ------------------------------------------------------------------ getters
    def joint_positions(self) -> np.ndarray:
        """Measured joint positions (7,) [rad].

        While a servo or velocity mode streams, the reply to the last streamed target carries the
        joints; within two control cycles of it (two periods, or two of the caller's measured cycles
        when they are longer: ``step`` received it in this cycle) that measurement is returned without
        a request, so a controller's cycle costs one round trip, whatever its rate. Otherwise
        ``getJointsPositions`` asks (answered also during motions).
        """
        window = 2.0 * max(self.period, self._cycle)
        if self.mode in STREAMING_MODES and time.monotonic() - self._stream_q_t <= window:
            return self._q_hist[-1][1].copy()
        return self._ask_joints()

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
        return float(self.measured_torques()[checks.joint_number(k)])

    def external_torque_at_joint(self, k: int) -> float:
        """External torque of joint k = 1..7 [N m]."""
        return float(self.external_torques()[checks.joint_number(k)])

    def input_pin(self, pin: int) -> bool:
        """State of a media-flange input (3, 4, 10, 13, 16) (``getPin<n>``)."""
        reply = self._exchange(codec.encode_get_pin(pin), f"getPin{pin}")
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused getPin{pin} (nak)", f"getPin{pin}")
        return codec.parse_pin_reply(reply)

    # ------------------------------------------------------------------ setters
    def set_output(self, output: str | int, on: bool) -> None:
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


__all__ = ["KstState"]
