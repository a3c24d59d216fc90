"""What the cell's loop asks of a controller: one joint-velocity step per cycle.

The thesis' avoidance controller (:class:`safecobot.control.AvoidanceController`, sec. 3.3.5) and
the Newton-method controller (:class:`safecobot.control.newton.NewtonAvoidanceController`,
sec. 3.4) both satisfy :class:`JointVelocityController`, so the loop, the task state machine
(Alg. 3.4) and the metrics do not know which one runs. Hand-guiding is driven by forces, not by a
goal and a coworker, and keeps its own loop (:mod:`safecobot.control.handguide`).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class ControlInfo(Protocol):
    """The record a controller keeps of its last step (base frame, SI units).

    Attributes
    ----------
    d_min : float
        Smallest perceived robot-obstacle distance [m] (``inf`` with nothing around).
    in_safety_zone : bool
        The coworker is close enough for the task to pause (Alg. 3.4).
    eef : ndarray, shape (3,)
        TCP position [m].
    d0 : float
        Distance within which the repulsion acts [m].
    limited_velocity, limited_position : bool
        The joint speed limits (scaled the command) or the joint position limits (held a joint)
        changed the command of this step.
    """

    @property
    def d_min(self) -> float: ...

    @property
    def in_safety_zone(self) -> bool: ...

    @property
    def eef(self) -> np.ndarray: ...

    @property
    def d0(self) -> float: ...

    @property
    def limited_velocity(self) -> bool: ...

    @property
    def limited_position(self) -> bool: ...


@runtime_checkable
class JointVelocityController(Protocol):
    """A controller that turns the robot's state, a goal point and the perceived coworker into a
    joint-velocity command every cycle.

    ``step(q, qd, goal, human, human_velocity, *, active, out) -> (qd_cmd, info)``:

    - ``q``, ``qd`` (n,): measured joint positions [rad] and velocities [rad/s];
    - ``goal`` (3,): the TCP's goal point, base frame [m] (the task state machine moves it);
    - ``human`` (k, 7): perceived coworker capsules ``[start, end, radius]``, base frame [m];
    - ``human_velocity`` (k, 2, 3) or None: their end-point velocities [m/s] (a controller whose
      potential depends on positions only ignores them);
    - ``active``: collision avoidance on (False: the path segment has it off);
    - ``out`` (n,) or None: buffer for the command.

    The command is within the model's joint speed limits and keeps the joints inside their
    position limits; ``info`` is the controller's :class:`ControlInfo` of this step (the same
    object every step, overwritten).
    """

    @property
    def info(self) -> ControlInfo:
        """The record of the last step."""
        ...

    def step(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        goal: np.ndarray,
        human: np.ndarray,
        human_velocity: np.ndarray | None = None,
        *,
        active: bool = True,
        out: np.ndarray | None = None,
    ) -> tuple[np.ndarray, ControlInfo]: ...


__all__ = ["ControlInfo", "JointVelocityController"]
