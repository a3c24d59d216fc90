"""The speed-and-separation shield around a joint-velocity command.

Each cycle the nominal command ``qd_nom`` is executed only if the robot can still stop in time
after it: one cycle of it (``q1 = q + dt qd_nom``, ``qd1 = qd_nom``) followed by the fail-safe
braking trajectory from ``(q1, qd1)`` (:mod:`.braking`) must keep the robot's swept capsules
disjoint from the coworker's reachable occupancy (:mod:`.occupancy`) *at the same instants*:

    interval 0:      q -> q1 during the cycle        vs occupancy at  latency + dt
    interval j >= 1: braking sample j-1 -> j         vs occupancy at  latency + dt + t_j

Each interval is compared with the occupancy at its *end*, where the coworker's reachable set is
largest, and the swept capsule covers the robot's whole motion over the interval, so passing the
check at the samples means passing it at every instant (ISO/TS 15066 SSM: the terms S_h = v_h
(T_r + T_s), S_r and S_s are the growth of the occupancy and the sweep; C and Z_d its margins).

Otherwise the command is scaled: the largest ``alpha = k / 2^iterations`` on the grid
(k < 2^iterations; only a scale that passed is ever returned) with ``alpha qd_nom`` passing.
The search starts from the previous cycle's k moved on by its last change (the scale moves
little and smoothly from one cycle to the next): that k is checked, then the grid is galloped
up (k + 1, k + 3, k + 7, ...) or down until the pass/fail boundary is bracketed, and bisected
inside the bracket; on the first cycle it is the plain bisection of [0, 1]. Where passing is
monotone in alpha this finds the same k as the bisection, in two checks when the guess was
right; where it is not, it may find another passing k (still a checked one). Standing still
(alpha = 0) is checked only when no k > 0 passed (a k > 0 that passed is taken even where
standing still would fail: it was checked itself); if it fails too, the shield executes the
braking trajectory from the current state (mode ``braking``, then ``stopped`` once the robot
stands) -- the trajectory that passed the check one cycle earlier. A command that moves the
robot away from the coworker (every robot-coworker capsule distance grows over the cycle, the
closest one strictly) is never slowed.

One candidate's check compares the intervals first, from the last (the robot at rest, the
occupancy at its largest: where an approach usually fails) back to the first, each on the
forward kinematics of its start sample, and then the torques at every sample by RNEA on the same
frames (``dynamics._rnea_kernels.rnea_from_frames``, no second forward kinematics). A failed interval fails the
candidate at once, even at a deceleration the torque check would still have lowered (so it may
reject a candidate that a gentler stop would have cleared, never approve one the full check
rejects: conservative); a torque above ``tau_max`` retries the profile at the lower ``A`` as
:func:`~safecobot.safety.braking_trajectory` does, so an approved candidate's braking is exactly
that function's. A candidate at (all but) zero speed has all its samples at ``t = 0`` and is
checked on its first interval only (the others repeat it).

The decision (candidates, retreat test, scale search) runs in one Numba kernel
(:mod:`._shield_kernels`); ``step(..., reference=True)`` runs its plain-Python twin, which tests
hold equal to it. Following the braking trajectory across cycles stays in Python (rare).

The check is as good as its assumptions: perception within ``Z_d + C``, human speeds within the
assumed maxima, the robot following the command and braking as modelled. Not a certified
safety function (docs/safety.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._checks import F64, check_out, finite_array, finite_joint_vector, finite_scalar
from .._kernel_call import CONST_VEC, MAT, OUT1, OUT2, PACKED, VEC, Kernel
from .._settings import integer, number
from ..dynamics import inverse_dynamics
from ..errors import ConfigurationError, InputValueError, NonFiniteError
from ..geometry import PairwiseQuery
from ..kinematics import capsule_table
from ..robots.model import RobotModel
from . import _shield_kernels as K
from .braking import BrakingConfig, BrakingTrajectory, braking_trajectory, stop_time_of, swept_reach
from .braking import _profile as braking_profile
from .occupancy import OccupancyConfig, capsule_speeds, reachable_occupancy

#: The shield's modes: the nominal command, a scaled one, the fail-safe braking, at rest.
MODES = ("free", "scaled", "braking", "stopped")

_DECIDE = Kernel(
    K.shield_decision_kernel,
    PACKED,  # model.packed
    PACKED,  # model.capsule_pack
    OUT2,  # swept_reach
    CONST_VEC,  # gravity
    OUT2,  # limits (5, n)
    OUT1,  # settings
    VEC,  # q
    VEC,  # qd (checked for finiteness only)
    VEC,  # qd_nom
    MAT,  # human
    OUT1,  # speed
    OUT1,  # margin
    OUT1,  # cmd
    OUT1,  # result
)
#: A command retreats if it opens the closest robot-coworker distance faster than this [m/s].
RETREAT_SPEED = 1e-3
_ND = np.ndarray
# the robot stands still below this joint speed [rad/s]
_STILL = 1e-9
# round-off allowance of a distance rate that should be exactly 0 (a capsule turning about its axis) [m/s]
_RATE_TOL = 1e-9
# relative allowance on qd_max (as in braking.py)
_SPEED_TOL = 1e-9


@dataclass(frozen=True)
class ShieldConfig:
    """Settings of the shield.

    Attributes
    ----------
    occupancy : OccupancyConfig
        Assumed human speeds and the margins Z_d, C.
    braking : BrakingConfig
        The fail-safe braking's limits and sample count.
    iterations : int
        The speed scale's grid has 2^iterations steps (>= 1; 6 resolve alpha to 1/64).
    clearance : float
        Distance the swept robot must keep from the occupancy [m], >= 0 (Z_r, the robot's
        position uncertainty).
    """

    occupancy: OccupancyConfig = field(default_factory=OccupancyConfig)
    braking: BrakingConfig = field(default_factory=BrakingConfig)
    iterations: int = 6
    clearance: float = 0.0

    def __post_init__(self) -> None:
        for name, kind in (("occupancy", OccupancyConfig), ("braking", BrakingConfig)):
            value = getattr(self, name)
            if not isinstance(value, kind):
                raise ConfigurationError(f"ShieldConfig.{name} must be a {kind.__name__}, got {type(value).__name__}")
        integer("ShieldConfig.iterations", self.iterations, low=1)
        number("ShieldConfig.clearance [m]", self.clearance, low=0.0)


@dataclass
class ShieldInfo:
    """What the shield decided in one step and why (the per-cycle evidence).

    Attributes
    ----------
    mode : str
        One of :data:`MODES`.
    alpha : float
        Scale applied to the nominal command (1 free, 0 braking/stopped).
    verified : bool
        The executed command passed the check (False for braking from an unverified state and
        for a retreat that is let through unchecked).
    retreating : bool
        The nominal command moves away from the coworker (never slowed).
    d_min : float
        Smallest distance of the executed candidate's swept capsules to the occupancy at the
        same instants [m] (inf without a check).
    stop_time : float
        T_s: braking time of the executed candidate [s].
    latency : float
        T_r part from perception: the age of the coworker's capsules [s].
    human_speed : float
        v_h of the limiting coworker capsule [m/s].
    limiting : tuple of int
        (robot capsule, coworker capsule, sample) of ``d_min``; (-1, -1, -1) without a check.
    """

    mode: str = "stopped"
    alpha: float = 0.0
    verified: bool = False
    retreating: bool = False
    d_min: float = float("inf")
    stop_time: float = 0.0
    latency: float = 0.0
    human_speed: float = 0.0
    limiting: tuple[int, int, int] = (-1, -1, -1)


def _plain(n: int, q, qd, qd_nominal, human, latency, out) -> bool:
    """The arguments already have the layout the kernel reads (it checks their values itself)."""
    return (
        type(q) is _ND
        and type(qd) is _ND
        and type(qd_nominal) is _ND
        and type(human) is _ND
        and type(latency) is float
        and q.dtype is F64
        and qd.dtype is F64
        and qd_nominal.dtype is F64
        and human.dtype is F64
        and q.shape == (n,)
        and qd.shape == (n,)
        and qd_nominal.shape == (n,)
        and human.ndim == 2
        and human.shape[1] == 7
        and human.shape[0] >= 1
        and 0.0 <= latency < math.inf
        and (
            out is None
            or (
                type(out) is _ND
                and out.dtype is F64
                and out.shape == (n,)
                and out.flags.c_contiguous
                and out.flags.writeable
            )
        )
    )


class SafetyShield:
    """Speed-and-separation shield for a joint-velocity command (see the module docstring).

    Parameters
    ----------
    model : RobotModel
        The robot, with its capsules, limits and dynamics.
    config : ShieldConfig, optional
    dt : float
        Control cycle [s], > 0.
    """

    def __init__(self, model: RobotModel, config: ShieldConfig | None = None, dt: float = 0.01) -> None:
        self.model = model
        self.config = ShieldConfig() if config is None else config
        if not isinstance(self.config, ShieldConfig):
            raise ConfigurationError(f"config must be a ShieldConfig, got {type(self.config).__name__}")
        self.dt = number("SafetyShield dt [s]", dt, low=0.0, low_open=True)
        self._c = model.capsule_pack.shape[0]
        if self._c == 0:
            raise ConfigurationError(f"robot model {model.name!r} has no capsules for the shield")
        self._reach = swept_reach(model)
        self._a_max, self._j_max = self.config.braking.limits(model)  # refuses a wrong joint count now
        self._queries: dict[int, PairwiseQuery] = {}
        self._plan: BrakingTrajectory | None = None  # the braking being executed
        self._plan_qd0 = np.zeros(model.n)
        self._plan_t = 0.0
        b = self.config.braking
        self._limits = np.ascontiguousarray(
            [model.tau_max, model.q_min, model.q_max, self._a_max, self._j_max, model.qd_max]
        )
        self._settings = np.zeros(K.SETTINGS_LEN)
        self._settings[[K.S_DT, K.S_SAMPLES, K.S_RETRIES, K.S_BACKOFF, K.S_CLEARANCE, K.S_ITERATIONS]] = (
            self.dt,
            b.samples,
            b.torque_retries,
            b.torque_backoff,
            self.config.clearance,
            self.config.iterations,
        )
        self._result = np.zeros(K.RESULT_LEN)
        self._scales = (-1, -1)  # the grid scales k of the last two cycles (-1: none yet)
        self._speeds: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}

    # ------------------------------------------------------------------ the check
    def _query(self, k: int) -> PairwiseQuery:
        query = self._queries.get(k)
        if query is None:
            query = self._queries[k] = PairwiseQuery(self._c, k)
        return query

    def evaluate(self, q: np.ndarray, qd1: np.ndarray, human: np.ndarray, speed, margin, latency: float):
        """Check one candidate: after one cycle at ``qd1`` from ``q``, brake (module docstring).

        The plain-Python twin of the kernel's candidate check, in the same order: the intervals
        against the occupancy, from the last back to the first (a failed one fails the candidate
        at once), then the torques at every sample (one above ``tau_max`` retries the profile at
        a lower deceleration).

        Returns ``(passed, d_min, (robot, human, sample), stop_time)``.
        """
        model, cfg, dt = self.model, self.config.braking, self.dt
        n, s = model.n, cfg.samples
        clearance = self.config.clearance
        q1 = q + dt * qd1
        speed_j = np.abs(qd1)
        if np.any(speed_j > model.qd_max * (1.0 + _SPEED_TOL)):
            return False, -np.inf, (-1, -1, -1), np.inf
        query = self._query(human.shape[0])
        start = capsule_table(model, q)
        best, where = np.inf, (-1, -1, -1)

        def interval(cap_start, q_from, q_to, t: float, j: int) -> None:
            nonlocal best, where
            query.a[:] = cap_start
            query.a[:, 6] += self._reach @ np.abs(q_to - q_from)
            query.b[:] = reachable_occupancy(human, speed, margin, [t])[0]
            res = query.run()
            if res.distance < best:
                best, where = res.distance, (int(res.index[0]), int(res.index[1]), j)

        if speed_j.max() <= _STILL:  # one interval q -> q1, then at rest inside it
            interval(start, q, q1, latency + dt, 0)
            return best > clearance, float(best), where, 0.0
        moving = speed_j > _STILL
        A = float(np.min(self._a_max[moving] / speed_j[moving]))
        J = float(np.min(self._j_max[moving] / speed_j[moving]))
        room = np.where(qd1 > 0.0, model.q_max - q1, model.q_min - q1) / np.where(moving, qd1, 1.0)
        u_limit = float(np.min(room[moving]))
        tau = np.empty(n)
        T = 0.0
        for _ in range(cfg.torque_retries + 1):
            T = stop_time_of(A, J)
            if u_limit < 0.0 or u_limit < T / 2.0:
                return False, -np.inf, (-1, -1, -1), T
            best, where = np.inf, (-1, -1, -1)
            times = T * np.arange(s) / (s - 1)
            u, sig, acc = braking_profile(A, J, times)
            qs = np.vstack([q, q1[None, :] + u[:, None] * qd1[None, :]])  # (s + 1, n)
            for j in range(s - 1, -1, -1):  # the intervals, from the last back
                interval(capsule_table(model, qs[j]), qs[j], qs[j + 1], latency + dt + times[j], j)
                if best <= clearance:
                    return False, float(best), where, T
            fits = True
            for j in range(s):
                inverse_dynamics(model, qs[j + 1], sig[j] * qd1, acc[j] * qd1, out=tau)
                if np.any(np.abs(tau) / model.tau_max > 1.0):
                    fits = False
                    break
            if fits:
                return True, float(best), where, T
            A *= cfg.torque_backoff
        return False, -np.inf, (-1, -1, -1), T

    def _retreating(self, q: np.ndarray, qd_nom: np.ndarray, human: np.ndarray) -> bool:
        """``qd_nom`` moves away from the coworker to first order: the central difference of every
        robot-coworker capsule distance along it is >= 0 and that of the closest pair is above
        :data:`RETREAT_SPEED` (a motion tangential to the coworker is not a retreat); a command
        above ``qd_max`` is never a retreat (it is scaled into the limits instead)."""
        if float(np.max(np.abs(qd_nom))) <= _STILL or np.any(np.abs(qd_nom) > self.model.qd_max * (1.0 + _SPEED_TOL)):
            return False  # standing still, or too fast to let through unchecked
        h = self.dt
        query = self._query(human.shape[0])
        query.b[:] = human
        capsule_table(self.model, q, out=query.a)
        closest = query.run().index
        capsule_table(self.model, q + h * qd_nom, out=query.a)
        ahead = query.run().distances.copy()
        capsule_table(self.model, q - h * qd_nom, out=query.a)
        rate = (ahead - query.run().distances) / (2.0 * h)  # d/dt of each distance [m/s]
        return bool(np.all(rate >= -_RATE_TOL) and rate[closest] > RETREAT_SPEED)

    # ------------------------------------------------------------------ the step
    def step(
        self, q, qd, qd_nominal, human, tracked: int, latency: float, *, out: np.ndarray | None = None, reference=False
    ):
        """The command to execute this cycle and why.

        Parameters
        ----------
        q, qd : array_like, shape (n,)
            Measured joint positions [rad] and velocities [rad/s].
        qd_nominal : array_like, shape (n,)
            The controller's command [rad/s].
        human : array_like, shape (k, 7), k >= 1
            The coworker's perceived capsules (robot base frame) [m]; ``tracked`` (0 or 5) rows
            of the IMU-tracked upper body first (:func:`~safecobot.safety.capsule_speeds`).
        latency : float
            Age of ``human`` [s], >= 0 (scanner period, filter and stream delays, cycle).
        out : ndarray, shape (n,), optional
        reference : bool
            Decide with the plain-Python twin of the compiled kernel (tests, debugging; ~0.3-3 ms).

        Returns
        -------
        (ndarray (n,), ShieldInfo)
        """
        n = self.model.n
        if reference or not _plain(n, q, qd, qd_nominal, human, latency, out):
            q, qd, qd_nominal, human, latency, out = self._checked(q, qd, qd_nominal, human, latency, out)
        elif out is None:
            out = np.empty(n)
        qd_nom, h, lat = qd_nominal, human, latency
        speeds = self._speeds.get((h.shape[0], tracked))
        if speeds is None:  # validates tracked
            speeds = self._speeds[h.shape[0], tracked] = capsule_speeds(h.shape[0], tracked, self.config.occupancy)
        speed, margin = speeds
        info = ShieldInfo(latency=lat)

        if reference:
            info = self._decide_reference(q, qd, qd_nom, h, speed, margin, lat, out, info)
        else:
            info = self._decide(q, qd, qd_nom, h, speed, margin, lat, out, info)
        grid = 1 << self.config.iterations  # where the next cycle's scale search starts
        self._scales = (self._scales[1], round(info.alpha * grid))  # 0 after braking: probe the lowest first
        return out, info

    def _start(self) -> int:
        """Where the scale search starts: the last cycle's k moved on by its last change (-1: plain bisection)."""
        before, last = self._scales
        if last < 0:
            return -1
        return last if before < 0 else max(last + (last - before), 0)

    def _decide(self, q, qd, qd_nom, h, speed, margin, lat, out, info: ShieldInfo) -> ShieldInfo:
        """The compiled decision (plus the braking it may hand back)."""
        res = self._result
        self._settings[K.S_LATENCY] = lat
        self._settings[K.S_PRIOR] = self._start()
        model = self.model
        status = _DECIDE.entry(
            model.packed,
            model.capsule_pack,
            self._reach,
            model.gravity,
            self._limits,
            self._settings,
            q,
            qd,
            qd_nom,
            h,
            speed,
            margin,
            out,
            res,
        )
        if status:  # the kernel found NaN, infinity or a negative radius: the checked path names it
            self._checked(q, qd, qd_nom, h, lat, out)
            raise NonFiniteError("the shield's inputs hold NaN or infinite values")  # not reached
        where = (int(res[K.R_CAPSULE]), int(res[K.R_HUMAN]), int(res[K.R_SAMPLE]))
        info.retreating = bool(res[K.R_RETREAT])
        mode = int(res[K.R_MODE])
        if mode == K.MODE_BRAKING:
            return self._brake(q, qd, out, info, res[K.R_DMIN], where, speed)
        self._plan = None
        verified = bool(res[K.R_VERIFIED])
        return self._fill(info, MODES[mode], res[K.R_ALPHA], verified, res[K.R_DMIN], where, res[K.R_STOP], speed)

    def _checked(self, q, qd, qd_nominal, human, latency, out):
        """The inputs converted and checked; typed errors name what is wrong."""
        n = self.model.n
        q = finite_joint_vector(q, n, "q")
        qd = finite_joint_vector(qd, n, "qd")
        qd_nom = finite_joint_vector(qd_nominal, n, "qd_nominal")
        h = finite_array(human, (None, 7), "human")
        if h.shape[0] < 1:
            raise InputValueError("human needs at least one capsule (an empty cell has nothing to shield against)")
        if np.any(h[:, 6] < 0.0):
            raise InputValueError(f"human capsule radii (column 6) must be >= 0 m, got {h[:, 6].tolist()}")
        lat = finite_scalar(latency, "latency")
        if lat < 0.0:
            raise InputValueError(f"latency must be >= 0 s, got {lat}")
        out = np.empty(n) if out is None else check_out(out, (n,), "out")
        return q, qd, qd_nom, h, lat, out

    def _decide_reference(self, q, qd, qd_nom, h, speed, margin, lat, out, info: ShieldInfo) -> ShieldInfo:
        """The plain-Python twin of the compiled decision (same candidates, same comparisons)."""
        n = self.model.n
        passed, d, where, stop = self.evaluate(q, qd_nom, h, speed, margin, lat)
        retreat = False
        if not passed:
            retreat = self._retreating(q, qd_nom, h)
        info.retreating = retreat
        if passed or retreat:
            self._plan = None
            out[:] = qd_nom
            return self._fill(info, "free", 1.0, passed, d, where, stop, speed)
        k, best = self._scale_search_reference(q, qd_nom, h, speed, margin, lat)
        if k == 0:  # nothing above 0 passed: standing still must
            ok, *rest = self.evaluate(q, np.zeros(n), h, speed, margin, lat)
            best = (ok, *rest)
        if not best[0]:
            return self._brake(q, qd, out, info, best[1], best[2], speed)
        alpha = k / (1 << self.config.iterations)
        self._plan = None
        np.multiply(qd_nom, alpha, out=out)
        return self._fill(info, "scaled" if k > 0 else "stopped", alpha, True, best[1], best[2], best[3], speed)

    def _scale_search_reference(self, q, qd_nom, h, speed, margin, lat):
        """The kernel's scale search: the largest grid scale k / 2^iterations that passes, from the
        previous cycle's k by a probe, galloping up or down, then bisection (module docstring).
        Returns ``(k, evaluate's result for k)`` (k = 0: not checked)."""
        N = 1 << self.config.iterations
        checks: dict[int, tuple] = {}

        def ok(k: int) -> bool:
            checks[k] = self.evaluate(q, (k / N) * qd_nom, h, speed, margin, lat)
            return bool(checks[k][0])

        lo, hi = 0, N
        start = self._start()
        if start >= 0:
            k = min(max(start, 1), N - 1)
            step = 1
            if ok(k):
                lo = k
                while lo + step < hi:
                    if not ok(lo + step):
                        hi = lo + step
                        break
                    lo += step
                    step *= 2
            else:
                hi = k
                while hi - step > 0:
                    if ok(hi - step):
                        lo = hi - step
                        break
                    hi -= step
                    step *= 2
        while hi - lo > 1:
            k = (lo + hi) // 2
            if ok(k):
                lo = k
            else:
                hi = k
        return lo, checks.get(lo, (False, np.inf, (-1, -1, -1), 0.0))

    def _brake(self, q, qd, out, info: ShieldInfo, d: float, where, speed) -> ShieldInfo:
        """Follow the braking trajectory planned from the state of the first braking cycle.

        The plan is kept, in time, over consecutive braking cycles (re-planning from each measured
        state would restart the S-curve at zero deceleration every cycle and never stop); any
        cycle that passes the check again ends it.
        """
        if self._plan is None:
            over = float(np.max(np.abs(qd) / self.model.qd_max))
            if over > 1.0:  # a measured speed above the limits: brake along it from the limit speed
                qd = qd / over
            self._plan = braking_trajectory(self.model, q, qd, self.config.braking)
            self._plan_qd0, self._plan_t = qd.copy(), 0.0
        plan = self._plan
        t0, t1 = self._plan_t, self._plan_t + self.dt
        # the velocity that lands on the trajectory's position at the end of the cycle
        du = plan.path_position(t1) - plan.path_position(t0)
        np.multiply(self._plan_qd0, du / self.dt, out=out)
        self._plan_t = t1
        moving = float(np.max(np.abs(out))) > _STILL
        if not moving:
            out[:] = 0.0
        mode = "braking" if moving else "stopped"
        return self._fill(info, mode, 0.0, False, d, where, plan.stop_time, speed)

    @staticmethod
    def _fill(info: ShieldInfo, mode, alpha, verified, d, where, stop_time, speed) -> ShieldInfo:
        info.mode, info.alpha, info.verified = mode, float(alpha), bool(verified)
        info.d_min = float(d)  # -inf: the candidate could not brake within its limits
        info.limiting = where
        info.stop_time = float(stop_time)
        info.human_speed = float(speed[where[1]]) if where[1] >= 0 else 0.0
        return info


__all__ = ["MODES", "RETREAT_SPEED", "SafetyShield", "ShieldConfig", "ShieldInfo"]
