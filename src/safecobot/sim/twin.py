"""The twin backend of the :class:`~safecobot.robots.Robot` protocol, and real-time pacing.

The physics step equals the control period (1 ms): each cycle applies the current joint target
to the position servos, moves the coworker, lets every Python hook update the scene, and
integrates one step. ``step(n)`` runs n cycles under the current command in one compiled call
(:mod:`._cycle_kernel`), which is what makes the cell run 50x faster than real time; a
controller that decides every millisecond calls ``step()`` once per cycle.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._checks import check_out, finite_joint_vector
from .._kernel_call import BOOL, CONST_VEC, FLOAT, INT, INT_OUT1, OUT1, OUT2, PACKED, Kernel
from ..dynamics import inverse_dynamics
from ..errors import ConfigurationError, InputTypeError, InputValueError, JointLimitError, ModelError
from ..robots.model import RobotModel
from . import _coworker_kernels as _ck
from ._cycle_kernel import run_cycles
from .coworker import Coworker
from .mjcf import CellLayout, MjcfPart, ToolLoad, load_cell

#: run_cycles through the entry point of its one signature: a dispatcher would resolve 45 arguments per call.
_RUN_CYCLES = Kernel(
    run_cycles,
    INT,
    INT,
    INT,
    FLOAT,
    FLOAT,  # m, d, n, dt, t0
    OUT1,
    OUT1,
    OUT1,
    BOOL,
    CONST_VEC,
    CONST_VEC,  # ctrl, target, qd_cmd, mode, limits
    PACKED,
    CONST_VEC,
    OUT1,
    FLOAT,
    OUT1,  # gravity compensation
    OUT1,
    FLOAT,
    FLOAT,
    OUT1,
    CONST_VEC,
    CONST_VEC,  # qvel, kv, ki, integral, its clamp, tau_max
    BOOL,
    OUT1,
    FLOAT,
    OUT1,  # velocity feed-forward, its filter
    FLOAT,
    OUT1,  # set-point filter
    BOOL,
    OUT1,
    FLOAT,
    OUT1,
    FLOAT,
    OUT1,
    OUT1,  # dynamics feed-forward, 2nd stage
    BOOL,
    OUT2,
    OUT1,
    OUT1,
    INT_OUT1,
    OUT1,
    OUT2,
    OUT2,  # coworker
    OUT1,
    OUT2,  # sensordata, sensor_log
)

#: Tolerance on the per-cycle speed check (rounding of streamed targets).
_SPEED_SLACK = 1.0 + 1e-9
N_DIGITAL_OUTPUTS = 8


class TwinRobot:
    """A simulated iiwa in the MuJoCo cell that behaves like the real robot's joint servo interface.

    Parameters
    ----------
    model : RobotModel
        The robot without its tool load.
    layout : CellLayout
        Cell geometry, servo gains and the physics step (= control period).
    tool : ToolLoad, optional
        Tool mass at the flange; the external-torque estimate uses ``model.with_payload`` of it.
    parts : tuple of MjcfPart
        Further bodies and sensors (scanner sites, obstacles).
    coworker : Coworker, optional
        The scripted coworker: its bodies are added to the cell and moved every cycle inside
        the compiled loop.
    hooks : tuple of callables ``hook(mjdata, t)``
        Python code called before every physics step (then ``step(n)`` loops in Python).
    q0 : array_like, shape (n,), optional
        Initial joint positions [rad]; default the mid-range configuration clipped to 0.
    """

    def __init__(
        self,
        model: RobotModel,
        layout: CellLayout = CellLayout(),
        *,
        tool: ToolLoad | None = None,
        parts: tuple[MjcfPart, ...] = (),
        coworker: Coworker | None = None,
        hooks: tuple[Callable, ...] = (),
        q0=None,
    ) -> None:
        import mujoco

        if coworker is not None and not isinstance(coworker, Coworker):
            raise InputTypeError(f"coworker must be a Coworker, got {type(coworker).__name__}")
        self._mujoco = mujoco
        self.model = model
        self.layout = layout
        self.period = float(layout.timestep)
        self.coworker = coworker
        if coworker is not None:
            parts = (coworker.mjcf_part(), *parts)
        self.mj, self.data = load_cell(model, layout, tool=tool, parts=parts, mujoco_gravcomp=False)
        self._dyn_model = (
            model if tool is None or tool.mass == 0.0 else model.with_payload(tool.mass, tool.com, tool.inertia)
        )
        n = model.n
        self._qadr = np.array([self.mj.joint(f"joint{i + 1}").qposadr[0] for i in range(n)])
        self._vadr = np.array([self.mj.joint(f"joint{i + 1}").dofadr[0] for i in range(n)])
        self._tau_adr = np.array([self.mj.sensor(f"tau{i + 1}").adr[0] for i in range(n)])
        # Views of the joints' entries, kept once (an MjData attribute and a fancy index cost ~3 µs a read).
        self._q_view = _entries(self.data.qpos, self._qadr)
        self._qd_view = _entries(self.data.qvel, self._vadr)
        self._qdd_view = _entries(self.data.qacc, self._vadr)
        self._tau_view = _entries(self.data.sensordata, self._tau_adr)
        self._f_adr = self.mj.sensor("flange_force").adr[0]
        self._t_adr = self.mj.sensor("flange_torque").adr[0]
        self.hooks = tuple(hooks)
        q0 = np.zeros(n) if q0 is None else finite_joint_vector(q0, n, "q0")
        self._check_position(q0, "q0")
        self.data.qpos[self._qadr] = q0
        self._target = q0.copy()
        self._velocity_mode = False
        self._qd_cmd = np.zeros(n)
        self._ctrl = self.data.ctrl  # a view kept once: fetching it from MjData costs ~1 µs a cycle
        self._addr = (self.mj._address, self.data._address)
        self._sensordata = self.data.sensordata
        self._no_log = np.zeros((0, self.mj.nsensordata))
        self._no_sensors = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        self._kp = float(layout.servo_kp)
        self._tau_g = np.zeros(n)
        # Integral action and velocity feed-forward (CellLayout.servo_ki, servo_velocity_feedforward).
        self._ki = float(layout.servo_ki)
        self._integral = np.zeros(n)
        self._tau_max = np.ascontiguousarray(model.tau_max, dtype=float)
        self._integral_max = layout.servo_integral_limit * self._tau_max / self._ki if self._ki > 0.0 else np.zeros(n)
        self._prev_target = q0.copy()
        self._ff_vel = np.zeros(n)
        self._ff_alpha = self.period / (float(layout.servo_feedforward_filter) + self.period)
        self._sp_alpha = self.period / (float(layout.servo_setpoint_filter) + self.period)
        self._ref = q0.copy()
        # Model-based torque feed-forward (CellLayout.servo_dynamics_feedforward) and the set point's 2nd stage.
        self._dyn_ff = bool(layout.servo_dynamics_feedforward)
        self._prev_vel = np.zeros(n)
        self._ff_acc = np.zeros(n)
        self._acc_alpha = self.period / (float(layout.servo_acceleration_filter) + self.period)
        self._sp2_alpha = self.period / (float(layout.servo_setpoint_filter2) + self.period)
        self._ref2 = q0.copy()
        self._r_now = q0.copy()
        self._q_min = np.ascontiguousarray(model.q_min, dtype=float)
        self._q_max = np.ascontiguousarray(model.q_max, dtype=float)
        if coworker is not None:
            self._cw_args = coworker.kernel_args(self.data)
        else:  # placeholders of the kernel's types; not read
            self._cw_args = (
                np.zeros((1, _ck.NCOL)),
                np.zeros(1),
                np.zeros(_ck.PARAM_LEN),
                np.zeros(0, dtype=np.int64),
                np.zeros(_ck.WORK_LEN),
                np.zeros((0, 3)),
                np.zeros((0, 4)),
            )
        # Everything run_cycles takes but n, t0, the mode and the log, gathered once (the arrays are
        # updated in place by the command methods).
        self._kernel_args = (
            self._addr[0],
            self._addr[1],
            self._ctrl,
            self._target,
            self._qd_cmd,
            self._q_min,
            self._q_max,
            self._dyn_model.packed,
            self._dyn_model.gravity,
            self._q_view,
            self._kp,
            self._tau_g,
            self._qd_view,
            float(layout.servo_kv),
            self._ki,
            self._integral,
            self._integral_max,
            self._tau_max,
            bool(layout.servo_velocity_feedforward),
            self._prev_target,
            self._ff_alpha,
            self._ff_vel,
            self._sp_alpha,
            self._ref,
            self._dyn_ff,
            self._prev_vel,
            self._acc_alpha,
            self._ff_acc,
            self._sp2_alpha,
            self._ref2,
            self._r_now,
            coworker is not None,
            *self._cw_args,
            self._sensordata,
        )
        self._run_cycles = _RUN_CYCLES.compile()  # the bare entry point (loaded from Numba's cache now)
        self.digital_outputs = np.zeros(N_DIGITAL_OUTPUTS, dtype=bool)
        self.led = "off"
        mujoco.mj_forward(self.mj, self.data)

    # ----------------------------------------------------------------- state
    def time(self) -> float:
        return float(self.data.time)

    def joint_positions(self) -> np.ndarray:
        return self._q_view.copy()

    def joint_velocities(self) -> np.ndarray:
        return self._qd_view.copy()

    def joint_accelerations(self) -> np.ndarray:
        """Joint accelerations of the last step (n,) [rad/s^2] (twin only: ground truth)."""
        return self._qdd_view.copy()

    def measured_torques(self) -> np.ndarray:
        """Torque each joint's drive delivers (n,) [N m] (the iiwa's joint torque sensors)."""
        return self._tau_view.copy()

    def external_torques(self) -> np.ndarray:
        """Joint torques the environment applies to the robot (n,) [N m]: ``J^T F_ext`` for a force at a point.

        Estimated as the iiwa does, from the model and the joint torques:
        ``(M qdd + C qd + g) - tau_drive``, with the payload of ``tool`` in the model.
        """
        return (
            inverse_dynamics(
                self._dyn_model, self.joint_positions(), self.joint_velocities(), self.joint_accelerations()
            )
            - self.measured_torques()
        )

    def flange_wrench(self) -> np.ndarray:
        """Force [N] and torque [N m] the flange exerts on the tool, in the flange frame, (6,)."""
        s = self.data.sensordata
        return np.concatenate([s[self._f_adr : self._f_adr + 3], s[self._t_adr : self._t_adr + 3]])

    @property
    def target(self) -> np.ndarray:
        """Current joint position target (n,) [rad]."""
        return self._target.copy()

    def servo_integral_torque(self) -> np.ndarray:
        """The servo's integral torque ``ki * integral(target - q) dt`` (n,) [N m] (zero without ``servo_ki``)."""
        return self._ki * self._integral

    def reset_servo_integral(self) -> None:
        """Zero the servo's integrator (as a drive does when it is re-enabled); the next cycles build it again."""
        self._integral[:] = 0.0

    # ----------------------------------------------------------------- commands
    def _check_position(self, q: np.ndarray, what: str) -> None:
        self.model.check_limits(q=q, what=what, consequence="the command was not applied")

    def command_joint_positions(self, q) -> None:
        """Stream a joint target (n,) [rad]; refused if outside the limits or faster than ``qd_max``."""
        q = finite_joint_vector(q, self.model.n, "q")
        self._check_position(q, "command_joint_positions")
        step = np.abs(q - self._target)
        limit = self.model.qd_max * self.period * _SPEED_SLACK
        bad = np.flatnonzero(step > limit)
        if bad.size:
            j = bad[0]
            raise JointLimitError(
                f"command_joint_positions: joint {j + 1} would move {step[j]:.6g} rad in one {self.period * 1e3:g} ms "
                f"cycle, above its speed limit {self.model.qd_max[j]:.6g} rad/s; the command was not applied"
            )
        self._target[:] = q  # in place: the compiled loop's argument tuple holds this array
        self._velocity_mode = False

    def command_joint_velocities(self, qd) -> None:
        """Joint velocity command (n,) [rad/s], integrated each cycle; refused above ``qd_max``."""
        qd = finite_joint_vector(qd, self.model.n, "qd")
        self.model.check_limits(qd=qd)
        self._qd_cmd[:] = qd
        self._velocity_mode = True

    def set_digital_output(self, index: int, value: bool) -> None:
        if not 0 <= int(index) < N_DIGITAL_OUTPUTS:
            raise InputValueError(f"digital output index must be 0..{N_DIGITAL_OUTPUTS - 1}, got {index}")
        self.digital_outputs[int(index)] = bool(value)

    def compiled_cycle_args(self) -> tuple:
        """The arguments of the compiled cycle kernel (``sim._cycle_kernel.run_cycles``) but the cycle
        count, period, start time and mode, in its order, with the (empty) sensor log last: the
        twin's own buffers, for a compiled loop that steps this twin itself (``step()``'s cycle in
        velocity mode). Requires no ``hooks``."""
        if self.hooks:
            raise ConfigurationError("a twin with Python hooks steps in Python; it has no compiled cycle")
        return (*self._kernel_args, self._no_log)

    # ----------------------------------------------------------------- stepping
    def step(self, n: int = 1, sensor_log: np.ndarray | None = None) -> None:
        """Run ``n`` control cycles (default 1) under the current command.

        ``sensor_log``, a float64 array (n, ``mj.nsensordata``), receives MuJoCo's sensor data
        (joint torques ``tau1..``, flange force and torque, TCP accelerometer; see
        ``mj.sensor_adr``) after every cycle.

        Each cycle integrates a velocity command (refused, before that cycle, if it would cross a
        joint limit: :class:`JointLimitError` says after how many cycles), applies the target,
        moves the coworker, runs the Python hooks, and steps the physics. Like the iiwa's joint
        position control, the servo is PD plus gravity compensation,
        ``kp (target - q) - kv qd + g(q)``, the total within ``tau_max``: MuJoCo's position
        actuator driven to ``target + g(q) / kp`` with g from ``safecobot.dynamics`` (tool payload
        included), saturated by its force range; damping is integrated implicitly. With the
        layout's ``servo_ki`` and ``servo_velocity_feedforward`` it is
        ``kp e + ki int(e) dt + kv (qd_target - qd) + g(q)`` (e = target - q; the integral clamped
        and frozen while the drive saturates; see :class:`~safecobot.sim.CellLayout`), the extra
        torques entering the same way, ``/ kp`` on the actuator's target; with
        ``servo_setpoint_filter`` (and ``servo_setpoint_filter2``) the servo follows the first-order
        (second-order) smoothed target instead, and with ``servo_dynamics_feedforward`` g(q) is
        replaced by the inverse dynamics of that set point, ``M(q) qdd_ref + C(q, qd_ref) qd_ref + g(q)``
        (RNEA with the tool payload; the model-based feed-forward of an industrial joint).
        Without hooks the n cycles run in one compiled call; sensors (``measured_torques``,
        ``flange_wrench``, scans) then see the state after the last one, as after n single steps
        (MuJoCo evaluates them on the last cycle only, unless ``sensor_log`` asks for every cycle).
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise InputTypeError(f"n must be an int >= 0, got {n!r}")
        if n < 0:
            raise InputValueError(f"n must be an int >= 0 (cycles), got {n}")
        n = int(n)
        log = self._no_log
        if sensor_log is not None:
            log = check_out(sensor_log, (n, self.mj.nsensordata), "sensor_log")
        if self.hooks:
            for k in range(n):
                t = self.data.time
                for hook in self.hooks:
                    hook(self.data, t)
                self._run(1, log[k : k + 1] if sensor_log is not None else log, k, n)
        elif n > 1 and sensor_log is None and self.mj.nsensor:
            # Nobody can read the sensors of cycles 1..n-1: skip them (the F/T sensor and the
            # accelerometer need MuJoCo's post-constraint RNE pass, ~2 µs a cycle), evaluate the last.
            opt = self.mj.opt
            flags = opt.disableflags
            opt.disableflags = flags | self._no_sensors
            try:
                self._run(n - 1, log, 0, n)
            finally:
                opt.disableflags = flags
            self._run(1, log, n - 1, n)
        else:
            self._run(n, log, 0, n)

    def _run(self, n: int, log: np.ndarray, before: int, total: int) -> None:
        """n cycles of a ``step(total)`` call of which ``before`` are done."""
        a = self._kernel_args
        done, joint = self._run_cycles(
            a[0], a[1], n, self.period, self.data.time, a[2], a[3], a[4], self._velocity_mode, *a[5:], log
        )
        if joint >= 0:
            m = self.model
            nxt = self._target[joint] + self._qd_cmd[joint] * self.period
            raise JointLimitError(
                f"command_joint_velocities: joint {joint + 1} target {nxt:.6g} rad would leave "
                f"[{m.q_min[joint]:.6g}, {m.q_max[joint]:.6g}] after {before + done} of {total} cycles; "
                "the robot holds there"
            )


def _entries(array: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``array[index]`` as a view: the cell builds the robot's hinges first and in order."""
    start = int(index[0])
    if not np.array_equal(index, np.arange(start, start + index.size)):
        raise ModelError(f"the robot's joint entries {index.tolist()} are not consecutive in the MuJoCo model")
    return array[start : start + index.size]


@dataclass
class PacingReport:
    """Outcome of :meth:`RealTimePacer` runs: cycles, missed deadlines, worst lateness [s]."""

    cycles: int = 0
    missed_deadlines: int = 0
    max_lateness: float = 0.0


class RealTimePacer:
    """Wall-clock pacing for a control loop: sleep until just before each deadline, then spin.

    ``wait()`` returns when the next period boundary has passed; a cycle whose boundary had
    already passed by more than one period counts as a missed deadline (the schedule is then
    re-anchored, as a real-time controller would skip, not bunch, late cycles).
    """

    def __init__(self, period: float, spin: float = 2e-4) -> None:
        if not (isinstance(period, (int, float)) and 0.0 < period < float("inf")):
            raise ConfigurationError(f"period must be a finite number > 0 s, got {period!r}")
        if not (isinstance(spin, (int, float)) and 0.0 <= spin < float("inf")):
            raise ConfigurationError(f"spin must be a finite number >= 0 s, got {spin!r}")
        self.period = float(period)
        self.spin = float(spin)
        self.report = PacingReport()
        self._next = time.perf_counter() + self.period

    def wait(self) -> None:
        now = time.perf_counter()
        late = now - self._next
        if late > self.period:
            self.report.missed_deadlines += 1
            self.report.max_lateness = max(self.report.max_lateness, late)
            self._next = now + self.period
        else:
            if self._next - now > self.spin:
                time.sleep(self._next - now - self.spin)
            while time.perf_counter() < self._next:
                pass
            self.report.max_lateness = max(self.report.max_lateness, max(late, 0.0))
            self._next += self.period
        self.report.cycles += 1
