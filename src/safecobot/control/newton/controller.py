"""Reactive collision avoidance with the damped Newton step (3.37) for a robot arm, one call per cycle.

Every control cycle the measured q gives the joint gradient g (3.39) and Hessian H (3.38) of the
total potential (attraction of the TCP to the goal, repulsion from static and moving obstacle
capsules, joint limits), and the joint velocity command is ``qd = -gain (H + lambda I)^-1 g``:
the thesis' update ``q_{m+1} = q_m - alpha (H + lambda I)^-1 g`` with ``alpha = gain * dt``,
sent as a velocity so that the joint position, joint velocity and TCP speed limits act on it
(the steps of ``safecobot.control.limits``, compiled) before it reaches the robot.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..._checks import check_out, finite_array, finite_scalar, vec
from ..._kernel_call import INT, MAT, NEGATIVE, OUT1, OUT2, OUT3, PACKED, VEC, Kernel, raise_for_status
from ...errors import ConfigurationError, InputShapeError, InputValueError
from ...robots.model import RobotModel
from ..limits import LIMIT_EEF, LIMIT_POSITION, LIMIT_VELOCITY
from . import _spatial_kernels as K
from .spatial import SpatialParams, SpatialPotential, check_planes

# P, caps, tcp, q, q_min + margin, q_max - margin, qd_max, goal, obstacle table, m, planes, params,
# constants, frames R and p, capsules, TCP, J, Jt, g, H, s, closest, out, info
_CONTROL = Kernel(
    K.newton_control_kernel,
    PACKED,
    PACKED,
    PACKED,
    VEC,
    OUT1,
    OUT1,
    OUT1,
    VEC,
    OUT2,
    INT,
    MAT,
    OUT1,
    OUT1,
    OUT3,
    OUT2,
    OUT2,
    OUT2,
    OUT2,
    OUT2,
    OUT1,
    OUT2,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
)
_F64 = np.dtype(np.float64)


@dataclass
class NewtonInfo:
    """What one :meth:`NewtonAvoidanceController.step` computed (base frame, SI units).

    The controller overwrites the same record every step; ``eef``, ``r1``, ``r2`` are its own arrays.
    """

    eef: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: TCP position [m]
    d_min: float = np.inf  #: smallest robot-obstacle capsule distance [m] (inf without obstacles)
    r1: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: its point on the robot [m]
    r2: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: its point on the obstacle [m]
    in_safety_zone: bool = False  #: d_min below the controller's safety distance (the task pauses)
    d0: float = 0.0  #: influence distance: repulsion acts within rho1 [m] (as AvoidanceInfo.d0)
    u: float = 0.0  #: total potential (3.36)
    tcp_error: float = 0.0  #: |TCP - goal| [m]
    damping: float = 0.0  #: lambda of (3.37)
    sigma_min: float = 0.0  #: smallest singular value of H
    active_pairs: int = 0  #: repulsion pairs within rho1
    limit_flags: int = 0  #: ``control.limits`` bits that changed the command
    scale: float = 1.0  #: uniform scale the speed limits applied (1 = none)

    @property
    def limited_velocity(self) -> bool:
        """The joint speed limits scaled the command."""
        return bool(self.limit_flags & LIMIT_VELOCITY)

    @property
    def limited_position(self) -> bool:
        """A joint position limit clipped the command."""
        return bool(self.limit_flags & LIMIT_POSITION)

    @property
    def limited_eef(self) -> bool:
        """The TCP speed cap scaled the command."""
        return bool(self.limit_flags & LIMIT_EEF)


class NewtonAvoidanceController:
    """Damped-Newton potential-field avoidance (thesis sec. 3.4) for any arm with body capsules.

    Parameters
    ----------
    model : RobotModel
        The robot (its capsules, joint limits ``q_min``/``q_max`` and ``qd_max``, TCP).
    params : SpatialParams, optional
        Gains and distances of the potential and the damping.
    dt : float
        Control period [s].
    gain : float
        ``alpha / dt`` [1/s]: the Newton step per second. With the attraction alone the TCP error
        decays as exp(-gain t) (a DLS inverse-kinematics step), until the speed limits act.
    static_obstacles : array_like (k, 7), optional
        Fixtures (start, end, radius) in the base frame, repelled in every mode.
    planes : array_like (kp, 4), optional
        Half-spaces to stay above (unit normal, offset; free side n.x > c), base frame; default
        the robot's table top z = 0. Capsules on links 0 and 1 are exempt.
    v_max : float
        TCP speed cap [m/s] (0.25 m/s: the collaborative reduced speed used by the thesis' cell).
    speed_fraction : float
        Fraction of ``model.qd_max`` the command may use.
    limit_zone : float
        Joint-position slow-down zone [rad] of ``control.limits``.
    limit_margin : float
        The command stops this far [rad] inside each joint limit: the robot's position target runs
        ahead of the measured q the controller sees (servo lag), and it is the target that must
        never pass a limit.
    safety_distance : float
        ``info.in_safety_zone`` is ``d_min < safety_distance`` [m] (the task state machine's zone).
    max_obstacles : int
        Most moving obstacle capsules one step accepts (buffers are allocated once).
    """

    def __init__(
        self,
        model: RobotModel,
        params: SpatialParams | None = None,
        *,
        dt: float = 0.001,
        gain: float = 4.0,
        static_obstacles=None,
        planes=((0.0, 0.0, 1.0, 0.0),),
        v_max: float = 0.25,
        speed_fraction: float = 0.8,
        limit_zone: float = 0.1,
        limit_margin: float = 0.05,
        safety_distance: float = 0.3,
        max_obstacles: int = 32,
    ) -> None:
        self.potential = SpatialPotential(model, params)
        self.model = model
        self.params = self.potential.params
        self.dt = finite_scalar(dt, "dt")
        self.gain = finite_scalar(gain, "gain")
        self.v_max = finite_scalar(v_max, "v_max")
        self.limit_zone = finite_scalar(limit_zone, "limit_zone")
        self.safety_distance = finite_scalar(safety_distance, "safety_distance")
        frac = finite_scalar(speed_fraction, "speed_fraction")
        if min(self.dt, self.gain, self.v_max, self.limit_zone, frac) <= 0 or frac > 1:
            raise ConfigurationError(
                "NewtonAvoidanceController needs dt, gain, v_max, limit_zone > 0 and 0 < speed_fraction <= 1, got"
                f" {self.dt}, {self.gain}, {self.v_max}, {self.limit_zone}, {frac}"
            )
        self._qd_max = frac * np.asarray(model.qd_max, dtype=float)
        margin = finite_scalar(limit_margin, "limit_margin")
        if not 0.0 <= margin < 0.5 * float(np.min(model.q_max - model.q_min)):
            raise ConfigurationError(f"limit_margin must be >= 0 and below half the smallest joint range, got {margin}")
        self._lim_lo = np.ascontiguousarray(model.q_min + margin, dtype=float)
        self._lim_hi = np.ascontiguousarray(model.q_max - margin, dtype=float)
        if self.limit_zone < 2.0 * float(np.max(self._qd_max)) * self.dt:
            raise ConfigurationError(
                f"limit_zone {self.limit_zone} rad is below 2 qd_max dt: a joint could pass its limit within one cycle"
            )
        static = (
            np.zeros((0, 7))
            if static_obstacles is None
            else finite_array(static_obstacles, (None, 7), "static_obstacles")
        )
        if np.any(static[:, 6] < 0):
            raise InputValueError(
                f"static_obstacles: capsule radii (column 6) must be >= 0, got {static[:, 6].tolist()}"
            )
        self.static_obstacles = static.copy()
        self.static_obstacles.flags.writeable = False
        self.planes = check_planes(planes).copy()
        self.planes.flags.writeable = False
        if isinstance(max_obstacles, bool) or not isinstance(max_obstacles, (int, np.integer)) or max_obstacles < 0:
            raise ConfigurationError(f"max_obstacles must be an integer >= 0, got {max_obstacles!r}")
        self._table = np.zeros((len(static) + int(max_obstacles), 7))
        self._table[: len(static)] = static
        self._ns = len(static)
        self._s = np.empty(model.n)
        self._cmd = np.empty(model.n)
        self._info = np.zeros(K.INFO_LEN)
        self._c = np.zeros(5)
        self._c[K.C_GAIN] = self.gain
        self._c[K.C_EPS], self._c[K.C_LAMBDA_MAX] = self.params.eps, self.params.lambda_max
        self._c[K.C_ZONE], self._c[K.C_VMAX] = self.limit_zone, self.v_max
        self.info = NewtonInfo()

    def step(
        self,
        q,
        qd,
        goal,
        obstacles=None,
        obstacle_velocity=None,
        *,
        active: bool = True,
        out: np.ndarray | None = None,
    ) -> tuple[np.ndarray, NewtonInfo]:
        """Joint velocity command (n,) [rad/s] toward ``goal`` (3,) [m] at the measured q (n,) [rad].

        The signature of :class:`safecobot.cell.JointVelocityController`: ``qd`` (n,) [rad/s] and
        ``obstacle_velocity`` (m, 2, 3) [m/s] are accepted and not used, since the potential of
        sec. 3.4 depends on positions only (``qd`` is still checked).
        ``obstacles`` (m, 7): moving obstacle capsules this cycle (the coworker as perceived), base
        frame; with ``active=False`` they are ignored (a working segment where the thesis' cell
        switches the avoidance off) while the static obstacles and the joint limits stay.
        One Numba call: evaluation, damped Newton direction, limits (about 20 µs for the iiwa).
        """
        n = self.model.n
        q = vec(q)
        if vec(qd, "qd").shape != (n,):
            raise InputShapeError(f"qd must have shape ({n},) (joint velocities [rad/s]), got {np.shape(qd)}")
        goal = vec(goal, "goal")
        m = self._ns
        if obstacles is not None and active:
            obs = (
                obstacles
                if type(obstacles) is np.ndarray and obstacles.dtype is _F64
                else finite_array(obstacles, (None, 7), "obstacles")
            )
            if obs.ndim != 2 or obs.shape[1] != 7:
                raise InputShapeError(f"obstacles must have shape (m, 7), got {obs.shape}")
            m += obs.shape[0]
            if m > self._table.shape[0]:
                raise InputShapeError(f"at most {self._table.shape[0] - self._ns} moving obstacles, got {obs.shape[0]}")
            self._table[self._ns : m] = obs
        if q.shape[0] != n or goal.shape[0] != 3:
            raise InputShapeError(f"q must have shape ({n},) and goal (3,), got {q.shape} and {goal.shape}")
        cmd = self._cmd if out is None else check_out(out, (n,))
        pot = self.potential
        status = _CONTROL.entry(
            self.model.packed,
            self.model.capsule_pack,
            self.model.tcp_offset,
            q,
            self._lim_lo,
            self._lim_hi,
            self._qd_max,
            goal,
            self._table,
            m,
            self.planes,
            pot.p,
            self._c,
            pot._R,
            pot._pf,
            pot._capt,
            pot._T,
            pot._J,
            pot.tcp_jacobian,
            pot.g,
            pot.H,
            self._s,
            pot.closest,
            cmd,
            self._info,
        )
        if status:
            self._raise(status, q, goal, m)
        b = self._info
        info = self.info
        info.eef[:] = pot._T[:3, 3]
        info.d_min = float(b[K.I_CLOSEST])
        info.r1[:] = b[K.I_CLOSEST + 1 : K.I_CLOSEST + 4]
        info.r2[:] = b[K.I_CLOSEST + 4 : K.I_CLOSEST + 7]
        info.in_safety_zone = bool(info.d_min < self.safety_distance)
        info.d0 = self.params.rho1
        info.u, info.tcp_error = float(b[K.I_U]), float(b[K.I_ERR])
        info.damping, info.sigma_min = float(b[K.I_LAMBDA]), float(b[K.I_SIGMA])
        info.active_pairs, info.limit_flags, info.scale = int(b[K.I_PAIRS]), int(b[K.I_LIMITED]), float(b[K.I_SCALE])
        return (cmd.copy() if out is None else cmd), info

    def _raise(self, status: int, q: np.ndarray, goal: np.ndarray, m: int) -> None:
        table = self._table[:m]
        args = {"q": q, "goal": goal, "static_obstacles": table[: self._ns], "obstacles": table[self._ns :]}
        if status == NEGATIVE:
            args = {"obstacles: capsule radii (column 6)": table[self._ns :, 6]}
        raise_for_status(
            status, args, detail="NewtonAvoidanceController.step: the command is not finite (finite input, overflow)"
        )
