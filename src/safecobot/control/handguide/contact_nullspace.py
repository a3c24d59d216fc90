"""Precision hand-guiding with null-space navigation of in-contact obstacles (thesis sec. 4.2).

The joint torque sensors see everything that pushes on the robot: ``tau_ex`` (eq. 4.25, the
backend's external-torque estimate ``Robot.external_torques()``). Taking away what the flange F/T
sensor explains, the rest is the contact with an obstacle:

* (4.26) ``tau_ws = J_ws^T [0 0 -w_s 0 0 0]^T``: weight of the sensor and its adaptor flange (mass
  between the robot flange and the measurement frame, if the robot's model does not carry it);
* (4.27) ``tau_fs = J_s^T [R_b_s f_fs; R_b_s m_fs]``: the wrench on the sensor (hand-guiding plus
  tool weight and inertia) acting at the sensor origin;
* (4.28) ``tau_c = tau_ex - tau_fs - tau_ws``.

Backends whose external-torque estimate already contains a payload in the dynamic model (the twin
with a :class:`~safecobot.sim.ToolLoad`; an iiwa with load data of the tool) do not report that
payload's weight in ``tau_ex`` although the F/T sensor still weighs it; ``modeled_payload_*`` adds it
back, ``+ J_P^T [0 0 -m_P g 0 0 0]^T``, so ``tau_c`` is the contact alone.

The contact controller (eq. 4.29) ``qd_n = N K tau_c`` (N = I - J^+ J at the TCP) moves the arm in
the null space of the EEF task, in the direction the obstacle pushes; it is added to the hand-guiding
motion (eq. 4.30) through the initial value of Alg. 4.1 (eq. 4.31),
``q_ini = q_f + integral qd_n dt``, so the EEF path stays precise while the arm slides on the obstacle.

Additions to the thesis (documented, configurable): a first-order filter and a dead zone on tau_c against
torque-estimation noise, a cap on |qd_n|, and the joint-limit factors of eq. 4.22 applied to qd_n (a null-space motion
must not drive a joint into its limit either).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ... import _settings
from ..._checks import finite_array, finite_joint_vector
from ..._kernel_call import FLOAT, OUT1, OUT2, PACKED, VEC, Kernel
from ...errors import ConfigurationError, InputShapeError, InputTypeError, NonFiniteError
from ...kinematics import jacobian, link_frames, null_space_projector
from ...robots.model import RobotModel
from . import _kernels as KER
from .precise import HandGuidingInfo, PreciseHandGuiding
from .wrench import GRAVITY, sensor_reading_from_flange_wrench

_Z = np.array([0.0, 0.0, 1.0])
# P, tcp, q, seed, reading, R_n_s, p_n_s, tau_ex, sensor m g, sensor COM, payload m g, payload COM, K,
# deadband, qd_n_max, lo, hi, zone, rcond, smoothing, tau_f (state), tau_c, tau_fs, qd_n
_CONTACT = Kernel(
    KER.contact_kernel,
    PACKED,
    PACKED,
    VEC,
    VEC,
    OUT1,
    OUT2,
    OUT1,
    OUT1,
    FLOAT,
    OUT1,
    FLOAT,
    OUT1,
    OUT1,
    FLOAT,
    FLOAT,
    OUT1,
    OUT1,
    FLOAT,
    FLOAT,
    FLOAT,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
)


def _point_jacobian(model: RobotModel, q: np.ndarray, point_n: np.ndarray) -> np.ndarray:
    return jacobian(model, q, link=model.n, point=point_n)


def _model_and_q(model: object, q: object) -> tuple[RobotModel, np.ndarray]:
    if not isinstance(model, RobotModel):
        raise InputTypeError(f"model must be a RobotModel, got {type(model).__name__}")
    return model, finite_joint_vector(q, model.n, "q")


def sensor_weight_torques(model: RobotModel, q, mass: float, com_n, gravity: float = GRAVITY) -> np.ndarray:
    """``tau_ws`` (n,) [N m] of eq. 4.26: weight ``mass`` [kg] at ``com_n`` (frame n) [m], as an external force."""
    model, q = _model_and_q(model, q)
    com = finite_array(com_n, (3,), "com_n")
    if mass == 0.0:
        return np.zeros(model.n)
    J = _point_jacobian(model, q, com)
    return J[:3].T @ (-float(mass) * float(gravity) * _Z)


def ft_wrench_torques(model: RobotModel, q, reading, R_n_s, p_n_s) -> np.ndarray:
    """``tau_fs`` (n,) [N m] of eq. 4.27.

    Parameters
    ----------
    reading : array_like, shape (6,)
        Wrench on the sensor (the thesis' convention: ``-Robot.flange_wrench()``), sensor frame.
    R_n_s, p_n_s : array_like
        Sensor measurement frame in frame n: rotation (3, 3) and origin (3,) [m].
    """
    model, q = _model_and_q(model, q)
    u = finite_array(reading, (6,), "reading")
    J = _point_jacobian(model, q, finite_array(p_n_s, (3,), "p_n_s"))
    R_b_s = link_frames(model, q)[-1, :3, :3] @ finite_array(R_n_s, (3, 3), "R_n_s")
    return J[:3].T @ (R_b_s @ u[:3]) + J[3:].T @ (R_b_s @ u[3:])


def null_space_velocity(model: RobotModel, q, tau_c, gain) -> np.ndarray:
    """``qd_n = N K tau_c`` (n,) [rad/s] (eq. 4.29) with N the TCP task's null-space projector.

    ``gain`` is the diagonal of K, one value or (n,) [rad/(s N m)].
    """
    model, q = _model_and_q(model, q)
    J = jacobian(model, q)
    g = finite_array(np.broadcast_to(np.asarray(gain, dtype=float), (model.n,)), (model.n,), "gain")
    return null_space_projector(J) @ (g * finite_array(tau_c, (model.n,), "tau_c"))


@dataclass(frozen=True)
class ContactConfig:
    """Parameters of :class:`ContactHandGuiding`.

    Attributes
    ----------
    gain : tuple of float
        Diagonal of K [rad/(s N m)] (one value is used for every joint).
    deadband : float
        Dead zone on the norm of tau_c [N m] (torque-estimation noise must not drift the arm).
    qd_n_max : float
        Cap on |qd_n| [rad/s].
    sensor_mass, sensor_com_n : float, tuple
        Sensor + adaptor the backend's model does not carry (eq. 4.26) [kg], COM in frame n [m].
    modeled_payload_mass, modeled_payload_com_tcp : float, tuple
        Payload the backend's external-torque estimate already models [kg], COM in the TCP frame [m].
    max_sensor_age : float
        A torque reading older than this [s] turns the null-space motion off (hand-guiding goes on).
    filter_time : float
        Time constant [s] of a first-order filter on tau_c before the dead zone (0: none).
    """

    gain: tuple[float, ...] = (0.08,)
    deadband: float = 0.5
    qd_n_max: float = 0.4
    sensor_mass: float = 0.0
    sensor_com_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    modeled_payload_mass: float = 0.0
    modeled_payload_com_tcp: tuple[float, float, float] = (0.0, 0.0, 0.0)
    max_sensor_age: float = 0.02
    filter_time: float = 0.01

    def __post_init__(self) -> None:
        own = "ContactConfig."
        _settings.number(own + "filter_time", self.filter_time, low=0.0)
        g = _settings.array(own + "gain", self.gain, (None,))
        if g.size == 0 or (g < 0).any():
            raise ConfigurationError(f"{own}gain must be a non-empty tuple of values >= 0, got {self.gain}")
        for name in ("deadband", "sensor_mass", "modeled_payload_mass"):
            _settings.number(own + name, getattr(self, name), low=0.0)
        _settings.number(own + "qd_n_max", self.qd_n_max, low=0.0, low_open=True)
        _settings.number(own + "max_sensor_age", self.max_sensor_age, low=0.0, low_open=True, allow_inf=True)
        _settings.array(own + "sensor_com_n", self.sensor_com_n, (3,))
        _settings.array(own + "modeled_payload_com_tcp", self.modeled_payload_com_tcp, (3,))


@dataclass
class ContactInfo:
    """One :meth:`ContactHandGuiding.step` (joint vectors (n,))."""

    hand: HandGuidingInfo
    tau_c: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: eq. 4.28 [N m]
    tau_fs: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: eq. 4.27 [N m]
    qd_n: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: eq. 4.29 after dead zone, cap, limits [rad/s]
    in_contact: bool = False  #: |tau_c| above the dead zone
    torques_stale: bool = False


class ContactHandGuiding:
    """Precision hand-guiding (sec. 4.1) whose redundancy yields to in-contact obstacles (sec. 4.2).

    Parameters
    ----------
    guide : PreciseHandGuiding
        The EEF controller; its tool gives the sensor frame (sensor = flange of ``HandGuidingTool.at_flange``).
    config : ContactConfig
    """

    def __init__(self, guide: PreciseHandGuiding, config: ContactConfig = ContactConfig()) -> None:
        if not isinstance(guide, PreciseHandGuiding):
            raise InputTypeError(f"guide must be a PreciseHandGuiding, got {type(guide).__name__}")
        if not isinstance(config, ContactConfig):
            raise InputTypeError(f"config must be a ContactConfig, got {type(config).__name__}")
        self.guide, self.config = guide, config
        m = guide.model
        self.model = m
        # sensor frame in frame n: the EEF (TCP) frame composed with the tool's sensor mounting
        T_n_e = np.asarray(m.tcp_offset, float)
        tool = guide.tool
        self._R_n_s = T_n_e[:3, :3] @ tool.R_e_s  # R_n_s = R_n_e R_e_s
        # p_n_s: origin of s in n = p_n_e - R_n_s p_e_s (p_e_s: the handle in the sensor frame)
        self._p_n_s = T_n_e[:3, 3] - self._R_n_s @ tool.p_e_s
        g = np.asarray(config.gain, float)
        self._K = np.concatenate([g, np.full(max(0, m.n - g.size), g[-1])])[: m.n]
        self._payload_com_n = T_n_e[:3, :3] @ np.asarray(config.modeled_payload_com_tcp, float) + T_n_e[:3, 3]
        self._sensor_com = np.ascontiguousarray(config.sensor_com_n, dtype=float)
        self._R_n_s = np.ascontiguousarray(self._R_n_s)
        self._p_n_s = np.ascontiguousarray(self._p_n_s)
        self._payload_com_n = np.ascontiguousarray(self._payload_com_n)
        self._reading = np.empty(6)
        self._tau_c, self._tau_fs, self._qd_n = np.zeros(m.n), np.zeros(m.n), np.zeros(m.n)
        self._tau_f = np.zeros(m.n)
        dt = guide.config.dt
        self._smoothing = 1.0 if config.filter_time == 0.0 else dt / (config.filter_time + dt)
        self.info = ContactInfo(hand=guide.info)

    def reset(self, q) -> None:
        self.guide.reset(q)
        self._tau_f[:] = 0.0

    def contact_torques(self, q, wrench, tau_ex) -> tuple[np.ndarray, np.ndarray]:
        """``(tau_c, tau_fs)`` (n,) [N m] (eqs. 4.26-4.28) in plain numpy.

        From the measured q (n,) [rad], ``Robot.flange_wrench()`` (6,) and ``tau_ex`` (n,) [N m].
        """
        cfg, m = self.config, self.model
        reading = sensor_reading_from_flange_wrench(wrench)
        tau_fs = ft_wrench_torques(m, q, reading, self._R_n_s, self._p_n_s)
        tau_ws = sensor_weight_torques(m, q, cfg.sensor_mass, cfg.sensor_com_n, self.guide.tool.gravity)
        tau_p = sensor_weight_torques(m, q, cfg.modeled_payload_mass, self._payload_com_n, self.guide.tool.gravity)
        return finite_array(tau_ex, (m.n,), "tau_ex") - tau_fs - tau_ws + tau_p, tau_fs

    def step(
        self,
        q,
        wrench,
        tau_ex,
        *,
        t: float | None = None,
        wrench_time: float | None = None,
        tau_time: float | None = None,
    ) -> tuple[np.ndarray, ContactInfo]:
        """One cycle: joint positions to stream (n,) [rad] and a :class:`ContactInfo`.

        Parameters
        ----------
        q : array_like, shape (n,)
            Measured joint positions [rad].
        wrench : array_like, shape (6,)
            ``Robot.flange_wrench()`` [N, N m].
        tau_ex : array_like, shape (n,)
            ``Robot.external_torques()`` [N m].
        t, wrench_time, tau_time : float, optional
            Now and the times of the readings [s]: a stale wrench holds the robot, stale torques turn
            the null-space motion off.
        """
        cfg, m = self.config, self.model
        q = finite_joint_vector(q, m.n, "q")
        tau_ex = np.ascontiguousarray(tau_ex, dtype=float)
        if tau_ex.shape != (m.n,):
            raise InputShapeError(f"tau_ex must have shape ({m.n},) for this {m.n}-joint model, got {tau_ex.shape}")
        if not math.isfinite(float(np.abs(tau_ex).sum())):
            raise NonFiniteError(f"tau_ex holds NaN or infinite values: {tau_ex.tolist()}")
        w = PreciseHandGuiding._wrench(wrench)
        stale = t is not None and tau_time is not None and t - tau_time > cfg.max_sensor_age
        g = self.guide
        seed = g._command_or_reset(q)
        if g.config.seed == "feedback" or np.max(np.abs(q - seed)) > g.config.track_tolerance:
            seed = q
        np.negative(w, out=self._reading)
        gr = g.tool.gravity
        hit = _CONTACT.entry(
            m.packed,
            m.tcp_offset,
            q,
            seed,
            self._reading,
            self._R_n_s,
            self._p_n_s,
            tau_ex,
            cfg.sensor_mass * gr,
            self._sensor_com,
            cfg.modeled_payload_mass * gr,
            self._payload_com_n,
            self._K,
            cfg.deadband,
            cfg.qd_n_max,
            g._lo,
            g._hi,
            g.config.limit_zone,
            g.config.rcond,
            self._smoothing,
            self._tau_f,
            self._tau_c,
            self._tau_fs,
            self._qd_n,
        )
        in_contact = bool(hit) and not stale
        q_ini = seed + self._qd_n * g.config.dt if in_contact else None  # eq. 4.31
        q_goal, hand = g._step(q, w, t, wrench_time, q_ini)  # eq. 4.30 via Alg. 4.1
        self.info = ContactInfo(
            hand=hand,
            tau_c=self._tau_c.copy(),
            tau_fs=self._tau_fs.copy(),
            qd_n=self._qd_n.copy() if in_contact else np.zeros(m.n),
            in_contact=in_contact,
            torques_stale=stale,
        )
        return q_goal, self.info


__all__ = [
    "sensor_weight_torques",
    "ft_wrench_torques",
    "null_space_velocity",
    "ContactConfig",
    "ContactInfo",
    "ContactHandGuiding",
]
