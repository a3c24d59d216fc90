"""Joint-level hand-guiding baseline: a gravity-compensated admittance on the external joint torques.

This is how off-the-shelf hand guiding behaves (KUKA's ``handGuiding()`` motion): the robot
compensates its own weight and yields to the torques the operator's push produces at every joint,
``M_v qdd + D qd = dz(tau_ext)`` (per joint, ``dz`` a dead zone against estimation noise). Nothing
keeps the EEF on a line or its orientation fixed: off-axis forces, grip moments and tremor all move
the joints, and the EEF velocity ``J D^-1 J^T F`` is in general not parallel to the force F. The
result is integrated into joint positions for a position-streamed robot, slowed down over the last
``limit_zone`` before each joint limit (:func:`safecobot.control.limits.joint_velocity_bounds`) and
capped at ``qd_max``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ... import _settings
from ..._checks import finite_joint_vector
from ...errors import ConfigurationError, InputShapeError, InputTypeError, NonFiniteError
from ...robots.model import RobotModel
from ..limits import joint_velocity_bounds


@dataclass(frozen=True)
class JointAdmittanceConfig:
    """Parameters of :class:`JointAdmittanceHandGuiding`.

    Attributes
    ----------
    dt : float
        Control period [s].
    damping : tuple of float
        Virtual joint damping D [N m s/rad] per joint (7 values for the iiwa; a shorter tuple is
        repeated with its last value).
    time_constant : float
        ``M_v / D`` [s]: how fast the joint speed follows the torque.
    deadband : float
        Dead zone on |tau_ext| [N m].
    limit_zone : float
        Slow-down zone before each joint limit [rad].
    speed_margin : float
        Fraction of qd_max usable.
    max_sensor_age : float
        A torque reading older than this [s] is stale: the robot holds.
    """

    dt: float = 0.001
    damping: tuple[float, ...] = (80.0, 80.0, 50.0, 50.0, 15.0, 15.0, 8.0)
    time_constant: float = 0.05
    deadband: float = 0.3
    limit_zone: float = math.radians(10.0)
    speed_margin: float = 0.9
    max_sensor_age: float = 0.02

    def __post_init__(self) -> None:
        own = "JointAdmittanceConfig."
        for name in ("dt", "time_constant", "limit_zone"):
            _settings.number(own + name, getattr(self, name), low=0.0, low_open=True)
        _settings.number(own + "max_sensor_age", self.max_sensor_age, low=0.0, low_open=True, allow_inf=True)
        _settings.number(own + "deadband", self.deadband, low=0.0)
        d = _settings.array(own + "damping", self.damping, (None,))
        if d.size == 0 or not (d > 0).all():
            raise ConfigurationError(
                f"{own}damping must be a non-empty tuple of values > 0 N m s/rad, got {self.damping}"
            )
        _settings.number(own + "speed_margin", self.speed_margin, low=0.0, high=1.0, low_open=True)


@dataclass
class AdmittanceInfo:
    qd: np.ndarray  #: joint velocity commanded [rad/s]
    tau_in: np.ndarray  #: torque after the dead zone [N m]
    limited: bool  #: a joint was slowed by a limit or the speed cap
    stale: bool  #: the reading was too old: the robot holds


class JointAdmittanceHandGuiding:
    """Joint-space admittance streaming joint positions (the comparison baseline of sec. 4.1.10.3)."""

    def __init__(self, model: RobotModel, config: JointAdmittanceConfig = JointAdmittanceConfig()) -> None:
        if not isinstance(model, RobotModel):
            raise InputTypeError(f"model must be a RobotModel, got {type(model).__name__}")
        if not isinstance(config, JointAdmittanceConfig):
            raise InputTypeError(f"config must be a JointAdmittanceConfig, got {type(config).__name__}")
        self.model, self.config = model, config
        n = model.n
        d = np.asarray(config.damping, dtype=float)
        self._D = np.concatenate([d, np.full(max(0, n - d.size), d[-1])])[:n]
        self._a = config.dt / config.time_constant
        self._qd = np.zeros(n)
        self._q_cmd: np.ndarray | None = None
        self._qd_max = np.asarray(model.qd_max, float) * config.speed_margin

    def reset(self, q) -> None:
        """Synchronise to the robot at joint positions q (n,) [rad]: command = q, joint speed 0."""
        self._sync(finite_joint_vector(q, self.model.n, "q"))

    def _sync(self, q: np.ndarray) -> np.ndarray:
        cmd = self._q_cmd = q.copy()
        self._qd[:] = 0.0
        return cmd

    def step(
        self, q, tau_ext, *, t: float | None = None, tau_time: float | None = None
    ) -> tuple[np.ndarray, AdmittanceInfo]:
        """Joint positions to stream (n,) [rad] from the measured q and the external torques (n,) [N m]."""
        cfg, n = self.config, self.model.n
        q = finite_joint_vector(q, n, "q")
        tau = np.asarray(tau_ext, dtype=float)
        if tau.shape != (n,):
            raise InputShapeError(f"tau_ext must have shape ({n},) for this {n}-joint model, got {tau.shape}")
        if not np.isfinite(tau).all():
            raise NonFiniteError(f"tau_ext holds NaN or infinite values: {tau.tolist()}")
        q_cmd = self._sync(q) if self._q_cmd is None else self._q_cmd
        if t is not None and tau_time is not None and t - tau_time > cfg.max_sensor_age:
            self._qd[:] = 0.0
            return q_cmd.copy(), AdmittanceInfo(np.zeros(n), np.zeros(n), False, True)
        tau_in = np.sign(tau) * np.maximum(np.abs(tau) - cfg.deadband, 0.0)
        self._qd += self._a * (tau_in / self._D - self._qd)  # M_v qdd + D qd = tau (explicit Euler)
        qd = self._qd.copy()
        big = np.abs(qd) > self._qd_max
        limited = bool(big.any())
        if limited:
            qd *= float(np.min(self._qd_max[big] / np.abs(qd[big])))
        lo, hi = joint_velocity_bounds(
            q_cmd,
            self.model.q_min,
            self.model.q_max,
            self._qd_max,
            max(cfg.limit_zone, 2.0 * float(self._qd_max.max()) * cfg.dt),
        )
        clipped = np.clip(qd, lo, hi)
        limited |= bool((clipped != qd).any())
        self._qd[:] = clipped
        q_cmd = self._q_cmd = np.clip(q_cmd + clipped * cfg.dt, self.model.q_min, self.model.q_max)
        return q_cmd.copy(), AdmittanceInfo(clipped, tau_in, limited, False)


__all__ = ["JointAdmittanceConfig", "JointAdmittanceHandGuiding", "AdmittanceInfo"]
