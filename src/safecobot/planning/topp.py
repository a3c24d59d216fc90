"""Time-optimal path parametrisation by reachability analysis (TOPP-RA) under joint velocity,
acceleration and torque limits, with the path-projected dynamics of eq. 5.37.

With x = sd^2 and u = sdd on a grid s_0 < ... < s_N, the problem is linear (Pham & Pham, TOPP-RA):

- velocity:      |q'_j(s_i)| sd <= qd_max_j              ->  x_i <= (qd_max_j / |q'_j|)^2
- acceleration:  |q'_j u + q''_j x| <= qdd_max_j
- torque:        |m_j u + c_j x + d_j| <= tau_max_j       (eq. 5.37, collocated at s_i)
- dynamics:      x_{i+1} = x_i + 2 (s_{i+1} - s_i) u_i

A backward pass computes the controllable sets K_i (states from which the end at rest stays
reachable): each is a two-variable LP solved exactly by eliminating u (Fourier-Motzkin), in a
Numba kernel. A forward pass then takes the largest u_i that keeps x_{i+1} in K_{i+1}: the result
is time-optimal on the grid (the same discretisation as toppra's ``Collocation`` scheme). Between
grid points the limits hold only approximately (first order in the grid step): keep a margin
(``torque_fraction``, ``velocity_fraction``) when executing on a robot.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .._checks import as_float_array, finite_scalar
from .._kernel_call import (
    EMPTY_SET,
    FLOAT,
    INT_OUT1,
    NONFINITE,
    OUT1,
    OUT2,
    START_UNREACHABLE,
    Kernel,
    error_for_status,
)
from ..errors import (
    ConfigurationError,
    InfeasiblePathError,
    InputShapeError,
    InputTypeError,
    InputValueError,
    NonFiniteError,
)
from ..robots.model import RobotModel
from . import _kernels as K
from .path import JointPath
from .path_dynamics import PathDynamics, path_dynamics

# A, B, lo, hi (N, rows), xmax (N,), ds (N - 1,), x_start, x_end, K (N, 2), x (N,), u (N - 1,), active (N - 1,) int
_REACHABILITY = Kernel(
    K.reachability_kernel,
    OUT2,
    OUT2,
    OUT2,
    OUT2,
    OUT1,
    OUT1,
    FLOAT,
    FLOAT,
    OUT2,
    OUT1,
    OUT1,
    INT_OUT1,
)

#: Names of ``TimedPath.active_kind`` codes.
ACTIVE_KINDS = ("none", "velocity", "acceleration", "torque", "reach")
_NONE, _VEL, _ACC, _TAU, _REACH = range(5)


class PathGrid(NamedTuple):
    """A path sampled on the planner's grid: s (N,), q, q', q'' (N, n). Reuse it when only the
    payload changes (the geometry, hence these samples, stays the same)."""

    path: JointPath
    s: np.ndarray
    q: np.ndarray
    qs: np.ndarray
    qss: np.ndarray


def sample_path(path: JointPath, points: int = 100) -> PathGrid:
    """Sample ``path`` at ``points`` uniformly spaced values of s (the planner's grid)."""
    if not isinstance(path, JointPath):
        raise InputTypeError(f"path must be a JointPath, got {type(path).__name__}")
    s = path.grid(points)
    q, qs, qss = path.evaluate(s)
    return PathGrid(path, s, q, qs, qss)


@dataclass(frozen=True)
class Limits:
    """Joint limits the planner enforces (each (n,), > 0).

    Attributes
    ----------
    qd_max : [rad/s]
    qdd_max : [rad/s^2]
    tau_max : [N m], or None to plan without the torque constraint.
    """

    qd_max: np.ndarray
    qdd_max: np.ndarray
    tau_max: np.ndarray | None

    def __post_init__(self) -> None:
        qd = _check_limit(self.qd_max, None, "qd_max")
        n = qd.shape[0]
        object.__setattr__(self, "qd_max", qd)
        object.__setattr__(self, "qdd_max", _check_limit(self.qdd_max, n, "qdd_max"))
        if self.tau_max is not None:
            object.__setattr__(self, "tau_max", _check_limit(self.tau_max, n, "tau_max"))

    @classmethod
    def for_model(
        cls, model: RobotModel, qdd_max, *, velocity_fraction: float = 1.0, torque_fraction: float | None = 1.0
    ) -> Limits:
        """``model.qd_max * velocity_fraction``, ``qdd_max`` (scalar or (n,)), ``model.tau_max * torque_fraction``
        (None: no torque constraint)."""
        if not isinstance(model, RobotModel):
            raise InputTypeError(f"model must be a RobotModel, got {type(model).__name__}")
        vf = _fraction(velocity_fraction, "velocity_fraction")
        tau = None if torque_fraction is None else model.tau_max * _fraction(torque_fraction, "torque_fraction")
        return cls(model.qd_max * vf, _check_limit(qdd_max, model.n, "qdd_max"), tau)


def _fraction(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigurationError(f"{name} must be a number in (0, 1], got {type(value).__name__} {value!r}")
    if not 0.0 < float(value) <= 1.0:
        raise ConfigurationError(f"{name} must be in (0, 1], got {value}")
    return float(value)


def _check_limit(x, n: int | None, name: str) -> np.ndarray:
    """A planner limit as a read-only (n,) float64 array, each entry finite and > 0 (a scalar is repeated)."""
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be numbers (one per joint), got {type(x).__name__}") from None
    if arr.ndim == 0 and n is not None:
        arr = np.full(n, float(arr))
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
        want = "(n,)" if n is None else f"({n},)"
        raise ConfigurationError(f"{name} must be a scalar or have shape {want}, got {arr.shape}")
    if not np.isfinite(arr).all() or (arr <= 0.0).any():
        raise ConfigurationError(f"{name} must be finite and > 0 for every joint, got {arr.tolist()}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class TimedPath:
    """A time-optimal parametrisation s(t) of a path.

    Attributes
    ----------
    grid : PathGrid
        The path samples planned on.
    sd, sdd : ndarray, shape (N,), (N - 1,)
        Path speed ds/dt at the grid points and the constant path acceleration in each interval.
    t : ndarray, shape (N,)
        Time at each grid point [s]; ``t[-1]`` is the duration.
    duration : float
        [s].
    active_kind : ndarray of int, shape (N - 1,)
        Per interval, the limit that bounds it: index into :data:`ACTIVE_KINDS` ("velocity",
        "acceleration", "torque"; "reach": set by later intervals only; "none").
    active_joint : ndarray of int, shape (N - 1,)
        The joint (1..n) of that limit, 0 when not one joint.
    tau : ndarray, shape (N, n)
        Planned joint torques at the grid points (eq. 5.37, collocated) [N m].
    dynamics : PathDynamics
        m, c, d at the grid points.
    limits : Limits
    controllable : ndarray, shape (N, 2)
        The controllable sets [x_min, x_max] of x = sd^2.
    """

    grid: PathGrid
    sd: np.ndarray
    sdd: np.ndarray
    t: np.ndarray
    duration: float
    active_kind: np.ndarray
    active_joint: np.ndarray
    tau: np.ndarray | None
    dynamics: PathDynamics | None
    limits: Limits
    controllable: np.ndarray = field(repr=False)

    def active_names(self) -> list[str]:
        """Per interval, e.g. ``"torque 2"``, ``"velocity 4"``, ``"reach"``."""
        return [ACTIVE_KINDS[k] + (f" {j}" if j else "") for k, j in zip(self.active_kind, self.active_joint)]

    def state_at(self, time) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s, q, qd, qdd at the given times (M,) [s] within [0, duration]: q (M, n) [rad], qd [rad/s], qdd [rad/s^2]."""
        tt = np.atleast_1d(as_float_array(time, "time"))
        if tt.ndim != 1:
            raise InputShapeError(f"time must be a scalar or a 1-D array, got shape {tt.shape}")
        if not np.isfinite(tt).all():
            raise NonFiniteError("time holds NaN or infinite values")
        if tt.size and (tt.min() < -1e-12 or tt.max() > self.duration + 1e-9):
            raise InputValueError(
                f"time must lie in [0, {self.duration:g}] s, got values from {tt.min():g} to {tt.max():g} s"
            )
        tt = np.clip(tt, 0.0, self.duration)
        g = self.grid
        i = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, len(self.sdd) - 1)
        tau = tt - self.t[i]
        s = g.s[i] + self.sd[i] * tau + 0.5 * self.sdd[i] * tau * tau
        s = np.clip(s, g.s[0], g.s[-1])
        sd = np.maximum(self.sd[i] + self.sdd[i] * tau, 0.0)
        q, qs, qss = g.path.evaluate(s)
        return s, q, qs * sd[:, None], qs * self.sdd[i][:, None] + qss * (sd * sd)[:, None]

    def sample(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The trajectory at a fixed period: t (M,) from 0 to the duration (last sample at the
        end, the step before it may be shorter), q, qd, qdd (M, n)."""
        dt = finite_scalar(dt, "dt")
        if dt <= 0.0:
            raise InputValueError(f"dt must be > 0 s, got {dt}")
        k = int(np.ceil(self.duration / dt - 1e-9))
        tt = np.minimum(np.arange(k + 1) * dt, self.duration)
        _, q, qd, qdd = self.state_at(tt)
        return tt, q, qd, qdd


def time_optimal(
    model: RobotModel,
    path: JointPath | PathGrid,
    limits: Limits,
    *,
    points: int = 100,
    sd_start: float = 0.0,
    sd_end: float = 0.0,
) -> TimedPath:
    """Minimum-time parametrisation of ``path`` under ``limits`` with ``model``'s dynamics (payload included).

    Parameters
    ----------
    model : RobotModel
        Robot with its payload (``with_payload``); its dynamics enter through eq. 5.37.
    path : JointPath or PathGrid
        The geometric path, or its samples (:func:`sample_path`) to re-plan without re-sampling.
    limits : Limits
        Velocity, acceleration and (optionally) torque limits, each (n,).
    points : int
        Grid points when ``path`` is a JointPath (ignored for a PathGrid).
    sd_start, sd_end : float
        Path speed at both ends [unit s/s] (0: start and stop at rest).

    Returns
    -------
    TimedPath

    Raises
    ------
    InfeasiblePathError
        No parametrisation satisfies the limits (e.g. gravity alone exceeds a torque limit).
    """
    if not isinstance(model, RobotModel):
        raise InputTypeError(f"model must be a RobotModel, got {type(model).__name__}")
    if not isinstance(limits, Limits):
        raise InputTypeError(f"limits must be a Limits, got {type(limits).__name__}")
    grid = path if isinstance(path, PathGrid) else sample_path(path, points)
    n = model.n
    if grid.q.shape[1] != n:
        raise InputShapeError(f"the path has {grid.q.shape[1]} joints, the model {n}")
    if limits.qd_max.shape != (n,):
        raise InputShapeError(f"the limits are for {limits.qd_max.shape[0]} joints, the model has {n}")
    qd_max, qdd_max, tau_max = limits.qd_max, limits.qdd_max, limits.tau_max
    sd_start = finite_scalar(sd_start, "sd_start")
    sd_end = finite_scalar(sd_end, "sd_end")
    if sd_start < 0.0 or sd_end < 0.0:
        raise InputValueError(f"sd_start and sd_end must be >= 0, got {sd_start}, {sd_end}")
    x_start, x_end = sd_start * sd_start, sd_end * sd_end
    N1 = grid.s.shape[0]
    qs, qss = grid.qs, grid.qss
    rows = 2 * n if tau_max is not None else n
    A = np.empty((N1, rows))
    B = np.empty((N1, rows))
    lo = np.empty((N1, rows))
    hi = np.empty((N1, rows))
    A[:, :n] = qs
    B[:, :n] = qss
    hi[:, :n] = qdd_max
    lo[:, :n] = -qdd_max
    dyn = None
    if tau_max is not None:
        dyn = path_dynamics(model, grid.q, qs, qss)
        A[:, n:] = dyn.m
        B[:, n:] = dyn.c
        hi[:, n:] = tau_max - dyn.d
        lo[:, n:] = -tau_max - dyn.d
    with np.errstate(divide="ignore"):
        ratio = np.abs(qs) / qd_max  # sd <= 1 / max_j ratio
        rmax = ratio.max(axis=1)
        xmax = np.where(rmax > 0.0, 1.0 / (rmax * rmax), np.inf)
    ds = np.diff(grid.s)
    Kset = np.empty((N1, 2))
    x = np.zeros(N1)
    u = np.zeros(N1 - 1)
    act = np.zeros(N1 - 1, dtype=np.int64)
    status = _REACHABILITY.entry(A, B, lo, hi, xmax, ds, x_start, x_end, Kset, x, u, act)
    if status == NONFINITE:
        coefficients = {"q'(s) (grid.qs)": qs, "q''(s) (grid.qss)": qss}
        if dyn is not None:
            coefficients.update({"m(s) of eq. 5.37": dyn.m, "c(s) of eq. 5.37": dyn.c})
        raise error_for_status(status, coefficients, detail="the path's coefficients are not finite")
    if status == EMPTY_SET:
        bad = np.flatnonzero(Kset[:, 0] > Kset[:, 1])
        idx = int(bad.max()) if bad.size else -1
        why = _why_infeasible(grid, dyn, tau_max, idx)
        err = error_for_status(
            status,
            detail=f"no time parametrisation satisfies the limits: the controllable set is empty at "
            f"grid point {idx} (s = {grid.s[idx]:.4g}){why}",
        )
        if isinstance(err, InfeasiblePathError):  # what EMPTY_SET maps to
            err.index = idx
        raise err
    if status == START_UNREACHABLE:
        err = error_for_status(
            status,
            detail=f"the start speed sd = {sd_start:g} is outside the controllable set "
            f"[{np.sqrt(Kset[0, 0]):.4g}, {np.sqrt(Kset[0, 1]):.4g}]",
        )
        if isinstance(err, InfeasiblePathError):
            err.index = 0
        raise err
    sd = np.sqrt(x)
    den = sd[:-1] + sd[1:]
    if (den <= 0.0).any():
        i = int(np.flatnonzero(den <= 0.0)[0])
        raise InfeasiblePathError(f"the path speed is zero on interval {i}: the limits allow no motion there", i)
    dt = 2.0 * ds / den
    t = np.concatenate([[0.0], np.cumsum(dt)])
    sdd = (x[1:] - x[:-1]) / (2.0 * ds)  # exactly consistent with x (equals u up to rounding)
    kind = np.full(N1 - 1, _REACH, dtype=np.int64)
    joint = np.zeros(N1 - 1, dtype=np.int64)
    rowsel = act >= 0
    kind[rowsel] = np.where(act[rowsel] < n, _ACC, _TAU)
    joint[rowsel] = act[rowsel] % n + 1
    vel_bound = x[:-1] >= xmax[:-1] * (1.0 - 1e-6)
    vel_bound |= act == -1
    kind[vel_bound] = _VEL
    joint[vel_bound] = np.argmax(ratio[:-1][vel_bound], axis=1) + 1
    tau = None
    if dyn is not None:
        uu = np.concatenate([sdd, sdd[-1:]])
        tau = dyn.m * uu[:, None] + dyn.c * x[:, None] + dyn.d
    return TimedPath(grid, sd, sdd, t, float(t[-1]), kind, joint, tau, dyn, limits, Kset)


def _why_infeasible(grid: PathGrid, dyn: PathDynamics | None, tau_max, idx: int) -> str:
    if dyn is None or tau_max is None or idx < 0:
        return ""
    over = np.abs(dyn.d[idx]) - tau_max
    if (over > 0).any():
        j = int(np.argmax(over))
        return f"; gravity alone needs {dyn.d[idx, j]:.4g} N m at joint {j + 1}, above its limit {tau_max[j]:.4g} N m"
    return ""
