"""Control: reactive collision avoidance (thesis sec. 3.3.5) and its task state machine (Alg. 3.4).

Pure computation (numpy and Numba, no MuJoCo, sockets or threads): controllers keep their state
in themselves and take measured joint positions, the human's capsules and a goal, and return
joint velocities, so they run unchanged on the twin and on the real robot.

- :class:`AvoidanceConfig`, :class:`AvoidanceController`, :class:`AvoidanceInfo`: attraction to a
  goal at the EEF, repulsion from the closest human capsule, reshaping on switches, limits.
- :class:`TaskPath`, :class:`Segment`, :class:`TaskStateMachine`, :class:`TaskStatus`: the
  collaborative task of Alg. 3.4 (a goal point moving along straight segments, pausing while
  the coworker is in the safety zone; avoidance on or off per segment).
- :mod:`~safecobot.control.repulsion`, :mod:`~safecobot.control.attraction`,
  :mod:`~safecobot.control.reshaping`, :mod:`~safecobot.control.limits`: the equations in plain
  numpy; :class:`ReferenceAvoidanceController`: the whole step in plain numpy (slow, readable).

- :mod:`~safecobot.control.newton`: collision avoidance by Newton's method on the potential field
  (sec. 3.4, Appendix A): joint-space gradient and Hessian from Cartesian ones, damped Newton,
  fixed-step gradient and momentum baselines, the 15-DoF planar test, and the same method as a
  1 kHz controller for the iiwa against capsule obstacles and the coworker.
- :mod:`~safecobot.control.handguide`: precision hand-guiding at the EEF (sec. 4.1), a joint-level
  admittance baseline, and null-space navigation of in-contact obstacles (sec. 4.2).

Not a certified safety function (no SSM or PFL certification): see docs/avoidance.md.
"""

from . import handguide, newton  # subpackages: safecobot.control.handguide, .newton
from .avoidance import DEFAULT_MAX_HUMAN_CAPSULES, AvoidanceController
from .config import AvoidanceConfig
from .info import AvoidanceInfo
from .limits import LIMIT_EEF, LIMIT_POSITION, LIMIT_VELOCITY
from .path import Segment, TaskPath
from .reference import ReferenceAvoidanceController
from .reshaping import Reshaping, max_step_change, reshaping_gamma
from .state_machine import TaskStateMachine, TaskStatus

__all__ = [
    "newton",
    "handguide",
    "AvoidanceConfig",
    "AvoidanceController",
    "AvoidanceInfo",
    "ReferenceAvoidanceController",
    "Segment",
    "TaskPath",
    "TaskStateMachine",
    "TaskStatus",
    "DEFAULT_MAX_HUMAN_CAPSULES",
    "LIMIT_VELOCITY",
    "LIMIT_POSITION",
    "LIMIT_EEF",
    "Reshaping",
    "reshaping_gamma",
    "max_step_change",
]
