"""The collaborative task of thesis Alg. 3.4: a goal point moving along a path, pausing for the coworker.

Per control cycle (read with Fig. 3.22):

- on a collision-avoidance segment, while nobody is in the safety zone, the goal point moves
  along the segment at the segment's speed and the attraction pulls the TCP after it (B); while
  someone is in the zone the goal point stops (the controller's quasi-integral stops
  accumulating and the repulsion acts) (C); when the zone is clear again it moves on (D);
- on a segment without avoidance (clip insertion), the avoidance is off and the robot tracks the
  segment whatever the coworker does (E), unless ``pause_inactive`` is set;
- at the end of a segment the goal point waits until the TCP has reached it, then the next
  segment starts; after the last one the task is ``completed``.

"In the safety zone" means ``d_min - d_cr < d0`` (the zone where the repulsion acts,
:attr:`AvoidanceInfo.in_safety_zone`), or ``d_min < safety_distance`` when one is given.
Switching between segments of different avoidance flags switches the controller, which reshapes
its repulsion and attraction scale (Alg. 3.2) so the command stays continuous.

The step is one compiled kernel (:mod:`._task_kernels`) on the machine's packed arrays
(:meth:`TaskStateMachine.kernel_arrays`); a compiled control loop calls the same kernel, so both
give the same goals to the last bit. From Python a step costs about 3 µs.

Typical loop::

    sm = TaskStateMachine(path)
    while not sm.completed:
        qd, info = ctrl.step(q, qd, sm.goal, human, human_vel, active=sm.avoidance_active)
        robot.command_joint_velocities(qd)
        sm.step(ctrl.config.dt, info)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _settings
from .._checks import finite_array, finite_scalar
from .._kernel_call import BOOL, FLOAT, OUT1, OUT2, VEC, Kernel
from ..errors import InputTypeError, InputValueError
from . import _task_kernels as TK
from .info import AvoidanceInfo
from .path import TaskPath

MOVING, PAUSED, REACHING, COMPLETED = "moving", "paused", "reaching", "completed"
_PHASES = {TK.PH_MOVING: MOVING, TK.PH_PAUSED: PAUSED, TK.PH_REACHING: REACHING, TK.PH_COMPLETED: COMPLETED}

# path, params, state, dt, zone, has_tcp, tcp (3,), goal (3,)
_STEP = Kernel(TK.task_step_kernel, OUT2, OUT1, OUT1, FLOAT, BOOL, BOOL, VEC, OUT1)
# path, params, state, dt, the avoidance controller's info block, goal (3,)
_STEP_INFO = Kernel(TK.task_step_info_kernel, OUT2, OUT1, OUT1, FLOAT, OUT1, OUT1)
_GOAL = Kernel(TK.task_goal_kernel, OUT2, OUT1, OUT1)
_NO_TCP = np.zeros(3)


@dataclass(frozen=True)
class TaskStatus:
    """What :meth:`TaskStateMachine.step` decided.

    Attributes
    ----------
    goal : ndarray, shape (3,)
        Goal point for the next control step, base frame [m].
    segment : int
        Index of the current segment.
    avoidance_active : bool
        The current segment's avoidance flag (pass it to ``AvoidanceController.step(active=...)``).
    phase : str
        ``"moving"`` (goal advancing), ``"paused"`` (human in the safety zone), ``"reaching"``
        (goal at the segment end, waiting for the TCP) or ``"completed"``.
    progress : float
        Arc length the goal has covered over the path length, in [0, 1].
    completed : bool
        The TCP reached the end of the last segment.
    human_in_zone : bool
        The safety-zone test of this step.
    switched : bool
        The avoidance flag changed in this step (a new segment with the other flag began).
    """

    goal: np.ndarray
    segment: int
    avoidance_active: bool
    phase: str
    progress: float
    completed: bool
    human_in_zone: bool
    switched: bool


class TaskStateMachine:
    """Goal-point state machine of Alg. 3.4 over a :class:`TaskPath`.

    Parameters
    ----------
    path : TaskPath
    safety_distance : float, optional
        The human is in the safety zone when ``d_min < safety_distance`` [m]; default: when
        ``d_min - d_cr < d0`` (the controller's :attr:`AvoidanceInfo.in_safety_zone`).
    reach_tolerance : float
        The TCP has reached a segment end when it is within this distance of it [m].
    pause_inactive : bool
        Pause the goal on segments without avoidance too while someone is in the zone (the
        thesis keeps working there).
    """

    def __init__(
        self,
        path: TaskPath,
        *,
        safety_distance: float | None = None,
        reach_tolerance: float = 0.005,
        pause_inactive: bool = False,
    ) -> None:
        if not isinstance(path, TaskPath):
            raise InputTypeError(f"path must be a TaskPath, got {type(path).__name__}")
        self.path = path
        self.safety_distance = (
            None
            if safety_distance is None
            else _settings.number("safety_distance [m]", safety_distance, low=0.0, low_open=True)
        )
        self.reach_tolerance = _settings.number("reach_tolerance [m]", reach_tolerance, low=0.0, low_open=True)
        self.pause_inactive = bool(pause_inactive)
        self._lengths = np.array([s.length for s in path.segments])
        self._before = np.concatenate([[0.0], np.cumsum(self._lengths)[:-1]])
        self._length = path.length
        # The packed arrays of the compiled step (see _task_kernels): the whole state lives there.
        table = np.zeros((len(path), TK.PATH_COLS))
        for i, seg in enumerate(path.segments):
            table[i, TK.P_START : TK.P_START + 3] = seg.start
            table[i, TK.P_END : TK.P_END + 3] = seg.end
            table[i, TK.P_DIR : TK.P_DIR + 3] = seg.direction
            table[i, TK.P_LEN] = self._lengths[i]
            table[i, TK.P_SPEED] = path.speed_of(i)
            table[i, TK.P_AVOID] = 1.0 if seg.avoidance else 0.0
            table[i, TK.P_BEFORE] = self._before[i]
        self._path = table
        self._params = np.zeros(TK.PARAM_LEN)
        self._params[TK.C_REACH] = self.reach_tolerance
        if self.safety_distance is not None:
            self._params[TK.C_SAFETY] = self.safety_distance
            self._params[TK.C_USE_SAFETY] = 1.0
        self._params[TK.C_PAUSE_INACTIVE] = 1.0 if self.pause_inactive else 0.0
        self._params[TK.C_TOTAL] = self._length
        self._state = np.zeros(TK.STATE_LEN)
        self._goal = np.zeros(3)
        self.reset()

    def reset(self) -> None:
        """Back to the start of the first segment (put the TCP there before running)."""
        self._state[:] = 0.0
        self._state[TK.S_PHASE] = TK.PH_MOVING
        _GOAL.entry(self._path, self._state, self._goal)

    # ------------------------------------------------------------------ state (views of the packed arrays)
    @property
    def segment(self) -> int:
        """Index of the current segment (``len(path) - 1`` once completed)."""
        return int(self._state[TK.S_SEGMENT])

    @property
    def arc(self) -> float:
        """Arc length of the goal along the current segment [m]."""
        return float(self._state[TK.S_ARC])

    @property
    def completed(self) -> bool:
        """The TCP reached the end of the last segment."""
        return bool(self._state[TK.S_COMPLETED])

    @property
    def phase(self) -> str:
        """``"moving"``, ``"paused"``, ``"reaching"`` or ``"completed"`` (see :class:`TaskStatus`)."""
        return _PHASES[int(self._state[TK.S_PHASE])]

    @property
    def human_in_zone(self) -> bool:
        """The safety-zone test of the last step."""
        return bool(self._state[TK.S_IN_ZONE])

    @property
    def goal(self) -> np.ndarray:
        """Goal point (3,) for the next control step [m] (a new array)."""
        return self._goal.copy()

    @property
    def avoidance_active(self) -> bool:
        """Avoidance flag of the current segment (of the last one once completed)."""
        return bool(self._path[int(self._state[TK.S_SEGMENT]), TK.P_AVOID] != 0.0)

    @property
    def progress(self) -> float:
        """Share of the path length the goal has covered, [0, 1]."""
        st = self._state
        if st[TK.S_COMPLETED]:
            return 1.0
        return float((self._before[int(st[TK.S_SEGMENT])] + st[TK.S_ARC]) / self._length)

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(path, params, state, goal)``: the arrays the compiled step works on (see
        :mod:`safecobot.control._task_kernels`), for a compiled loop that steps this state machine
        itself. They are the object's state: a loop that writes them moves this object."""
        return self._path, self._params, self._state, self._goal

    def status(self) -> TaskStatus:
        """The current state as a :class:`TaskStatus`."""
        st = self._state
        return TaskStatus(
            self._goal.copy(),
            int(st[TK.S_SEGMENT]),
            bool(self._path[int(st[TK.S_SEGMENT]), TK.P_AVOID] != 0.0),
            _PHASES[int(st[TK.S_PHASE])],
            self.progress,
            bool(st[TK.S_COMPLETED]),
            bool(st[TK.S_IN_ZONE]),
            bool(st[TK.S_SWITCHED]),
        )

    def step(self, dt: float, info=None, *, in_zone: bool | None = None, tcp=None) -> TaskStatus:
        """Advance one control cycle of ``dt`` seconds.

        Parameters
        ----------
        dt : float
            Cycle time [s], > 0.
        info : ControlInfo, optional
            The controller's record of this cycle (an :class:`AvoidanceInfo` or any object with
            ``in_safety_zone``, ``d_min`` and ``eef``): gives the safety-zone test (its
            ``in_safety_zone``, or ``d_min`` against ``safety_distance``) and the TCP (``eef``).
        in_zone : bool, optional
            The safety-zone test directly (instead of ``info``).
        tcp : array_like, shape (3,), optional
            TCP position [m] (instead of ``info``). Without a TCP the next segment starts as soon
            as the goal reaches the segment end.
        """
        if not (type(dt) is float and 0.0 < dt < math.inf):
            if not finite_scalar(dt, "dt") > 0.0:
                raise InputValueError(f"dt must be > 0 s, got {dt!r}")
            dt = float(dt)
        if info is not None:
            if in_zone is not None or tcp is not None:
                raise InputValueError("give either info or in_zone/tcp, not both")
            if type(info) is AvoidanceInfo:  # its buffer straight into the kernel a compiled loop calls
                _STEP_INFO.entry(self._path, self._params, self._state, dt, info._buf, self._goal)
                return self.status()
            zone = info.in_safety_zone if self.safety_distance is None else info.d_min < self.safety_distance
            tcp = finite_array(info.eef, (3,), "info.eef")
        else:
            if in_zone is None:
                raise InputValueError("step needs info (an AvoidanceInfo) or in_zone")
            zone = in_zone
            tcp = None if tcp is None else finite_array(tcp, (3,), "tcp")
        has_tcp = tcp is not None
        point = tcp if tcp is not None else _NO_TCP
        _STEP.entry(self._path, self._params, self._state, dt, bool(zone), has_tcp, point, self._goal)
        return self.status()

    def __repr__(self) -> str:
        return (
            f"TaskStateMachine(segment={self.segment}/{len(self.path)}, phase={self.phase!r}, "
            f"progress={self.progress:.3f})"
        )


__all__ = ["TaskStateMachine", "TaskStatus", "MOVING", "PAUSED", "REACHING", "COMPLETED"]
