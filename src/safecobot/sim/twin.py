"""The twin backend of the :class:`~safecobot.interfaces.robot.Robot` protocol, and real-time pacing.

The physics step equals the control period (1 ms): each :meth:`TwinRobot.step` applies the
current joint target to the position servos, lets every hook (coworker, sensors) update the
scene, and integrates one step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .._checks import finite_joint_vector
from ..dynamics import inverse_dynamics
from ..errors import JointLimitError, ModelError
from ..robots.model import RobotModel
from .mjcf import CellLayout, MjcfPart, ToolLoad, load_cell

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
        Further bodies and sensors (coworker, scanner sites).
    hooks : tuple of callables ``hook(mjdata, t)``
        Called before every physics step (e.g. ``coworker.apply``).
    q0 : array_like, shape (n,), optional
        Initial joint positions [rad]; default the mid-range configuration clipped to 0.
    """

    def __init__(self, model: RobotModel, layout: CellLayout = CellLayout(), *, tool: ToolLoad | None = None,
                 parts: tuple[MjcfPart, ...] = (), hooks: tuple[Callable, ...] = (), q0=None) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = model
        self.layout = layout
        self.period = float(layout.timestep)
        self.mj, self.data = load_cell(model, layout, tool=tool, parts=parts)
        self._dyn_model = model if tool is None or tool.mass == 0.0 else model.with_payload(
            tool.mass, tool.com, tool.inertia)
        n = model.n
        self._qadr = np.array([self.mj.joint(f"joint{i + 1}").qposadr[0] for i in range(n)])
        self._vadr = np.array([self.mj.joint(f"joint{i + 1}").dofadr[0] for i in range(n)])
        self._tau_adr = np.array([self.mj.sensor(f"tau{i + 1}").adr[0] for i in range(n)])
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
        self._mj_step = mujoco.mj_step
        self.digital_outputs = np.zeros(N_DIGITAL_OUTPUTS, dtype=bool)
        self.led = "off"
        mujoco.mj_forward(self.mj, self.data)

    # ----------------------------------------------------------------- state
    def time(self) -> float:
        return float(self.data.time)

    def joint_positions(self) -> np.ndarray:
        return self.data.qpos[self._qadr].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.data.qvel[self._vadr].copy()

    def joint_accelerations(self) -> np.ndarray:
        """Joint accelerations of the last step (n,) [rad/s^2] (twin only: ground truth)."""
        return self.data.qacc[self._vadr].copy()

    def measured_torques(self) -> np.ndarray:
        """Torque each joint's drive delivers (n,) [N m] (the iiwa's joint torque sensors)."""
        return self.data.sensordata[self._tau_adr].copy()

    def external_torques(self) -> np.ndarray:
        """Joint torques the environment applies to the robot (n,) [N m]: ``J^T F_ext`` for a force at a point.

        Estimated as the iiwa does, from the model and the joint torques:
        ``(M qdd + C qd + g) - tau_drive``, with the payload of ``tool`` in the model.
        """
        return inverse_dynamics(self._dyn_model, self.joint_positions(), self.joint_velocities(),
                                self.joint_accelerations()) - self.measured_torques()

    def flange_wrench(self) -> np.ndarray:
        """Force [N] and torque [N m] the flange exerts on the tool, in the flange frame, (6,)."""
        s = self.data.sensordata
        return np.concatenate([s[self._f_adr:self._f_adr + 3], s[self._t_adr:self._t_adr + 3]])

    @property
    def target(self) -> np.ndarray:
        """Current joint position target (n,) [rad]."""
        return self._target.copy()

    # ----------------------------------------------------------------- commands
    def _check_position(self, q: np.ndarray, what: str) -> None:
        m = self.model
        bad = np.flatnonzero((q < m.q_min) | (q > m.q_max))
        if bad.size:
            j = bad[0]
            raise JointLimitError(f"{what}: joint {j + 1} target {q[j]:.6g} rad is outside "
                                  f"[{m.q_min[j]:.6g}, {m.q_max[j]:.6g}]; the command was not applied")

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
                f"cycle, above its speed limit {self.model.qd_max[j]:.6g} rad/s; the command was not applied")
        self._target = q.copy()
        self._velocity_mode = False

    def command_joint_velocities(self, qd) -> None:
        """Joint velocity command (n,) [rad/s], integrated each cycle; refused above ``qd_max``."""
        qd = finite_joint_vector(qd, self.model.n, "qd")
        self.model.check_limits(qd=qd)
        self._qd_cmd = qd.copy()
        self._velocity_mode = True

    def set_digital_output(self, index: int, value: bool) -> None:
        if not 0 <= int(index) < N_DIGITAL_OUTPUTS:
            raise ModelError(f"digital output index must be 0..{N_DIGITAL_OUTPUTS - 1}, got {index}")
        self.digital_outputs[int(index)] = bool(value)

    # ----------------------------------------------------------------- stepping
    def step(self) -> None:
        """One control cycle: integrate velocity commands, apply the target, run hooks, step physics.

        Like the iiwa's joint position control, the servo is PD plus gravity compensation,
        ``kp (target - q) - kv qd + g(q)``, the total within ``tau_max``: MuJoCo's position
        actuator with the bodies' gravity compensation routed through the actuators (see
        ``mjcf``); damping is integrated implicitly.
        """
        if self._velocity_mode:
            nxt = self._target + self._qd_cmd * self.period
            self._check_position(nxt, "command_joint_velocities")
            self._target = nxt
        self._ctrl[:] = self._target
        if self.hooks:
            t = self.data.time
            for hook in self.hooks:
                hook(self.data, t)
        self._mj_step(self.mj, self.data)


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
        if not period > 0.0:
            raise ModelError(f"period must be > 0 s, got {period}")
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
