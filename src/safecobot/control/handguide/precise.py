"""Precision hand-guiding at the end-effector (thesis sec. 4.1): the controller of Alg. 4.1.

Every control cycle :meth:`PreciseHandGuiding.step`

1. turns the F/T reading into the operator's force and moment at the handle, tool weight removed
   (eqs. 4.1-4.10, :mod:`.wrench`);
2. keeps or (only at rest) picks the motion group and the linear axis (Tables 4.1-4.2, eqs. 4.4,
   4.10, 4.21, :mod:`.motion_groups`);
3. maps the command to an EEF velocity with Coulomb/viscous friction (eqs. 4.15-4.17, :mod:`.mapping`);
4. solves Alg. 4.1 (SVD pseudo-inverse, eqs. 4.18-4.20) for the joint goal of
   ``x_g = x_ref + xdot dt``; if the joint-limit factor ``alpha_min`` (eqs. 4.22-4.23) at that
   solution is below 1, the solution is discarded and Alg. 4.1 is solved again for ``alpha_min xdot``
   (sec. 4.1.9): pushing towards a limit gets harder and stops at the limit, with
   :attr:`HandGuidingInfo.limit_warning` set (the thesis' yellow light);
5. returns joint positions to stream to the robot's position servo.

**Seed of Alg. 4.1.** The thesis seeds Alg. 4.1 with the measured joint positions (``seed="feedback"``).
On a position servo that damps towards zero velocity (the twin's PD servo; a real servo without
velocity feed-forward), re-seeding from the measurement every cycle re-bases the goal on the lagging
robot, so the robot moves at a fraction ``kp dt / kv`` of the commanded speed. The default
``seed="command"`` therefore integrates from the controller's own last command and reference pose
(``x_ref`` is the last goal, so the commanded EEF path is exact to ``eps``), and uses the
measurement to check tracking: if the robot is further than ``track_tolerance`` from the command (it
was moved by something else, or the servo faulted) the controller re-synchronises to it.

Pure computation: no sockets, threads or MuJoCo; the backend is any
:class:`~safecobot.robots.Robot`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ... import _settings
from ..._checks import finite_joint_vector
from ..._kernel_call import (
    CONST_VEC,
    FLOAT,
    HELD_LIMIT,
    HELD_SPEED,
    INT,
    NOT_CONVERGED,
    OUT1,
    OUT2,
    PACKED,
    VEC,
    Kernel,
    raise_for_status,
)
from ...errors import (
    ConfigurationError,
    InputShapeError,
    InputTypeError,
    InputValueError,
    JointLimitError,
    NonFiniteError,
)
from ...kinematics import tcp_pose
from . import _kernels as K
from .motion_groups import LINEAR, REST, ROLL, TILT, MotionGroupSelector, force_command, force_command_eef
from .wrench import HandGuidingTool

# P, tcp, seed, q_prev, T_ref, xdot, dt, eps_p, eps_o, max_iter, rcond, lo, hi, zone, step_max, q_min, q_max,
# q_out, T_goal, factors, res
_GUIDE = Kernel(
    K.guide_kernel,
    PACKED,
    PACKED,
    VEC,
    OUT1,
    OUT2,
    OUT1,
    FLOAT,
    FLOAT,
    FLOAT,
    INT,
    FLOAT,
    OUT1,
    OUT1,
    FLOAT,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    OUT2,
    OUT1,
    OUT1,
)
# reading u (6,), R_b_e, the tool's R_e_s, p_e_s, com_s (read-only constants), m g, out (5, 3)
_WRENCH = Kernel(K.hand_wrench_kernel, OUT1, OUT2, PACKED, CONST_VEC, CONST_VEC, FLOAT, OUT2)
#: Statuses of _GUIDE that refuse the step (the robot holds) instead of raising.
_HOLD = frozenset({NOT_CONVERGED, HELD_SPEED, HELD_LIMIT})

FRAMES = ("base", "eef")
_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False
SEEDS = ("command", "feedback")


@dataclass(frozen=True)
class PreciseHandGuidingConfig:
    """Parameters of :class:`PreciseHandGuiding` (SI units).

    Attributes
    ----------
    dt : float
        Control period [s] (the thesis' Delta t; 1 ms on the twin).
    f_threshold, b : float
        Coulomb threshold |f_r| [N] and motion constant b' [N s/m] of eq. 4.15 (8.1 N as in the
        author's KUKA application; b' = 120 N s/m gives 0.1 m/s at 20 N).
    m_xy_threshold, m_z_threshold, beta : float
        Thresholds |tau_r| of the tilt and roll groups [N m] (0.6 and 0.45 as in the author's
        application) and beta' [N m s/rad] of eq. 4.16.
    v_max, w_max : float
        Caps of the EEF speed [m/s] and angular speed [rad/s] (not in the thesis; 0.25 m/s is the
        reduced-speed limit of ISO 10218 / KUKA T1).
    eps_p, eps_o : float
        Acceptable Cartesian errors of Alg. 4.1 [m], [rad].
    max_iterations : int
        Iteration cap of Alg. 4.1; without convergence the robot holds (flagged).
    rcond : float
        Relative singular-value cut-off of the pseudo-inverse (eq. 4.20).
    limit_zone : float
        Delta q of eq. 4.22 [rad].
    limit_margin : float
        The scaling treats ``[q_min + margin, q_max - margin]`` as the limits, so a streamed target
        never touches the hard limit [rad].
    speed_margin : float
        Fraction of ``qd_max`` a joint may use per cycle; faster solutions are solved again slower.
    frame : str
        ``"base"`` (Table 4.1) or ``"eef"`` (Table 4.2, eq. 4.21) reference of the linear group.
    seed : str
        ``"command"`` or ``"feedback"`` (see the module docstring).
    track_tolerance : float
        Largest |q_measured - q_command| [rad] before re-synchronising (``seed="command"``).
    max_sensor_age : float
        A reading older than this [s] is stale: the robot holds.
    """

    dt: float = 0.001
    f_threshold: float = 8.1
    b: float = 120.0
    m_xy_threshold: float = 0.6
    m_z_threshold: float = 0.45
    beta: float = 2.5
    v_max: float = 0.25
    w_max: float = 0.5
    eps_p: float = 1e-8
    eps_o: float = 1e-8
    max_iterations: int = 20
    rcond: float = 1e-8
    limit_zone: float = math.radians(10.0)
    limit_margin: float = math.radians(0.5)
    speed_margin: float = 0.9
    frame: str = "base"
    seed: str = "command"
    track_tolerance: float = 0.05
    max_sensor_age: float = 0.02

    def __post_init__(self) -> None:
        own = "PreciseHandGuidingConfig."
        for name in ("dt", "b", "beta", "eps_p", "eps_o", "limit_zone", "track_tolerance"):
            _settings.number(own + name, getattr(self, name), low=0.0, low_open=True)
        for name in ("v_max", "w_max", "max_sensor_age"):  # inf switches the cap or the staleness test off
            _settings.number(own + name, getattr(self, name), low=0.0, low_open=True, allow_inf=True)
        for name in ("f_threshold", "m_xy_threshold", "m_z_threshold", "rcond", "limit_margin"):
            _settings.number(own + name, getattr(self, name), low=0.0)
        _settings.number(own + "speed_margin", self.speed_margin, low=0.0, high=1.0, low_open=True)
        _settings.integer(own + "max_iterations", self.max_iterations, low=1)
        _settings.choice(own + "frame", self.frame, FRAMES)
        _settings.choice(own + "seed", self.seed, SEEDS)


@dataclass
class HandGuidingInfo:
    """What one :meth:`PreciseHandGuiding.step` did (base frame unless named otherwise)."""

    group: int = REST  #: 0 rest, 1 linear, 2 tilt, 3 roll
    axis: int = -1  #: locked linear axis 0/1/2 (-1 none)
    frame: str = "base"  #: reference of the linear group
    f_b: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: hand-guiding force [N]
    m_e: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: hand-guiding moment, EEF frame [N m]
    f_cmd: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: eq. 4.4 / 4.21 [N]
    m_cmd: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: eq. 4.10 [N m]
    xdot: np.ndarray = field(default_factory=lambda: np.zeros(6))  #: eq. 4.17, before scaling [m/s, rad/s]
    alpha: float = 1.0  #: alpha_min applied (joint limits and speed)
    alpha_limits: float = 1.0  #: alpha_min of eq. 4.23 at the first solution
    alpha_factors: np.ndarray = field(default_factory=lambda: np.ones(0))  #: alpha_i (eq. 4.22)
    limit_warning: bool = False  #: alpha_min < 1: a joint is near the limit it is pushed towards
    speed_limited: bool = False  #: a joint would have exceeded speed_margin * qd_max
    iterations: int = 0  #: Alg. 4.1 iterations (all solves of this cycle)
    residual: float = 0.0  #: final position error of Alg. 4.1 [m]
    converged: bool = True  #: False: Alg. 4.1 failed and the robot holds
    stale: bool = False  #: the reading was too old: the robot holds
    resynced: bool = False  #: the command was re-synchronised to the measurement
    held: bool = False  #: the solution was refused (no convergence, speed, limits): the robot holds
    moving: bool = False  #: a non-zero EEF velocity was commanded


class PreciseHandGuiding:
    """The precision hand-guiding controller (sec. 4.1), streaming joint positions.

    Parameters
    ----------
    model : RobotModel
        The robot; its TCP is the handle (EEF frame of the thesis).
    tool : HandGuidingTool
        Sensor mounting and tool weight (:meth:`HandGuidingTool.at_flange` for the usual case).
    config : PreciseHandGuidingConfig
    """

    def __init__(self, model, tool: HandGuidingTool, config: PreciseHandGuidingConfig = PreciseHandGuidingConfig()):
        if not isinstance(tool, HandGuidingTool):
            raise InputTypeError(f"tool must be a HandGuidingTool, got {type(tool).__name__}")
        if not isinstance(config, PreciseHandGuidingConfig):
            raise InputTypeError(f"config must be a PreciseHandGuidingConfig, got {type(config).__name__}")
        self.model, self.tool, self.config = model, tool, config
        n = model.n
        self._lo = np.asarray(model.q_min, float) + config.limit_margin
        self._hi = np.asarray(model.q_max, float) - config.limit_margin
        if np.any(self._lo >= self._hi):
            raise ConfigurationError(
                f"PreciseHandGuidingConfig.limit_margin {config.limit_margin} rad leaves no range of some joint of"
                f" model {model.name!r}"
            )
        self._step_max = np.asarray(model.qd_max, float) * config.dt * config.speed_margin
        self.selector = MotionGroupSelector(config.f_threshold, config.m_xy_threshold, config.m_z_threshold)
        self.frame = config.frame
        self._pending_frame: str | None = None
        self._q_cmd: np.ndarray | None = None
        self._T_ref = np.eye(4)
        self._T_goal = np.empty((4, 4))
        self._q1 = np.empty(n)
        self._res = np.empty(5)
        self._reading = np.empty(6)

        self._wrench_rows = np.empty((5, 3))
        self._q_min = np.ascontiguousarray(model.q_min, dtype=float)
        self._q_max = np.ascontiguousarray(model.q_max, dtype=float)
        self.info = HandGuidingInfo(frame=self.frame)

    # ------------------------------------------------------------------ state
    @property
    def command(self) -> np.ndarray | None:
        """Last joint command (n,) [rad] (None before the first step)."""
        return None if self._q_cmd is None else self._q_cmd.copy()

    @property
    def reference_pose(self) -> np.ndarray:
        """The EEF pose the last command reaches (4, 4), base frame."""
        return self._T_ref.copy()

    def reset(self, q) -> None:
        """Synchronise to the robot at joint positions q (n,) [rad]: command = q, reference = FK(q)."""
        self._sync(finite_joint_vector(q, self.model.n, "q"))

    def _sync(self, q: np.ndarray) -> np.ndarray:
        cmd = q.copy()
        self._q_cmd = cmd
        self._T_ref = tcp_pose(self.model, cmd)
        self.selector.reset()
        return cmd

    def _command_or_reset(self, q: np.ndarray) -> np.ndarray:
        """The last command, after synchronising to q (validated) if there is none yet."""
        return self._sync(q) if self._q_cmd is None else self._q_cmd

    def set_frame(self, frame: str) -> None:
        """Reference the linear group to ``"base"`` or ``"eef"`` (the thesis' button): applied at rest."""
        if frame not in FRAMES:
            raise InputValueError(f"frame must be one of {FRAMES}, got {frame!r}")
        if self.selector.group == REST:
            self.frame, self._pending_frame = frame, None
        else:
            self._pending_frame = frame

    # ------------------------------------------------------------------ the cycle
    def eef_velocity(self, q, wrench) -> np.ndarray:
        """Steps 1-3 only: the EEF velocity xdot (6,) commanded by a reading at q (updates the group lock)."""
        q = finite_joint_vector(q, self.model.n, "q")
        return self._velocity(q, self._wrench(wrench), np.ascontiguousarray(tcp_pose(self.model, q)[:3, :3]))

    @staticmethod
    def _wrench(wrench) -> np.ndarray:
        w = np.asarray(wrench, dtype=float)
        if w.shape != (6,):
            raise InputShapeError(f"wrench must have shape (6,) (force [N], moment [N m]), got {w.shape}")
        if not math.isfinite(float(np.abs(w).sum())):
            raise NonFiniteError(f"wrench holds NaN or infinite values (F/T sensor fault?): {w.tolist()}")
        return w

    def _velocity(self, q, wrench, R_b_e) -> np.ndarray:
        cfg, info = self.config, self.info
        tool, W = self.tool, self._wrench_rows
        np.negative(wrench, out=self._reading)  # the reading: wrench on the sensor
        _WRENCH.entry(self._reading, R_b_e, tool.R_e_s, tool.p_e_s, tool.com_s, tool.mass * tool.gravity, W)
        Wc = W.copy()
        f_e, f_b, m_e, m_xy, m_z = Wc[0], Wc[1], Wc[2], Wc[3], Wc[4]
        f_lin = f_b if self.frame == "base" else f_e
        group, axis = self.selector.select(f_lin, m_xy, m_z)
        xdot = np.zeros(6)
        f_cmd = m_cmd = _ZERO3
        cmd, thr, gain, cap, off = None, 0.0, 1.0, 1.0, 0
        if group == LINEAR:
            f_cmd = force_command(f_b, axis) if self.frame == "base" else force_command_eef(f_e, R_b_e, axis)
            cmd, thr, gain, cap, off = f_cmd, cfg.f_threshold, cfg.b, cfg.v_max, 0
        elif group == TILT:
            m_cmd = m_xy
            cmd, thr, gain, cap, off = m_cmd, cfg.m_xy_threshold, cfg.beta, cfg.w_max, 3
        elif group == ROLL:
            m_cmd = m_z
            cmd, thr, gain, cap, off = m_cmd, cfg.m_z_threshold, cfg.beta, cfg.w_max, 3
        moving = False
        if cmd is not None:  # eqs. 4.15 / 4.16 (mapping.coulomb_viscous) on scalars
            x, y, z = float(cmd[0]), float(cmd[1]), float(cmd[2])
            norm = math.sqrt(x * x + y * y + z * z)
            if norm > thr and norm > 0.0:
                k = min((norm - thr) / gain, cap) / norm
                xdot[off], xdot[off + 1], xdot[off + 2] = k * x, k * y, k * z
                moving = True
        info.group, info.axis, info.frame = group, axis, self.frame
        info.f_b, info.m_e, info.f_cmd, info.m_cmd, info.xdot, info.moving = f_b, m_e, f_cmd, m_cmd, xdot, moving
        self.selector.update(moving)
        if not moving and self._pending_frame is not None:
            self.frame, self._pending_frame = self._pending_frame, None
        return xdot

    def step(
        self, q, wrench, *, t: float | None = None, wrench_time: float | None = None, q_init=None
    ) -> tuple[np.ndarray, HandGuidingInfo]:
        """One control cycle.

        Parameters
        ----------
        q : array_like, shape (n,)
            Measured joint positions [rad].
        wrench : array_like, shape (6,)
            ``Robot.flange_wrench()``: force [N] and moment [N m] the flange exerts on the tool, in
            the sensor (flange) frame.
        t, wrench_time : float, optional
            Now and the time the reading was taken [s]; a reading older than ``max_sensor_age`` is
            stale and the robot holds.
        q_init : array_like, shape (n,), optional
            Initial value of Alg. 4.1 instead of the last command (eq. 4.31: the null-space step of
            :class:`~safecobot.control.handguide.ContactHandGuiding`). Must lie within the limits.

        Returns
        -------
        q_goal : ndarray, shape (n,)
            Joint positions to stream [rad]; within ``[q_min, q_max]`` and one cycle's speed limit
            of the previous command.
        info : HandGuidingInfo
        """
        q = finite_joint_vector(q, self.model.n, "q")
        w = self._wrench(wrench)
        if q_init is not None:
            q_init = finite_joint_vector(q_init, self.model.n, "q_init")
            bad = np.flatnonzero((q_init < self.model.q_min) | (q_init > self.model.q_max))
            if bad.size:
                j = int(bad[0])
                raise JointLimitError(
                    f"q_init[{j}] = {q_init[j]:.6g} rad lies outside joint {j + 1}'s limits"
                    f" [{self.model.q_min[j]:.6g}, {self.model.q_max[j]:.6g}] rad"
                )
        return self._step(q, w, t, wrench_time, q_init)

    def _step(self, q, w, t, wrench_time, q_init) -> tuple[np.ndarray, HandGuidingInfo]:
        """:meth:`step` on validated input (q, w finite of the right shape; q_init None or within the limits)."""
        cfg = self.config
        info = self.info = HandGuidingInfo(frame=self.frame, alpha_factors=np.ones(self.model.n))
        T_q = tcp_pose(self.model, q)
        prev = self._q_cmd
        if prev is None or cfg.seed == "feedback" or np.max(np.abs(q - prev)) > cfg.track_tolerance:
            q_prev = self._q_cmd = q.copy()
            self._T_ref = T_q.copy()
            info.resynced = prev is not None and cfg.seed == "command"
        else:
            q_prev = prev
        stale = t is not None and wrench_time is not None and (t - wrench_time) > cfg.max_sensor_age
        R_b_e = np.ascontiguousarray(T_q[:3, :3])
        if stale:
            info.stale = True
            self.selector.reset()
            return q_prev.copy(), info  # the last command: nothing new is known
        xdot = self._velocity(q, w, R_b_e)
        seed = q_prev if q_init is None else q_init
        if not info.moving and q_init is None:
            return q_prev.copy(), info
        # Alg. 4.1 with alpha = 1, then the joint-limit scaling and re-solve (sec. 4.1.9), then the speed check
        status = _GUIDE.entry(
            self.model.packed,
            self.model.tcp_offset,
            seed,
            q_prev,
            self._T_ref,
            xdot,
            cfg.dt,
            cfg.eps_p,
            cfg.eps_o,
            cfg.max_iterations,
            cfg.rcond,
            self._lo,
            self._hi,
            cfg.limit_zone,
            self._step_max,
            self._q_min,
            self._q_max,
            self._q1,
            self._T_goal,
            info.alpha_factors,
            self._res,
        )
        res = self._res
        info.iterations, info.residual, info.alpha_limits = int(res[0]), float(res[1]), float(res[2])
        info.limit_warning = res[2] < 1.0
        info.speed_limited = res[4] > 0.0
        if status in _HOLD:
            # the step is refused, the robot holds (Alg. 4.1 without convergence is flagged, not raised)
            return self._hold(q_prev, info, converged=status != NOT_CONVERGED)
        if status:
            raise_for_status(
                status,
                {"seed": seed, "xdot": xdot},
                detail="Alg. 4.1 produced non-finite joint positions (singular Jacobian?)",
            )
        info.alpha = float(res[3])
        cmd = self._q_cmd = self._q1.copy()
        self._T_ref = self._T_goal.copy()
        return cmd.copy(), info

    def _hold(
        self, q_cmd: np.ndarray, info: HandGuidingInfo, converged: bool = True
    ) -> tuple[np.ndarray, HandGuidingInfo]:
        """Keep streaming the last command ``q_cmd``: the step was refused."""
        info.converged = converged
        info.held = True
        info.alpha = 0.0
        self.selector.reset()
        return q_cmd.copy(), info


__all__ = ["PreciseHandGuidingConfig", "PreciseHandGuiding", "HandGuidingInfo", "FRAMES", "SEEDS"]
