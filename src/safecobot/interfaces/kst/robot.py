"""The ``Robot`` protocol on :class:`~.client.KstClient`: what every safecobot controller calls.

:class:`KstRobot` implements :class:`~safecobot.robots.Robot` over KST, so a controller
that runs on the twin runs on a real iiwa unchanged: ``time``, ``joint_positions``,
``joint_velocities`` (estimated from the two newest joint feedbacks: KST sends none),
``measured_torques``, ``external_torques``, ``flange_wrench``, ``command_joint_positions`` (enters
DirectServo joints), ``command_joint_velocities`` (enters velocity mode), ``set_digital_output``
and ``step`` (sends the current command with joint feedback and waits for the next ``period``), and
:meth:`KstRobot.halt`, the stop sequence of a control loop that ends or fails.

**The rate a real cell sustains.** Each ``step`` is one round trip of the servo stream (the target
out, the measured joints back): a loop of command, ``step`` and ``joint_positions`` costs exactly
one round trip per cycle (``joint_positions`` returns the joints the step just received). ``period``
is the *shortest* cycle: ``step`` sleeps only while a cycle is faster than it, and a loop whose
round trip and computation take longer runs at the rate they allow, back to back, without sleeps
and without catching up (a burst of targets would move the arm faster than the loop planned);
``late_steps`` counts the steps that found their deadline already passed.
"""

from __future__ import annotations

import logging
import math
import time
from collections import deque

import numpy as np

from ...errors import DeviceConnectionError, DeviceTimeoutError, InputValueError, KstError, StaleFeedbackError
from ...kinematics import jacobian, tcp_pose
from ...robots.model import RobotModel
from . import checks, codec
from .guiding import KstGuiding

log = logging.getLogger(__name__)

#: A step this many periods behind its schedule starts a new schedule from now (no catching up).
MAX_SLIP_PERIODS = 5.0
#: Steps over which :attr:`KstRobot.round_trip` takes the longest exchange.
ROUND_TRIP_WINDOW = 100


class KstRobot(KstGuiding):
    """The Robot protocol (see the module docstring); builds on :class:`~.guiding.KstGuiding`."""

    def _init_state(self) -> None:
        super()._init_state()
        self._flange_model: tuple[RobotModel, RobotModel] | None = None  # (model, its TCP at the flange)
        self._next_step: float | None = None  # when the next step() is due (time.perf_counter)
        self.late_steps = 0  # steps that found their deadline passed (the cycle was slower than period)
        self._last_step: float | None = None  # when the previous step() began (time.perf_counter)
        self._round_trips: deque[float] = deque(maxlen=ROUND_TRIP_WINDOW)  # command -> feedback [s]

    @property
    def round_trip(self) -> float:
        """The longest command-to-feedback exchange of the last :data:`ROUND_TRIP_WINDOW` steps [s]
        (``nan`` before the first): the robot's reaction in the protective separation distance's T_r
        (the cell loop uses it), taken at the slow end on purpose."""
        return max(self._round_trips) if self._round_trips else math.nan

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
        """Send the current command with joint feedback (one round trip) and wait for the next period.

        The wait is only what is left of ``period`` after the round trip: a cycle that took longer
        goes on at once (counted in ``late_steps``), and a schedule more than
        :data:`MAX_SLIP_PERIODS` behind starts again from now, so a loop slower than ``period`` runs
        back to back at its own rate and never sends a burst of targets to catch up.

        Raises
        ------
        DeviceTimeoutError
            No reply within ``stream_timeout`` (the robot stopped answering: call :meth:`halt`).
        ConnectionClosedError
            The connection broke.
        """
        began = time.perf_counter()
        if self._last_step is not None:  # the caller's cycle, smoothed: how long its feedback stays "this cycle's"
            self._cycle += 0.1 * (min(began - self._last_step, self.stale_after) - self._cycle)
        self._last_step = began
        if self.mode in ("servo_joints", "impedance") and self._cmd_q is not None:
            self._streaming_reply(codec.encode_joint_target(self._cmd_q, "joints"), "joints", "jpJP")
        elif self.mode == "velocity":
            self._streaming_reply(codec.encode_joint_velocities(self._cmd_qd, "joints"), "joints", "velJDCJP")
        else:
            self.joint_positions()
        now = time.perf_counter()
        self._round_trips.append(now - began)
        due = self._next_step
        if due is None:
            due = now + self.period
        else:
            due += self.period
            if now > due:
                self.late_steps += 1
                if now - due > MAX_SLIP_PERIODS * self.period:
                    due = now  # far behind: a new schedule from now, no burst of targets to catch up
        if due > now:
            time.sleep(due - now)
        self._next_step = due

    def halt(self) -> bool:
        """Stop the arm and leave the servo mode: the stop sequence of a loop that ends or fails.

        Velocity mode: zero joint velocities first (sent at once, before anything else, so that the
        server's integration stops even when replies are owed), then ``stopDirectServoJoints``.
        DirectServo joints / impedance: the newest measured joints as the target (``jf_``, no reply),
        then the stop. DirectServo Cartesian: the stop. Idle: nothing. The connection stays open
        (:meth:`close` sends ``end``).

        Returns
        -------
        bool
            True when the server took the stop (or nothing was streaming); False when it could not
            be told (no connection, no answer, a refusal): the robot's own safety configuration
            must stop it then (our simulated server holds the arm when its client leaves), and the
            reason is logged.

        Notes
        -----
        The real KST server keeps integrating the last velocity of velocity mode when its client
        disappears without a stop; a DirectServo joint target, in contrast, stays where it was.
        """
        if not self.connected:
            log.error("halt: no connection to the KST server at %s:%d to send the stop on", self.host, self.port)
            return False
        if self.mode == "idle":
            return True
        mode = self.mode
        try:
            if not self._desynced:  # the server answered so far: the ordinary exchanges
                if mode == "velocity":
                    self._cmd_qd = np.zeros(7)
                    self._streaming_reply(codec.encode_joint_velocities(self._cmd_qd, "ack"), "ack", "velJDC (halt)")
                elif mode in ("servo_joints", "impedance"):
                    self._hold_measured()
                self.stop_servo()
                return True
        except DeviceTimeoutError:
            pass  # the zero velocity went out and was not confirmed: stop without waiting, below
        except (DeviceConnectionError, KstError) as exc:
            log.error(
                "halt: the KST server at %s:%d did not take the stop of %s mode: %s", self.host, self.port, mode, exc
            )
            return False
        return self._halt_unanswered(mode)

    def stop(self) -> bool:
        """The robot's own stop at the end of a control loop (after its zero-velocity cycle): :meth:`halt`."""
        return self.halt()

    def _hold_measured(self) -> None:
        hold = self._q_hist[-1][1] if self._q_hist else self._cmd_q
        if hold is not None:
            self._send(codec.encode_joint_target(hold, "none"))  # jf_: no reply
            self._cmd_q = hold

    def _halt_unanswered(self, mode: str) -> bool:
        """The stop of a server that left replies owed: send the stop at once (no resynchronisation
        first, which would wait a second or more), then wait a short while for the replies."""
        try:
            if mode == "velocity":
                self._cmd_qd = np.zeros(7)
                self._send(codec.encode_joint_velocities(self._cmd_qd, "ack"))
                self._owed += 1
            elif mode in ("servo_joints", "impedance"):
                self._hold_measured()
            self._send(codec.STOP_SERVO)
            self._owed += 2 if mode == "impedance" else 1
        except DeviceConnectionError as exc:
            log.error("halt: the connection to the KST server at %s:%d broke: %s", self.host, self.port, exc)
            return False
        self.mode, self._last_target = "idle", None
        deadline = time.monotonic() + 2.0 * self.stream_timeout
        try:
            while self._owed and self._next_line(deadline) is not None:
                self._owed -= 1  # replies in order; the stop's is the last
        except DeviceConnectionError:
            self._owed = 0
        if self._owed:
            log.error(
                "halt: the KST server at %s:%d does not answer; the stop of %s mode was sent but not confirmed",
                self.host,
                self.port,
                mode,
            )
            return False
        self._desynced = False
        return True


__all__ = ["KstRobot", "MAX_SLIP_PERIODS"]
