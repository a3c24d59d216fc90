"""A Sunrise-like robot controller around any :class:`~safecobot.robots.Robot`.

:class:`SunriseController` owns the robot: its **control thread** runs one cycle per robot period,
paced to wall-clock time, and in each cycle turns the current mode into a joint target, checks it,
commands it, steps the robot and publishes a :class:`Snapshot` of the measured state. The KST
server's two threads only talk to it (targets in, snapshots out), never to the robot.

Modes, as on the Sunrise cabinet (the KST server's main thread and ``BackgroundTask``; docs/kst.md):

* ``IDLE`` - hold the last target;
* ``PTP`` - play a planned :class:`~.motion.Trajectory`; an optional break condition (joint
  torque ranges) turns it into a jerk-limited stop;
* ``SERVO_JOINTS`` - DirectServo towards the streamed joint target, through KST's per-cycle
  displacement limiter (``0.07 (1 - exp(-(dj / 0.0525)^2))`` rad, the LTS server's), then within
  the joint speed limits;
* ``SERVO_CARTESIAN`` - DirectServo towards the streamed TCP pose (a damped Newton step per cycle);
* ``VELOCITY`` - the streamed joint velocities, integrated with the trapezoidal rule;
* ``IMPEDANCE`` - SmartServo towards the joint target every 30 ms at 10 % of the joint speeds.

Every target is kept within the joint position limits and every per-cycle step within the speed
limits; a robot that refuses a command (typed error) puts the controller in ``IDLE`` and fails the
running motion. Only the robot protocol and ``safecobot.kinematics`` are used: anything that
implements ``Robot`` (the twin, a real backend) can stand behind the simulated server.
"""

from __future__ import annotations

import enum
import logging
import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigurationError, DeviceTimeoutError, InputTypeError, JointLimitError, SafecobotError
from ...kinematics import tcp_pose_and_jacobian
from ...kinematics.rotations import rotation_vector
from ...robots.protocol import Robot
from .motion import Trajectory, plan_stop

log = logging.getLogger(__name__)

#: KST LTS DirectServo displacement limiter: cap [rad] and width [rad].
LIMITER_CAP, LIMITER_WIDTH = 0.07, 0.0525
#: SmartServo (impedance mode) update period [s] and relative joint speed.
IMPEDANCE_PERIOD, IMPEDANCE_REL_SPEED = 0.030, 0.1
#: A joint PTP counts as reached when every joint is this close to its target [rad] (0.1 deg).
JOINT_REACHED_TOL = math.radians(0.1)
#: Time allowed after a trajectory's end for the robot to settle at the target [s].
SETTLE_TIME = 0.5


class Mode(enum.Enum):
    IDLE = "idle"
    PTP = "ptp"
    SERVO_JOINTS = "servo_joints"
    SERVO_CARTESIAN = "servo_cartesian"
    VELOCITY = "velocity"
    IMPEDANCE = "impedance"


@dataclass(frozen=True)
class Snapshot:
    """Measured state after one control cycle (SI units, base frame).

    ``tcp`` is the pose (4, 4) of the current tool's TCP (the flange until ``TFtrans``), ``jacobian``
    (6, n) the geometric Jacobian there.
    """

    time: float
    q: np.ndarray
    qd: np.ndarray
    tau_measured: np.ndarray
    tau_external: np.ndarray
    tcp: np.ndarray
    jacobian: np.ndarray

    def tcp_wrench(self) -> np.ndarray:
        """External force [N] and moment [N m] at the TCP, in the TCP frame (6,), estimated from the
        external joint torques as Sunrise's ``getExternalForceTorque`` does (least squares of ``J^T w = tau``)."""
        w, *_ = np.linalg.lstsq(self.jacobian.T, self.tau_external, rcond=1e-6)
        R = self.tcp[:3, :3]
        return np.concatenate([R.T @ w[:3], R.T @ w[3:]])


class MotionResult(enum.Enum):
    DONE = "done"
    INTERRUPTED = "interrupted"
    FAILED = "failed"


class _Motion:
    """A trajectory being played: its start, optional break condition and outcome."""

    def __init__(self, traj: Trajectory, conditions, check_reached: bool) -> None:
        self.traj = traj
        self.conditions = tuple(conditions or ())
        self.check_reached = check_reached
        self.t0: float | None = None
        self.stopping = False
        self.result: MotionResult | None = None
        self.message = ""
        self.finished = threading.Event()


class SunriseController:
    """Control thread and shared state of the simulated Sunrise cabinet (see the module docstring).

    Parameters
    ----------
    robot : Robot
        The robot to drive; its ``step()`` is called once per ``robot.period`` of wall time.
    limiter : {"lts", "none"}
        DirectServo joint displacement limiter: KST LTS/noFlange's, or none (the 1.7 pneumatic server).
    realtime : bool
        Pace cycles to wall-clock time (False: run as fast as possible, for tests of the logic only).
    """

    def __init__(self, robot: Robot, *, limiter: str = "lts", realtime: bool = True) -> None:
        if not isinstance(robot, Robot):
            raise InputTypeError(f"robot must implement the Robot protocol, got {type(robot).__name__}")
        if limiter not in ("lts", "none"):
            raise ConfigurationError(f"limiter must be 'lts' or 'none', got {limiter!r}")
        self.robot = robot
        self.model = robot.model
        self.period = float(robot.period)
        self.limiter = limiter
        self.realtime = bool(realtime)
        self.kin_model = self.model.with_tool(np.eye(4))  # Sunrise's default tool = the flange
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.mode = Mode.IDLE
        self._mode_ended = threading.Event()
        q = np.asarray(robot.joint_positions(), dtype=float)
        self._cmd = q.copy()  # the joint target commanded last
        self._cmd_prev = q.copy()
        self._cmd_prev2 = q.copy()
        self.joint_target = q.copy()  # KST jpos: PTP and servo target
        self.cartesian_target: np.ndarray | None = None  # EEfServoPos as a pose (4, 4)
        self.joint_velocity = np.zeros(self.model.n)  # jvel
        self._jvel_old = np.zeros(self.model.n)
        self._motion: _Motion | None = None
        self._cycle = 0
        self._outputs: list = []
        self._output_error: SafecobotError | None = None
        self.missed_deadlines = 0
        self.refusals = 0
        self._snapshot = self._measure()

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> SunriseController:
        if self._thread is None:
            self._stop.clear()
            self._cycle_once()  # the first step may compile or load kernels: do it before serving
            self._thread = threading.Thread(target=self._loop, name="kst-control", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(2.0)
        self._thread = None
        self.leave_mode()
        m = self._motion
        if m is not None and m.result is None:
            m.result, m.message = MotionResult.FAILED, "controller stopped"
            m.finished.set()

    # ------------------------------------------------------------------ state for the server
    def snapshot(self) -> Snapshot:
        return self._snapshot

    def set_tool(self, T_flange_tcp: np.ndarray) -> None:
        """Attach a tool: poses and Cartesian targets refer to its TCP from now on."""
        kin = self.model.with_tool(T_flange_tcp)
        with self._lock:
            self.kin_model = kin
            snap = self._snapshot
            T, J = tcp_pose_and_jacobian(kin, snap.q)
            self._snapshot = Snapshot(snap.time, snap.q, snap.qd, snap.tau_measured, snap.tau_external, T, J)

    def _check_joint_target(self, q: np.ndarray, what: str) -> None:
        self.model.check_limits(q=q, what=what)

    def set_joint_target(self, q) -> None:
        """KST ``jpos``: PTP target and servo destination (refused outside the joint limits)."""
        q = np.asarray(q, dtype=float)
        self._check_joint_target(q, "joint target")
        with self._lock:
            self.joint_target = q.copy()

    def set_cartesian_target(self, T: np.ndarray) -> None:
        """KST ``EEfServoPos``: the DirectServo Cartesian destination (pose (4, 4) of the TCP) [m]."""
        with self._lock:
            self.cartesian_target = np.array(T, dtype=float)

    def set_joint_velocity(self, qd) -> None:
        """KST ``jvel`` [rad/s] (refused above the joint speed limits)."""
        qd = np.asarray(qd, dtype=float)
        bad = np.flatnonzero(np.abs(qd) > self.model.qd_max)
        if bad.size:
            j = bad[0]
            raise JointLimitError(
                f"joint velocity: joint {j + 1} at {qd[j]:.6g} rad/s exceeds its limit {self.model.qd_max[j]:.6g} rad/s"
            )
        with self._lock:
            self.joint_velocity = qd.copy()

    def set_digital_output(self, index: int, value: bool, timeout: float = 0.5) -> None:
        """Set a digital output; returns once the control thread (the only one touching the robot) did."""
        done = threading.Event()
        with self._lock:
            self._outputs.append((int(index), bool(value), done))
            running = self._thread is not None
        if not running:
            self._apply_outputs()
        if not done.wait(timeout):
            raise DeviceTimeoutError(f"digital output {index} was not set within {timeout} s (control thread stalled)")
        if self._output_error is not None:
            err, self._output_error = self._output_error, None
            raise err

    def _apply_outputs(self) -> None:
        with self._lock:
            outputs, self._outputs = self._outputs, []
        for index, value, done in outputs:
            try:
                self.robot.set_digital_output(index, value)
            except SafecobotError as exc:
                self._output_error = exc
            done.set()

    # ------------------------------------------------------------------ modes (called from the main thread)
    def enter(self, mode: Mode) -> None:
        """Enter a servo mode (``leave_mode`` or :meth:`wait_mode_end` end it)."""
        with self._lock:
            q = self._snapshot.q
            if mode is Mode.SERVO_JOINTS or mode is Mode.IMPEDANCE:
                self.joint_target = self._cmd.copy()
            elif mode is Mode.SERVO_CARTESIAN:
                self.cartesian_target = self._snapshot.tcp.copy()
            elif mode is Mode.VELOCITY:
                self.joint_velocity = np.zeros(self.model.n)
                self._jvel_old = np.zeros(self.model.n)
            del q
            self._mode_ended.clear()
            self.mode = mode

    def leave_mode(self) -> bool:
        """End a servo mode (hold where the robot is commanded now); False if none was active."""
        with self._lock:
            active = self.mode not in (Mode.IDLE, Mode.PTP)
            if active:
                self.mode = Mode.IDLE
            self._mode_ended.set()
        return active

    def wait_mode_end(self, stop: threading.Event) -> None:
        while not self._mode_ended.wait(0.1):
            if stop.is_set():
                return

    def run(
        self, traj: Trajectory, conditions=(), check_reached: bool = False, stop: threading.Event | None = None
    ) -> tuple[MotionResult, str]:
        """Play ``traj`` (blocking) and return (result, message).

        ``conditions`` are (joint index 0-based, min, max) ranges of the external joint torque [N m];
        leaving one stops the motion (jerk-limited) and gives ``INTERRUPTED``. With ``check_reached``
        the motion is ``DONE`` only if every joint ends within 0.1 deg of the target.
        """
        motion = _Motion(traj, conditions, check_reached)
        with self._lock:
            if self.mode is not Mode.IDLE:
                return MotionResult.FAILED, f"cannot start a motion in mode {self.mode.value}"
            self._motion = motion
            self.mode = Mode.PTP
        while not motion.finished.wait(0.05):
            if (stop is not None and stop.is_set()) or self._stop.is_set():
                with self._lock:
                    if motion.result is None:
                        motion.result, motion.message = MotionResult.FAILED, "server stopping"
                        self.mode = Mode.IDLE
                        self._motion = None
                break
        return motion.result or MotionResult.FAILED, motion.message

    # ------------------------------------------------------------------ control thread
    def _loop(self) -> None:
        dt = self.period
        nxt = time.perf_counter()
        while not self._stop.is_set():
            try:
                self._cycle_once()
            except Exception:  # a bug must not stop the cabinet's clock
                log.exception("internal error in the control cycle; holding")
                with self._lock:
                    self.mode = Mode.IDLE
            if not self.realtime:
                continue
            nxt += dt
            now = time.perf_counter()
            if now - nxt > 5 * dt:  # fell far behind: skip, do not bunch cycles
                self.missed_deadlines += 1
                nxt = now
            elif nxt > now:
                time.sleep(nxt - now)

    def _cycle_once(self) -> None:
        # Only this thread touches the robot; the lock guards the targets, the mode and the snapshot.
        with self._lock:
            target = self._next_target()
            step = target - self._cmd
            limit = self.model.qd_max * self.period
            if (np.abs(step) > limit).any():  # keep within the speed limits (servo modes ask for at most this)
                target = self._cmd + np.clip(step, -limit, limit)
            target = np.clip(target, self.model.q_min, self.model.q_max)
        robot = self.robot
        refused = ""
        try:
            robot.command_joint_positions(target)
        except SafecobotError as exc:
            refused = str(exc)
        if self._outputs:
            self._apply_outputs()
        robot.step()
        kin = self.kin_model
        snap = self._measure()
        with self._lock:
            if self.kin_model is not kin:  # a tool was attached meanwhile
                T, J = tcp_pose_and_jacobian(self.kin_model, snap.q)
                snap = Snapshot(snap.time, snap.q, snap.qd, snap.tau_measured, snap.tau_external, T, J)
            if refused:
                self.refusals += 1
                log.error("the robot refused the joint target (%s); holding", refused)
                self._fail_motion(refused)
                self.mode = Mode.IDLE
                target = self._cmd
            self._cmd_prev2, self._cmd_prev, self._cmd = self._cmd_prev, self._cmd, target
            self._cycle += 1
            self._snapshot = snap
            self._finish_motion_if_due()

    def _fail_motion(self, message: str) -> None:
        m = self._motion
        if m is not None and m.result is None:
            m.result, m.message = MotionResult.FAILED, message
            self._motion = None
            m.finished.set()

    def _next_target(self) -> np.ndarray:
        mode, dt = self.mode, self.period
        if mode is Mode.PTP and self._motion is not None:
            m = self._motion
            if m.t0 is None:
                m.t0 = self._cycle * dt
            t = (self._cycle + 1) * dt - m.t0
            if m.conditions and not m.stopping and self._condition_fired(m):
                qd = (self._cmd - self._cmd_prev) / dt
                qdd = (self._cmd - 2 * self._cmd_prev + self._cmd_prev2) / dt**2
                m.traj = plan_stop(self.model, self._cmd, qd, qdd)
                m.t0 = self._cycle * dt
                m.stopping = True
                t = dt
            return m.traj.sample(t)
        if mode is Mode.SERVO_JOINTS:
            dj = self.joint_target - self._cmd
            if self.limiter == "lts":
                dj = np.sign(dj) * LIMITER_CAP * (1.0 - np.exp(-((dj / LIMITER_WIDTH) ** 2)))
            return self._cmd + dj
        if mode is Mode.IMPEDANCE:
            if self._cycle % max(1, round(IMPEDANCE_PERIOD / dt)) == 0:
                self._impedance_dest = self.joint_target.copy()
            dest = getattr(self, "_impedance_dest", self._cmd)
            lim = IMPEDANCE_REL_SPEED * self.model.qd_max * dt
            return self._cmd + np.clip(dest - self._cmd, -lim, lim)
        if mode is Mode.VELOCITY:
            nxt = self._cmd + 0.5 * (self.joint_velocity + self._jvel_old) * dt
            self._jvel_old = self.joint_velocity.copy()
            if ((nxt < self.model.q_min) | (nxt > self.model.q_max)).any():
                j = int(np.flatnonzero((nxt < self.model.q_min) | (nxt > self.model.q_max))[0])
                log.warning("velocity mode: joint %d reached its limit; its velocity is set to 0", j + 1)
                self.joint_velocity[j] = 0.0
                self._jvel_old[j] = 0.0
            return nxt
        if mode is Mode.SERVO_CARTESIAN and self.cartesian_target is not None:
            T, J = tcp_pose_and_jacobian(self.kin_model, self._cmd)
            Tt = self.cartesian_target
            e = np.concatenate([Tt[:3, 3] - T[:3, 3], rotation_vector(Tt[:3, :3] @ T[:3, :3].T)])
            if np.abs(e).max() < 1e-9:
                return self._cmd
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), e)
            lim = self.model.qd_max * dt
            scale = float(np.max(np.abs(dq) / lim))
            if scale > 1.0:
                dq /= scale
            nxt = self._cmd + dq
            if ((nxt < self.model.q_min) | (nxt > self.model.q_max)).any():
                return self._cmd
            return nxt
        return self._cmd

    def _condition_fired(self, m: _Motion) -> bool:
        tau = self._snapshot.tau_external
        for j, lo, hi in m.conditions:
            if not lo <= tau[j] <= hi:
                log.info(
                    "torque condition fired: joint %d external torque %.3f N m outside [%g, %g]", j + 1, tau[j], lo, hi
                )
                return True
        return False

    def _finish_motion_if_due(self) -> None:
        m = self._motion
        if m is None or m.t0 is None:
            return
        t = (self._cycle + 1) * self.period - m.t0
        if t < m.traj.duration:
            return
        if m.stopping:
            result = MotionResult.INTERRUPTED
        else:
            err = float(np.max(np.abs(self._snapshot.q - m.traj.target)))
            if err > JOINT_REACHED_TOL and t < m.traj.duration + SETTLE_TIME:
                return  # let the servo settle
            result = MotionResult.INTERRUPTED if m.check_reached and err > JOINT_REACHED_TOL else MotionResult.DONE
        m.result = result
        self._motion = None
        self.mode = Mode.IDLE
        m.finished.set()

    def _measure(self) -> Snapshot:
        r = self.robot
        q = np.asarray(r.joint_positions(), dtype=float)
        T, J = tcp_pose_and_jacobian(self.kin_model, q)
        return Snapshot(
            float(r.time()),
            q,
            np.asarray(r.joint_velocities(), dtype=float),
            np.asarray(r.measured_torques(), dtype=float),
            np.asarray(r.external_torques(), dtype=float),
            T,
            J,
        )


__all__ = ["SunriseController", "Snapshot", "Mode", "MotionResult", "LIMITER_CAP", "LIMITER_WIDTH"]
