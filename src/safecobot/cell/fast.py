"""The cell loop on the in-process twin, compiled: the same loop, bit for bit, tens of times faster.

:class:`CompiledCellLoop` is a :class:`~.loop.CellLoop` whose :meth:`~CompiledCellLoop.run` runs
the cycles between two events in one compiled call (:func:`._fast_kernels.run_chunk`) instead of
one Python :meth:`~.loop.CellLoop.cycle` each. An event is what needs Python: a laser scan or an
IMU reading falling due (the perception, sec. 3.2, stays the Python objects of
:class:`~.perception.CellPerception`, called exactly when the Python loop calls them), a sensor
going stale or fresh (the log line and the stand-still decision), an observer tick (the twin's
ground truth, the live viewer), a progress report, the end of the run. At an event the chunk
ends, Python does what :meth:`~.loop.CellLoop.cycle` does at the start of that cycle (poll the
sources, feed the perception, check staleness, decide whether to act), and the next chunk runs.
Within a chunk the controller (:class:`~safecobot.control.AvoidanceController`, sec. 3.3.5), the
task (:class:`~safecobot.control.TaskStateMachine`, Alg. 3.4), the command check and the twin's
cycle run the very kernels the Python objects call, on the objects' own arrays; every record
column, the controller's and the task's state and the twin's state therefore equal the Python
loop's exactly (tests/cell/test_fast.py). The one column that differs is ``control_us``, the
measured wall time of the controller's step (no Python call around it here).

Used when the cell is all twin and in-process: a :class:`~safecobot.sim.TwinRobot` without
hooks, its own :class:`~.twin.TwinScanSource` and :class:`~.twin.TwinImuSource`, a
:class:`~.perception.CellPerception` and the thesis :class:`~safecobot.control.AvoidanceController`;
otherwise (real devices, the Newton controller, wrapped sources) :meth:`run` is the Python loop's.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable

import numba
import numpy as np

from .._kernel_call import Kernel, raise_for_status
from ..control import AvoidanceController, TaskStateMachine
from ..control import _task_kernels as TK
from ..errors import JointLimitError, NonFiniteError
from ..sim import TwinRobot
from . import _fast_kernels as FK
from .loop import CellLoop
from .perception import CellPerception
from .twin import TwinImuSource, TwinScanSource

_STALE_CODES = {"": FK.FRESH, "laser scanner": FK.STALE_SCANNER, "IMU stream": FK.STALE_IMUS}
#: Cycles between two progress reports of :meth:`CellLoop.run`.
PROGRESS_CYCLES = 1000
_NO_HUMAN = np.zeros((0, 7))
_NO_VELOCITY = np.zeros((0, 2, 3))


def compiled_path_refusal(loop: CellLoop) -> str:
    """Why ``loop`` cannot run compiled ('' when it can): what :class:`CompiledCellLoop` needs."""
    robot = loop.robot
    if type(robot) is not TwinRobot:
        return f"the robot is a {type(robot).__name__}, not the in-process twin"
    if robot.hooks:
        return "the twin runs Python hooks every cycle"
    if type(loop.scans) is not TwinScanSource or loop.scans.twin is not robot:
        return f"the scans come from a {type(loop.scans).__name__}, not the twin's scanner"
    if type(loop.imus) is not TwinImuSource or loop.imus.twin is not robot:
        return f"the IMU readings come from a {type(loop.imus).__name__}, not the twin's IMUs"
    if type(loop.perception) is not CellPerception:
        return f"the perception is a {type(loop.perception).__name__}"
    if type(loop.controller) is not AvoidanceController:
        return f"the controller is a {type(loop.controller).__name__}, not the thesis AvoidanceController"
    if loop.task is not None and type(loop.task) is not TaskStateMachine:
        return f"the task is a {type(loop.task).__name__}"
    if loop.shield is not None:
        return "the safety shield runs in Python between the controller and the twin"
    return ""


class CompiledCellLoop(CellLoop):
    """A :class:`~.loop.CellLoop` that runs compiled where it can (see the module docstring).

    Same parameters as :class:`~.loop.CellLoop`. ``compiled`` (default True) chooses the compiled
    run where :func:`compiled_path_refusal` allows it; :attr:`refusal` says why it does not. The
    compiled run also needs the loop's parts to stay what they were when it started.
    """

    def __init__(self, *args, compiled: bool = True, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._entry: Callable | None = None
        self.compiled = compiled

    @property
    def compiled(self) -> bool:
        """Run compiled where :func:`compiled_path_refusal` allows it (set False for the Python loop)."""
        return self._compiled

    @compiled.setter
    def compiled(self, value: bool) -> None:
        self._compiled = bool(value)

    @property
    def refusal(self) -> str:
        """Why :meth:`run` runs the Python loop ('' when it runs compiled), for the loop's parts as they
        are now (a test may put a wrapper in front of a source after the loop was built)."""
        return compiled_path_refusal(self) if self._compiled else "compiled=False"

    # ------------------------------------------------------------------ the run
    def _cycles(self, last: float, progress: Callable[[float], None] | None) -> None:
        """As :meth:`CellLoop._cycles <safecobot.cell.loop.CellLoop._cycles>`, compiled between events."""
        if self.refusal:
            super()._cycles(last, progress)
            return
        robot = self.robot
        args = self._arguments()
        robot.command_joint_velocities(self.qd_cmd)  # velocity mode, as the Python loop's first command
        while True:
            k0 = self.k
            done = self._chunk(args, last)  # counts its cycles in self.k
            if self.k % self.tick_cycles == 0 and done:
                for observer in self.observers:
                    observer(self)
            if progress is not None and self.k // PROGRESS_CYCLES > k0 // PROGRESS_CYCLES:
                progress(self.t)
            if robot.time() >= last:
                break

    def _arguments(self) -> list:
        """The kernel's argument list with the arrays that stay (the per-chunk values are set in :meth:`_chunk`)."""
        robot, ctrl = self.robot, self.controller
        assert isinstance(robot, TwinRobot) and isinstance(ctrl, AvoidanceController)
        P, tcp, caps, block, info = ctrl.kernel_arrays()
        if self.task is not None:
            path, params, state, goal = self.task.kernel_arrays()
        else:
            path, params, state, goal = (
                np.zeros((1, TK.PATH_COLS)),
                np.zeros(TK.PARAM_LEN),
                np.zeros(TK.STATE_LEN),
                np.zeros(3),
            )
        hold = np.zeros(3) if self.hold_point is None else np.ascontiguousarray(self.hold_point, dtype=float)
        cols = self.record.reserve(PROGRESS_CYCLES)
        args = [
            0, self.period, 0.0, 0.0,  # m, dt, t0, t_end
            np.zeros(2), np.zeros(2),  # due, latest
            np.array([self.scans.stale_after, self.imus.stale_after], dtype=float),
            float(self.perception.calibration_end), 0, False, 0,  # cal_end, stale, ready, mode
            int(time.CLOCK_MONOTONIC), np.zeros(2, dtype=np.int64),
            P, tcp, caps, block, info, _NO_HUMAN, _NO_VELOCITY,
            self.task is not None, path, params, state, goal, hold, self.goal_pauses,
            self.qd_cmd, np.ascontiguousarray(robot.model.qd_max, dtype=float), robot.compiled_cycle_args(),
            math.nan, *(cols[c] for c in _COLUMNS), 0, np.zeros(3, dtype=np.int64),
        ]  # fmt: skip
        if self._entry is None:
            self._entry = Kernel(FK.run_chunk, *(numba.typeof(a) for a in args)).compile()
        return args

    def _chunk(self, args: list, last: float) -> int:
        """One event's Python (what :meth:`CellLoop.cycle` does before the controller) and the compiled
        cycles up to the next event; returns the cycles run (and counts them in :attr:`k`)."""
        robot = self.robot
        t = robot.time()
        stale = self._sense(t)
        human, hvel = self.perception.table() if self.ready else (_NO_HUMAN, _NO_VELOCITY)
        k = self.k
        m = min(self.tick_cycles - k % self.tick_cycles, PROGRESS_CYCLES - k % PROGRESS_CYCLES)
        rec = self.record
        cols = rec.reserve(m)
        row0 = rec.size
        scans, imus = self.scans, self.imus
        assert isinstance(scans, TwinScanSource) and isinstance(imus, TwinImuSource)
        args[_M], args[_T0], args[_T_END] = m, t, last
        due, latest = args[_DUE], args[_LATEST]
        due[0], due[1] = scans.scanner.clock.next_time, imus.imus.clock.next_time
        latest[0], latest[1] = _time(scans.latest()), _time(imus.latest())
        args[_STALE], args[_READY], args[_MODE] = _STALE_CODES[stale], self.ready, self.mode
        args[_HUMAN], args[_HVEL] = np.ascontiguousarray(human), np.ascontiguousarray(hvel)
        args[_COL0 : _COL0 + len(_COLUMNS)] = [cols[c] for c in _COLUMNS]
        args[_ROW0], args[_T_PREV] = row0, float(cols["t"][row0 - 1]) if row0 else math.nan
        status = args[_STATUS]
        assert self._entry is not None
        done = int(self._entry(*args))
        rec.commit(done)
        self.k += done
        if done:
            last_row = row0 + done - 1
            self.t = float(cols["t"][last_row])
            self.goal = cols["goal"][last_row].copy()
            self.active = bool(cols["active"][last_row])
        if status[0]:
            self._refused(int(status[0]), int(status[2]), human, hvel)
        if not done:  # an event due at once again (cannot happen with the twin's clocks): one Python cycle
            self.cycle()
            self.k += 1
            return 1
        return done

    def _refused(self, status: int, joint: int, human: np.ndarray, hvel: np.ndarray) -> None:
        """Raise the typed error of a cycle the kernel refused, by repeating its Python calls."""
        robot = self.robot
        if status == FK.SPEED:
            robot.command_joint_velocities(self.qd_cmd)  # raises: above qd_max or not finite
            raise JointLimitError(f"joint {joint + 1} velocity command {self.qd_cmd[joint]:.6g} rad/s was refused")
        if status == FK.JOINT:
            robot.command_joint_velocities(self.qd_cmd)
            robot.step()  # raises: the integration would leave a joint limit
            raise JointLimitError(f"joint {joint + 1} would leave its limits; the robot holds there")
        goal, active = self._goal()
        q, qd = robot.joint_positions(), robot.joint_velocities()
        self.controller.step(q, qd, goal, human, hvel, active=active, out=self.qd_cmd)  # raises the typed error
        raise_for_status(status, detail="the avoidance step failed in the compiled loop")
        raise NonFiniteError("the avoidance step failed in the compiled loop")


#: The record columns the kernel writes, in its argument order.
_COLUMNS = ("t", "period", "q", "qd_cmd", "goal", "d_perceived", "in_zone", "active", "mode", "control_us")
# positions in run_chunk's argument list of what changes from chunk to chunk
_PARAMS = tuple(inspect.signature(FK.run_chunk.py_func).parameters)
_M, _T0, _T_END, _DUE, _LATEST = (_PARAMS.index(p) for p in ("m", "t0", "t_end", "due", "latest"))
_STALE, _READY, _MODE, _HUMAN, _HVEL = (_PARAMS.index(p) for p in ("stale", "ready", "mode", "human", "hvel"))
_COL0, _ROW0, _STATUS = _PARAMS.index("c_t"), _PARAMS.index("row0"), _PARAMS.index("status")
_T_PREV = _PARAMS.index("t_prev")


def _time(sample) -> float:
    return -math.inf if sample is None else float(sample.time)


__all__ = ["CompiledCellLoop", "compiled_path_refusal", "PROGRESS_CYCLES"]
