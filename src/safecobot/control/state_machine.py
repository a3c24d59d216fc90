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

Typical loop::

    sm = TaskStateMachine(path)
    while not sm.completed:
        qd, info = ctrl.step(q, qd, sm.goal, human, human_vel, active=sm.avoidance_active)
        robot.command_joint_velocities(qd)
        sm.step(ctrl.config.dt, info)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _settings
from .._checks import finite_array, finite_scalar
from ..errors import InputTypeError, InputValueError
from .path import TaskPath

MOVING, PAUSED, REACHING, COMPLETED = "moving", "paused", "reaching", "completed"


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
        self.reset()

    def reset(self) -> None:
        """Back to the start of the first segment (put the TCP there before running)."""
        self.segment = 0
        self.arc = 0.0  # arc length of the goal along the current segment [m]
        self.completed = False
        self.phase = MOVING
        self.human_in_zone = False
        self._switched = False

    @property
    def goal(self) -> np.ndarray:
        """Goal point (3,) for the next control step [m]."""
        if self.completed:
            return self.path.end
        return self.path.segments[self.segment].point_at(self.arc)

    @property
    def avoidance_active(self) -> bool:
        """Avoidance flag of the current segment (of the last one once completed)."""
        return self.path.segments[min(self.segment, len(self.path) - 1)].avoidance

    @property
    def progress(self) -> float:
        """Share of the path length the goal has covered, [0, 1]."""
        if self.completed:
            return 1.0
        return float((self._before[self.segment] + self.arc) / self.path.length)

    def status(self) -> TaskStatus:
        """The current state as a :class:`TaskStatus`."""
        return TaskStatus(
            self.goal,
            min(self.segment, len(self.path) - 1),
            self.avoidance_active,
            self.phase,
            self.progress,
            self.completed,
            self.human_in_zone,
            self._switched,
        )

    def step(self, dt: float, info=None, *, in_zone: bool | None = None, tcp=None) -> TaskStatus:
        """Advance one control cycle of ``dt`` seconds.

        Parameters
        ----------
        dt : float
            Cycle time [s], > 0.
        info : AvoidanceInfo, optional
            The controller's record of this cycle: gives the safety-zone test (its
            ``in_safety_zone``, or ``d_min`` against ``safety_distance``) and the TCP (``eef``).
        in_zone : bool, optional
            The safety-zone test directly (instead of ``info``).
        tcp : array_like, shape (3,), optional
            TCP position [m] (instead of ``info``). Without a TCP the next segment starts as soon
            as the goal reaches the segment end.
        """
        if not finite_scalar(dt, "dt") > 0.0:
            raise InputValueError(f"dt must be > 0 s, got {dt!r}")
        if info is not None:
            if in_zone is not None or tcp is not None:
                raise InputValueError("give either info or in_zone/tcp, not both")
            zone = info.in_safety_zone if self.safety_distance is None else info.d_min < self.safety_distance
            tcp = info.eef
        else:
            if in_zone is None:
                raise InputValueError("step needs info (an AvoidanceInfo) or in_zone")
            zone = bool(in_zone)
            tcp = None if tcp is None else finite_array(tcp, (3,), "tcp")
        self.human_in_zone = bool(zone)
        self._switched = False
        if self.completed:
            self.phase = COMPLETED
            return self.status()
        seg = self.path.segments[self.segment]
        length = self._lengths[self.segment]
        hold = self.human_in_zone and (seg.avoidance or self.pause_inactive)
        if self.arc < length:
            if hold:
                self.phase = PAUSED
            else:
                self.arc = min(self.arc + self.path.speed_of(self.segment) * dt, length)
                self.phase = MOVING
        if self.arc >= length:
            self.phase = REACHING
            if tcp is None or float(np.linalg.norm(tcp - seg.end)) <= self.reach_tolerance:
                self._next_segment()
        return self.status()

    def _next_segment(self) -> None:
        was = self.avoidance_active
        if self.segment + 1 >= len(self.path):
            self.completed = True
            self.phase = COMPLETED
            self.arc = self._lengths[-1]
            return
        self.segment += 1
        self.arc = 0.0
        self.phase = MOVING
        self._switched = self.avoidance_active != was

    def __repr__(self) -> str:
        return (
            f"TaskStateMachine(segment={self.segment}/{len(self.path)}, phase={self.phase!r}, "
            f"progress={self.progress:.3f})"
        )


__all__ = ["TaskStateMachine", "TaskStatus", "MOVING", "PAUSED", "REACHING", "COMPLETED"]
