"""The collision-avoidance controller of thesis sec. 3.3.5: attraction to a goal, repulsion from the human.

Every cycle, in the robot base frame:

1. all robot capsules against all human capsules: minimum distance d_min, closest points r1
   (robot) and r2 (human), ``s = (r1 - r2) / |r1 - r2|`` (3.24);
2. ``v_rel = (J(r1) qd - v_human(r2)) . s`` with J(r1) the partial Jacobian of the point r1 on
   its link and v_human interpolated between the human capsule's end-point velocities;
3. repulsion amplitude ``v_rep = min(v_rep1 + v_rep2, v_rep_max)`` (3.25-3.28), reshaped by
   gamma (Alg. 3.2): ``v_cp.rep = gamma v_rep s`` (3.23);
4. attraction ``v_e.att = beta_eff (psi_p + psi_i)`` at the EEF (3.29-3.32, Alg. 3.3) with
   ``beta_eff = 1 - gamma (1 - beta)`` (= beta in steady avoidance, 1 with the avoidance off);
5. ``qd = DLS(J_e) v_e.att + DLS(J_cp) v_cp.rep`` (3.33-3.35);
6. joint velocity limits (scaled), joint position limits (clipped, slowing down over the last
   ``limit_zone`` rad to a stop ``limit_margin`` inside each limit) and the EEF speed cap
   (scaled), see :mod:`safecobot.control.limits`.

The whole step is one Numba kernel on buffers owned by the controller; from Python a step
costs a few microseconds (``safecobot bench control``).

Not a certified safety function: see docs/avoidance.md.
"""

from __future__ import annotations

import numpy as np

from .._checks import as_float_array, check_out, vec
from .._kernel_call import (
    CAPACITY,
    INT,
    NEGATIVE,
    NONFINITE_RESULT,
    OUT1,
    OUT2,
    OUT3,
    PACKED,
    VEC,
    Kernel,
    joint_shapes,
    raise_for_status,
)
from ..errors import ConfigurationError, InputShapeError, InputTypeError, ModelError
from ..geometry._segment_kernels import COORD_LIMIT
from ..robots.model import RobotModel
from . import _kernels as K
from .config import AvoidanceConfig
from .info import AvoidanceInfo

# model.packed, tcp_offset, capsule_pack, block, q, qd, goal, human (k, 7), human velocities (k, 2, 3), active, out
_STEP = Kernel(K.avoidance_step_kernel, PACKED, PACKED, PACKED, OUT1, VEC, VEC, VEC, OUT2, OUT3, INT, OUT1)
_F64 = np.dtype(np.float64)

#: Default capacity for human capsules (the perception layer gives 5 to 7 per person).
DEFAULT_MAX_HUMAN_CAPSULES = 16


class AvoidanceController:
    """Collision avoidance by attraction and repulsion velocities (thesis sec. 3.3.5) for one robot.

    Parameters
    ----------
    model : RobotModel
        The robot; its ``capsules`` (at least one) are checked against the human's, its
        ``q_min``, ``q_max``, ``qd_max`` bound the command, its TCP is the EEF.
    config : AvoidanceConfig, optional
        Gains and limits (defaults: see docs/avoidance.md).
    max_human_capsules : int
        Most human capsules one step accepts (buffers are allocated once, here).

    Notes
    -----
    State (reshaping clock and gamma, mode, quasi-integral) lives in the controller and is
    cleared by :meth:`reset`. The controller knows nothing about the backend: feed it the
    measured joint positions and the joint velocities (measured, or the last command) of the
    twin or of the real robot, and send its output to ``Robot.command_joint_velocities``.
    """

    def __init__(
        self,
        model: RobotModel,
        config: AvoidanceConfig | None = None,
        *,
        max_human_capsules: int = DEFAULT_MAX_HUMAN_CAPSULES,
    ) -> None:
        if not isinstance(model, RobotModel):
            raise InputTypeError(f"model must be a RobotModel, got {type(model).__name__}")
        config = AvoidanceConfig() if config is None else config
        if not isinstance(config, AvoidanceConfig):
            raise InputTypeError(f"config must be an AvoidanceConfig, got {type(config).__name__}")
        if len(model.capsules) == 0:
            raise ModelError(f"model {model.name!r} has no body capsules; the avoidance needs at least one")
        if (
            isinstance(max_human_capsules, bool)
            or not isinstance(max_human_capsules, (int, np.integer))
            or max_human_capsules < 1
        ):
            raise ConfigurationError(f"max_human_capsules must be an integer >= 1, got {max_human_capsules!r}")
        need = 2.0 * float(np.max(model.qd_max)) * config.dt
        if config.limit_zone < need:
            raise ConfigurationError(
                f"AvoidanceConfig.limit_zone {config.limit_zone} rad is below 2 qd_max dt = {need:.4g} rad for this"
                " model: a joint could reach its limit within one cycle"
            )
        if not config.limit_margin < 0.5 * float(np.min(model.q_max - model.q_min)):
            raise ConfigurationError(
                f"AvoidanceConfig.limit_margin {config.limit_margin} rad must be below half the smallest joint range of"
                f" model {model.name!r}"
            )
        self.model = model
        self.config = config
        self.max_human_capsules = int(max_human_capsules)
        n, kr = model.n, len(model.capsules)
        self._block = np.zeros(K.block_length(n, kr, self.max_human_capsules))
        b = self._block
        c = config
        b[K.C_DT], b[K.C_D1], b[K.C_CV], b[K.C_DCR] = c.dt, c.d1, c.c_v, c.d_cr
        b[K.C_K1], b[K.C_K2], b[K.C_L1], b[K.C_L2] = c.k1, c.k2, c.l1, c.l2
        b[K.C_VREPMAX], b[K.C_VMAX], b[K.C_TAU] = c.v_rep_max, c.v_max, c.tau
        b[K.C_KP], b[K.C_KI], b[K.C_IMAX], b[K.C_LAMBDA] = c.kp, c.ki, c.integral_max, c.damping
        b[K.C_ZONE], b[K.C_KMAX], b[K.C_FILTER] = c.limit_zone, self.max_human_capsules, c.v_rel_filter
        b[K.LIM0 : K.LIM0 + n] = model.q_min + c.limit_margin  # the servo's target runs ahead of q
        b[K.LIM0 + n : K.LIM0 + 2 * n] = model.q_max - c.limit_margin
        b[K.LIM0 + 2 * n : K.LIM0 + 3 * n] = model.qd_max
        self._state = b[K.STATE0 : K.STATE0 + K.STATE_LEN]
        self.info = AvoidanceInfo(b[K.INFO0 : K.INFO0 + K.INFO_LEN])
        self._zero_hvel = np.zeros((self.max_human_capsules, 2, 3))
        self._zero_hvel.flags.writeable = False
        self.reset()

    # ------------------------------------------------------------------------------------ state
    def reset(self, active: bool = True) -> None:
        """Forget the past: quasi-integral 0, gamma 0 and the reshaping clock restarted, mode ``active``.

        After a reset with ``active=True`` the repulsion grows from zero as in Alg. 3.2 (a
        fresh activation), so starting next to the coworker gives no jump.
        """
        self._state[:] = 0.0
        self._state[K.S_ACTIVE] = 1.0 if active else 0.0
        self.info._buf[:] = 0.0
        self.info._buf[K.I_DMIN] = np.inf

    @property
    def gamma(self) -> float:
        """gamma of the last step (0 after :meth:`reset`)."""
        return float(self._state[K.S_GAMMA])

    @property
    def active(self) -> bool:
        """Mode of the last step (or of the reset)."""
        return bool(self._state[K.S_ACTIVE])

    @property
    def integral(self) -> np.ndarray:
        """Quasi-integral term psi_i (3,) [m/s]."""
        return self._state[K.S_PSI : K.S_PSI + 3].copy()

    @property
    def time_since_switch(self) -> float:
        """Reshaping clock t = now - t0 at the next step [s] (Alg. 3.2)."""
        return float(self._state[K.S_T])

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(model.packed, model.tcp_offset, model.capsule_pack, block, info)``: what the compiled step
        works on (``info`` is the info section of ``block``, the buffer of :attr:`info`), for a
        compiled loop that runs this controller itself. ``block`` is the controller's state."""
        m = self.model
        return m.packed, m.tcp_offset, m.capsule_pack, self._block, self.info._buf

    # ------------------------------------------------------------------------------------- step
    def step(
        self, q, qd, goal, human, human_velocity=None, *, active: bool = True, out: np.ndarray | None = None
    ) -> tuple[np.ndarray, AvoidanceInfo]:
        """One control cycle: the joint velocity command and what it was made of.

        Parameters
        ----------
        q : array_like, shape (n,)
            Joint positions [rad].
        qd : array_like, shape (n,)
            Joint velocities [rad/s] (measured, or the previous command): they give the robot's
            velocity at the closest point, ``J(r1) qd``, for v_rel.
        goal : array_like, shape (3,)
            Goal point p_g of the EEF (TCP), base frame [m] (:class:`TaskStateMachine` moves it
            along the path).
        human : array_like, shape (k, 7)
            Human capsules ``[start (3), end (3), radius]`` in the robot base frame [m]; k = 0
            (nobody there) is allowed, k <= ``max_human_capsules``.
        human_velocity : array_like, shape (k, 2, 3), optional
            Velocities of each capsule's start and end point [m/s]; default zeros.
        active : bool
            Collision avoidance on (repulsion, beta, Alg. 3.3 gating) or off (the EEF tracks the
            goal, e.g. an inactive path segment). A change is a controller switch: the repulsion
            and the attraction scale are reshaped over ``tau`` (Alg. 3.2).
        out : ndarray, shape (n,), optional
            Buffer for the command (C-contiguous float64).

        Returns
        -------
        qd_cmd : ndarray, shape (n,)
            Joint velocity command [rad/s] within the model's velocity limits, keeping every
            joint ``limit_margin`` inside its position limits over the next cycle (moving back
            inside where it is not), EEF speed <= ``v_max``.
        info : AvoidanceInfo
            The record of this step (the same object every step, overwritten).

        Raises
        ------
        InputShapeError
            A shape is wrong, or more human capsules than ``max_human_capsules``.
        InputValueError
            A negative human capsule radius.
        InputTypeError
            An input is not numeric.
        NonFiniteError
            An input holds NaN or infinity (or coordinates beyond ±1e50 m), or the step's result would.
        """
        q = vec(q, "q")
        qd = vec(qd, "qd")
        goal = vec(goal, "goal")
        if not (type(human) is np.ndarray and human.dtype is _F64 and human.ndim == 2 and human.flags.c_contiguous):
            human = _table(human)
        if human_velocity is None:
            hvel = self._zero_hvel[: human.shape[0]]
        elif (
            type(human_velocity) is np.ndarray
            and human_velocity.dtype is _F64
            and human_velocity.ndim == 3
            and human_velocity.flags.c_contiguous
        ):
            hvel = human_velocity
        else:
            hvel = _velocities(human_velocity)
        if out is None:
            out = np.empty(self.model.n)
        else:
            out = check_out(out, (self.model.n,), "out")
        status = _STEP.entry(
            self.model.packed,
            self.model.tcp_offset,
            self.model.capsule_pack,
            self._block,
            q,
            qd,
            goal,
            human,
            hvel,
            1 if active else 0,
            out,
        )
        if status:
            self._raise(status, q, qd, goal, human, hvel)
        return out, self.info

    def _raise(self, status, q, qd, goal, human, hvel):
        k = human.shape[0]
        shapes = {
            **joint_shapes(self.model.n, "q", "qd"),
            "goal": (3,),
            "human": ((None, 7), "(capsule table: start (3), end (3), radius [m])"),
            "human_velocity": ((k, 2, 3), "(start and end point velocity of each human capsule [m/s])"),
        }
        args = {"q": q, "qd": qd, "goal": goal, "human": human, "human_velocity": hvel}
        detail = ""
        if status == CAPACITY:
            detail = (
                f"{k} human capsules exceed this controller's capacity of {self.max_human_capsules};"
                " build it with a larger max_human_capsules"
            )
        elif status == NEGATIVE:
            args = {"human capsule radii (column 6) [m]": human[:, 6]}
        elif status == NONFINITE_RESULT:
            detail = "the avoidance step produced non-finite values from finite input (overflow)"
        raise_for_status(status, args, shapes=shapes, coord_limit=COORD_LIMIT, detail=detail)

    def __repr__(self) -> str:
        return f"AvoidanceController(model={self.model.name!r}, active={self.active}, gamma={self.gamma:.3g})"


def _table(human) -> np.ndarray:
    arr = np.ascontiguousarray(as_float_array(human, "human"))
    if arr.size == 0:  # nobody there: an empty list or (0, 7) table
        return np.zeros((0, 7))
    if arr.ndim != 2 or arr.shape[1] != 7:
        raise InputShapeError(
            f"human must be a capsule table of shape (k, 7): start (3), end (3), radius [m]; got {arr.shape}"
        )
    return arr


def _velocities(v) -> np.ndarray:
    arr = np.ascontiguousarray(as_float_array(v, "human_velocity"))
    if arr.ndim != 3:
        if arr.size == 0:
            return np.zeros((0, 2, 3))
        raise InputShapeError(f"human_velocity must have shape (k, 2, 3), got {arr.shape}")
    return arr


__all__ = ["AvoidanceController", "DEFAULT_MAX_HUMAN_CAPSULES"]
