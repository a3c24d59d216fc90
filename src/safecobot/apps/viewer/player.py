"""Play a taught :class:`~safecobot.control.program.Program` through the Robot protocol only.

The player uses nothing but :class:`safecobot.robots.Robot` (joint positions, position
targets, digital outputs, ``step``) and :mod:`safecobot.kinematics`, so the same program plays on
the twin and, through :class:`safecobot.interfaces.kst.KstClient`, on a real iiwa.

Each :class:`MoveStep` becomes a joint target from :func:`safecobot.kinematics.inverse` (seeded
with the joints taught with the pose, so the redundant arm keeps its taught elbow), reached on a
quintic (minimum-jerk) joint path whose duration keeps every joint below
``speed_fraction * qd_max``; the robot then rests ``settle`` seconds. A :class:`GripperStep` sets
its digital output (on = closed) and waits ``gripper_dwell`` seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ... import kinematics
from ...control.program import MoveStep, Program
from ...errors import ConfigurationError, ConvergenceError, InputTypeError, InputValueError, UnreachablePoseError

#: Peak speed of the quintic s(u) = 10u^3 - 15u^4 + 6u^5 relative to the mean speed.
QUINTIC_PEAK = 1.875


@dataclass(frozen=True)
class PlayerConfig:
    """Playback settings: speed as a fraction of ``model.qd_max`` (0, 1], rests [s], IK tolerances [m, rad]."""

    speed_fraction: float = 0.25
    settle: float = 0.5
    gripper_dwell: float = 0.3
    min_duration: float = 0.2
    position_tolerance: float = 1e-6
    orientation_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_fraction) and 0.0 < self.speed_fraction <= 1.0):
            raise ConfigurationError(f"speed_fraction must lie in (0, 1], got {self.speed_fraction}")
        for name in ("settle", "gripper_dwell", "min_duration"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigurationError(f"{name} must be a finite time >= 0 s, got {v}")
        for name in ("position_tolerance", "orientation_tolerance"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigurationError(f"{name} must be a finite tolerance > 0 (m or rad), got {v}")


def quintic(q0: np.ndarray, q1: np.ndarray, duration: float, t: float) -> np.ndarray:
    """Minimum-jerk interpolation from q0 to q1 over ``duration`` [s], at time t (clamped to [0, duration])."""
    u = 1.0 if duration <= 0.0 else min(max(t / duration, 0.0), 1.0)
    s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
    return q0 + s * (q1 - q0)


def move_duration(q0: np.ndarray, q1: np.ndarray, qd_limit: np.ndarray, period: float, min_duration: float) -> float:
    """Shortest quintic duration [s] (a whole number of periods) with every |qdot_i| <= qd_limit_i."""
    t = float(np.max(QUINTIC_PEAK * np.abs(q1 - q0) / qd_limit))
    t = max(t, min_duration)
    return math.ceil(t / period - 1e-9) * period


def joint_target(model, step: MoveStep, config: PlayerConfig = PlayerConfig()) -> np.ndarray:
    """Joint positions (n,) [rad] that put the TCP at ``step``'s pose (IK seeded with the taught joints)."""
    try:
        res = kinematics.inverse(
            model,
            step.pose(),
            np.array(step.q),
            position_tolerance=config.position_tolerance,
            orientation_tolerance=config.orientation_tolerance,
        )
    except ConvergenceError as exc:
        raise UnreachablePoseError(
            f"step {step.name or '(unnamed)'} at position {step.position} m: {exc}", exc.result
        ) from None
    if not res.success:
        raise UnreachablePoseError(
            f"step {step.name or '(unnamed)'}: no joint solution within the limits for position {step.position} m "
            f"(residual {res.position_error:.3g} m, {res.orientation_error:.3g} rad)",
            res,
        )
    return res.q


class ProgramPlayer:
    """Plays ``program`` on ``robot`` (any Robot-protocol backend), one control cycle per :meth:`tick`.

    Every joint target is checked before the robot moves: an unreachable pose raises
    :class:`~safecobot.errors.UnreachablePoseError` from the constructor, not half-way through.

    Attributes
    ----------
    index : int
        The step being played (``len(program.steps)`` when done).
    targets : list of ndarray or None
        Joint target of each step (None for gripper steps).
    reached : list of ndarray
        TCP poses (4, 4) measured at the end of each move step.
    """

    def __init__(self, robot, program: Program, config: PlayerConfig = PlayerConfig()) -> None:
        if not isinstance(program, Program):
            raise InputTypeError(f"program must be a Program, got {type(program).__name__}")
        model = robot.model
        if program.n != model.n:
            raise InputValueError(f"the program is for {program.n} joints, the robot has {model.n}")
        self.robot, self.program, self.config = robot, program, config
        self.model = model
        self.targets = [joint_target(model, s, config) if isinstance(s, MoveStep) else None for s in program.steps]
        self._qd_limit = config.speed_fraction * np.asarray(model.qd_max, dtype=float)
        self.index = 0
        self.reached: list[np.ndarray] = []
        self._q_cmd = np.array(robot.joint_positions(), dtype=float)
        self._begin_step()

    @property
    def done(self) -> bool:
        return self.index >= len(self.program.steps)

    @property
    def step_name(self) -> str:
        if self.done:
            return "done"
        s = self.program.steps[self.index]
        if isinstance(s, MoveStep):
            return f"move {s.name}".strip()
        return "gripper open" if s.open else "gripper close"

    def _begin_step(self) -> None:
        self._t = 0.0
        if self.done:
            return
        step = self.program.steps[self.index]
        period = float(self.robot.period)
        if isinstance(step, MoveStep):
            target = self.targets[self.index]
            assert target is not None  # every move step has its joint target (checked in __init__)
            self._q0 = self._q_cmd.copy()
            self._q1: np.ndarray = target
            self._move_t = move_duration(self._q0, self._q1, self._qd_limit, period, self.config.min_duration)
            self._total = self._move_t + self.config.settle
        else:
            self.robot.set_digital_output(step.output, not step.open)
            self._total = self.config.gripper_dwell

    def tick(self) -> bool:
        """One control cycle: command, ``robot.step()``; returns False once the program has finished."""
        if self.done:
            return False
        step = self.program.steps[self.index]
        period = float(self.robot.period)
        self._t += period
        if isinstance(step, MoveStep):
            self._q_cmd = quintic(self._q0, self._q1, self._move_t, self._t)
        self.robot.command_joint_positions(self._q_cmd)
        self.robot.step()
        if self._t >= self._total - 1e-12:
            if isinstance(step, MoveStep):
                self.reached.append(kinematics.tcp_pose(self.model, self.robot.joint_positions()))
            self.index += 1
            self._begin_step()
        return not self.done

    def run(self, max_cycles: int | None = None) -> None:
        """Play to the end (at most ``max_cycles`` cycles)."""
        k = 0
        while self.tick():
            k += 1
            if max_cycles is not None and k >= max_cycles:
                break


__all__ = ["PlayerConfig", "ProgramPlayer", "quintic", "move_duration", "joint_target", "QUINTIC_PEAK"]
