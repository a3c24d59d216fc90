"""The one interface every controller talks to: the twin and the real iiwa (KST client) implement it.

Units: rad, rad/s, N m, N, s; vectors in the robot base frame unless named otherwise.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .model import RobotModel


@runtime_checkable
class Robot(Protocol):
    """A robot arm that takes one joint command per control cycle (``step``).

    Implementations validate every command (finite, within the joint position limits, and a
    per-cycle change within the speed limits) and raise typed errors instead of moving.
    """

    #: The kinematic and dynamic model the backend was built with.
    model: RobotModel
    #: Control period [s]: 1 ms on the twin; on a real iiwa over KST the shortest cycle the link
    #: sustains (one DirectServo round trip, 4 ms or more).
    period: float

    def time(self) -> float:
        """Robot time [s] (simulated time on the twin, controller time on the real robot)."""

    def joint_positions(self) -> np.ndarray:
        """Measured joint positions (n,) [rad]."""

    def joint_velocities(self) -> np.ndarray:
        """Measured joint velocities (n,) [rad/s]."""

    def measured_torques(self) -> np.ndarray:
        """Measured joint torques (n,) [N m]."""

    def external_torques(self) -> np.ndarray:
        """Joint torques the environment applies to the robot (n,) [N m] (``J^T F`` for a force F at a point),
        estimated from the joint torque sensors and the dynamic model as the controller does."""

    def flange_wrench(self) -> np.ndarray:
        """Force (3,) [N] and torque (3,) [N m] that the flange exerts on the tool, flange frame, (6,)."""

    def command_joint_positions(self, q) -> None:
        """Joint position target (n,) [rad] for the next control cycle."""

    def command_joint_velocities(self, qd) -> None:
        """Joint velocity command (n,) [rad/s], integrated into position targets each cycle."""

    def set_digital_output(self, index: int, value: bool) -> None:
        """Set one digital output of the media flange / controller."""

    def step(self) -> None:
        """Advance one control cycle (blocking until the next cycle on a real-time backend)."""
