"""The ``Robot`` protocol on :class:`~.client.KstClient`: what every safecobot controller calls.

:class:`KstRobot` implements :class:`~safecobot.robots.Robot` over KST, so a controller
that runs on the twin runs on a real iiwa unchanged: ``time``, ``joint_positions``,
``joint_velocities`` (estimated from the two newest joint feedbacks: KST sends none),
``measured_torques``, ``external_torques``, ``flange_wrench``, ``command_joint_positions`` (enters
DirectServo joints), ``command_joint_velocities`` (enters velocity mode), ``set_digital_output``
and ``step`` (sends the current command with joint feedback and waits for the next ``period``).
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import InputValueError, StaleFeedbackError
from ...kinematics import jacobian, tcp_pose
from ...robots.model import RobotModel
from . import checks, codec
from .guiding import KstGuiding


class KstRobot(KstGuiding):
    """The Robot protocol (see the module docstring); builds on :class:`~.guiding.KstGuiding`."""

    def _init_state(self) -> None:
        super()._init_state()
        self._flange_model: tuple[RobotModel, RobotModel] | None = None  # (model, its TCP at the flange)
        self._next_step: float | None = None  # when the next step() is due (time.perf_counter)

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
        q = checks.joint_target(self.model, q, "command_joint_positions")
        if self.mode not in ("servo_joints", "impedance"):
            if self.mode != "idle":
                self.stop_servo()
            self.start_joint_servo()
        self._check_step(q, "command_joint_positions")
        self._cmd_q = q

    def command_joint_velocities(self, qd) -> None:
        """Joint velocities (7,) [rad/s] for the next ``step()``; enters velocity mode if idle."""
        qd = checks.joint_velocities(self.model, qd, "command_joint_velocities")
        if self.mode != "velocity":
            if self.mode != "idle":
                self.stop_servo()
            self.start_velocity_control()
        self._cmd_qd = qd

    def set_digital_output(self, index: int, value: bool) -> None:
        """Digital output 0..3 = media-flange pins 1, 2, 11, 12."""
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= int(index) < 4:
            raise InputValueError(f"digital output index must be 0..3 (flange pins 1, 2, 11, 12), got {index!r}")
        self.set_output(codec.OUTPUT_PINS[int(index)], value)

    def step(self) -> None:
        """Send the current command with joint feedback and wait for the next period."""
        due = self._next_step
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


__all__ = ["KstRobot"]
