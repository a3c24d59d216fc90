"""The power-and-force-limiting shield: where separation cannot be kept, contact only below Annex A.

:class:`PflShield` wraps the speed-and-separation :class:`~.shield.SafetyShield` (its public API
only, as a subclass) and decides each cycle:

1. The SSM shield runs first. A command it passes unscaled (mode ``free``, alpha 1) is executed
   as it is: separation holds, no contact is possible, PFL has nothing to check.
2. Otherwise the PFL check looks for the largest scale ``alpha`` in [0, 1] of the nominal
   command ``qd_nom`` such that every contact the robot could make stays a permissible transient
   contact (ISO/TS 15066 5.5.5, Annex A.5). For a candidate ``qd1 = alpha qd_nom``:

   - **Contacts within reach.** Robot capsule i and coworker capsule j *could touch* if, on the
     candidate's own check (one cycle of ``qd1``, then the fail-safe braking, :mod:`.braking`),
     the swept capsule i meets the reachable occupancy of j (:mod:`.occupancy`, the SSM shield's
     speeds and margins) at the same instant in any interval -- the SSM test, pair by pair. A pair
     that stays apart cannot touch within the stopping horizon and is not checked.
   - **The contact.** The closest points of capsule i and of the *perceived* capsule j at the
     current ``q`` give the robot's surface point ``p``, the unit normal ``n`` (robot towards
     human) and where on j's axis the contact lies; an upright capsule (torso, an untracked
     person) presents the ``head`` zone from ``head_from`` down by the occupancy's growth over
     the horizon (:func:`~.body_regions.contact_zones`: the head may bend down that far).
   - **The closing speed** ``v_c = max(alpha (J_v(p) qd_nom) . n, 0) + v_h(j)``: the robot
     point's speed towards the capsule plus the human's assumed speed towards it (the occupancy's
     ``v_max``, or :attr:`PflConfig.human_speed`): the worst relative speed, head on. The robot
     term counts only when it approaches (a robot moving away still meets a human running
     into it at ``v_h`` once it has braked); ``J_v(p) qd . n`` is the velocity of the capsule's
     axis point along n (the radius part, ``omega x r n``, has no component along n).
   - **The limit** ``v_rel,max`` of the zone's regions (:func:`~.pfl.pfl_speed_limits`, A.5: the
     smallest over the regions the zone can present; the transient limits, twice Table A.2; the
     robot's effective mass ``(n^T J_v M^-1 J_v^T n)^-1`` from its dynamics at ``q`` plus the
     payload). Head and face: 0, never passed.

   The candidate passes if ``v_c <= v_rel,max`` for every pair within reach and no pair within
   reach presents the head. ``alpha = 1`` is tried first, then the largest alpha the contacts
   of that try allow (the closing speed is linear in alpha), then -- if standing still passes --
   bisection below it (a slower command may keep a capsule out of reach); only a scale that
   passed is returned.
3. The PFL command replaces the SSM decision only when it moves faster (a larger alpha than the
   SSM scale; any alpha > 0 over SSM braking). Otherwise the SSM decision stands -- in particular
   wherever a contact could meet the head, and wherever the human's assumed speed alone already
   exceeds the region's limit. After a PFL-approved cycle, a cycle that neither passes brakes on
   this shield's own fail-safe trajectory from the measured state (the SSM shield's plan may date
   from before the PFL motion).

**Assumptions (what the check does not cover).** Transient contacts only: a contact that clamps
a body part (against the table, a fixture, the robot itself) is not checked (quasi-static limits,
Table A.2, would apply). The relative speed is taken at the closest points of the current
configuration, with the robot at the commanded velocity: the braking trajectory only slows the
robot along its path, but the contact point and its mass may move as the robot does. The
effective mass is that of the model's rigid links at ``q`` (no reflected rotor inertia, which
only raises it; a point payload at the TCP). The contact area of the pressure limit is
:data:`~.pfl.CONTACT_AREA` unless configured. Human speeds within the assumed maxima, perception
within its margins, as for SSM. Not a certified safety function (docs/safety.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from .._settings import number
from ..errors import ConfigurationError
from ..geometry import pairwise_packed
from ..kinematics import capsule_table
from ..perception.anthropometry import body_dimensions
from ..robots.model import RobotModel
from .body_regions import REGION_NAMES, head_start, table_zones
from .braking import BrakingTrajectory, braking_trajectory, swept_capsules, swept_reach
from .occupancy import capsule_speeds, reachable_occupancy
from .pfl import CONTACT_AREA, capsule_pair_limits
from .shield import SafetyShield, ShieldConfig, ShieldInfo

# the robot stands still below this joint speed [rad/s] (as shield.py)
_STILL = 1e-9
# time step of the central difference that gives the robot points' velocities [s]
_H = 1e-5
# round-off allowance on the comparison v_c <= v_rel,max [m/s]
_SPEED_TOL = 1e-9


def smallest_head_start() -> float:
    """The lowest ``head_from`` [m] of the tabulated bodies (P5/P50/P95, male and female): the
    conservative default when the coworker's body is not known (a lower head start marks more of
    an upright capsule as head)."""
    starts = []
    for sex in ("male", "female"):
        for percentile in (5, 50, 95):
            d = body_dimensions(percentile, sex)
            starts.append(head_start(d.stature, d.acromial_height, d.trochanterion_height, d.torso_radius))
    return min(starts)


@dataclass(frozen=True)
class PflConfig:
    """Settings of the PFL check (SI units).

    Attributes
    ----------
    head_from : float or None
        Where the head begins on an upright capsule's axis [m] (:func:`~.body_regions.head_start`),
        >= 0; None: :func:`smallest_head_start`.
    payload : float
        Point mass at the TCP [kg], >= 0 (tool and workpiece).
    contact_area : float
        Area of the pressure limit [m^2], > 0.
    human_speed : float or None
        The human's speed towards the robot at a contact [m/s], >= 0; None: the occupancy's
        ``v_max`` of each capsule (the worst case, the default).
    """

    head_from: float | None = None
    payload: float = 0.0
    contact_area: float = CONTACT_AREA
    human_speed: float | None = None

    def __post_init__(self) -> None:
        if self.head_from is not None:
            number("PflConfig.head_from [m]", self.head_from, low=0.0)
        number("PflConfig.payload [kg]", self.payload, low=0.0)
        number("PflConfig.contact_area [m^2]", self.contact_area, low=0.0, low_open=True)
        if self.human_speed is not None:
            number("PflConfig.human_speed [m/s]", self.human_speed, low=0.0)


@dataclass
class PflVerdict:
    """The PFL check of one step.

    Attributes
    ----------
    checked : bool
        The check ran (False when the SSM shield passed the command unscaled).
    applied : bool
        The executed command is the PFL one (it moves faster than the SSM decision).
    alpha : float
        Largest scale that passed the PFL check (0 when none did).
    contacts : int
        Robot-coworker capsule pairs within reach for that scale (or the last one tried).
    region : str
        Body region (:data:`~.body_regions.REGION_NAMES`) of the limiting contact: the one with
        the least headroom ``v_rel,max - v_c``; "" without contacts.
    limit : float
        Its ``v_rel,max`` [m/s] (inf without contacts).
    speed : float
        Its worst closing speed ``v_c`` [m/s].
    pair : tuple of int
        (robot capsule, coworker capsule) of the limiting contact; (-1, -1) without.
    """

    checked: bool = False
    applied: bool = False
    alpha: float = 0.0
    contacts: int = 0
    region: str = ""
    limit: float = float("inf")
    speed: float = 0.0
    pair: tuple[int, int] = (-1, -1)


@dataclass
class PflShieldInfo(ShieldInfo):
    """The SSM shield's :class:`~.shield.ShieldInfo` of the executed decision plus :attr:`pfl`.

    ``mode`` stays one of :data:`~.shield.MODES` (a PFL command is ``free`` at alpha 1,
    ``scaled`` below); ``verified`` is True for a PFL command (it passed the PFL check).
    """

    pfl: PflVerdict = field(default_factory=PflVerdict)


_SHIELD_FIELDS = tuple(f.name for f in fields(ShieldInfo))


class PflShield(SafetyShield):
    """Power-and-force-limiting shield around the SSM shield (module docstring).

    A :class:`~.shield.SafetyShield` (the cell loop takes either) whose :meth:`step` builds on the
    SSM decision of ``SafetyShield.step``; it uses only the SSM shield's public interface.

    Parameters
    ----------
    model : RobotModel
    config : ShieldConfig, optional
        The SSM shield's settings (occupancy, braking, bisection steps, clearance); the PFL check
        uses the same occupancy, braking, clearance and number of bisection steps.
    dt : float
        Control cycle [s], > 0.
    pfl : PflConfig, optional
    """

    def __init__(
        self, model: RobotModel, config: ShieldConfig | None = None, dt: float = 0.01, pfl: PflConfig | None = None
    ) -> None:
        super().__init__(model, config, dt)
        self.pfl = PflConfig() if pfl is None else pfl
        if not isinstance(self.pfl, PflConfig):
            raise ConfigurationError(f"pfl must be a PflConfig, got {type(self.pfl).__name__}")
        self.head_from = smallest_head_start() if self.pfl.head_from is None else float(self.pfl.head_from)
        self._pfl_reach = swept_reach(model)
        self._pfl_plan: BrakingTrajectory | None = None  # this shield's own braking after a PFL motion
        self._pfl_qd0 = np.zeros(model.n)
        self._pfl_t = 0.0
        self._pfl_moved = False  # the last executed command was a PFL one

    # ------------------------------------------------------------------ the PFL check
    def within_reach(self, q, qd1, human, speed, margin, latency: float) -> tuple[np.ndarray, float]:
        """Pairs (c, k) of bool that could touch with candidate ``qd1`` (the SSM check pair by pair)
        and the candidate's braking time T_s [s]; every pair if the candidate cannot brake."""
        q1 = q + self.dt * qd1
        plan = braking_trajectory(self.model, q1, qd1, self.config.braking)
        c, k = self.model.capsule_pack.shape[0], human.shape[0]
        if not plan.feasible:
            return np.ones((c, k), dtype=bool), float(plan.stop_time)
        s = plan.times.shape[0]
        qs = np.empty((s + 1, self.model.n))
        qs[0] = q
        qs[1:] = plan.q
        sweep = swept_capsules(self.model, qs, reach=self._pfl_reach)[:s]  # interval j: sample j -> j + 1
        occupancy = reachable_occupancy(human, speed, margin, latency + self.dt + plan.times)
        reach = np.zeros((c, k), dtype=bool)
        for j in range(s):
            reach |= _distances(sweep[j], occupancy[j]) <= self.config.clearance
        return reach, float(plan.stop_time)

    def check(self, q, qd_nom, alpha: float, human, tracked: int, latency: float) -> tuple[bool, PflVerdict, float]:
        """The PFL test of ``alpha qd_nom`` (module docstring) on checked inputs.

        Returns ``(passed, verdict, alpha_allowed)``: ``alpha_allowed`` is the largest scale the
        contacts of this try allow (-1 when even standing still exceeds a limit).
        """
        k = human.shape[0]
        speed, margin = capsule_speeds(k, tracked, self.config.occupancy)
        reach, stop = self.within_reach(q, alpha * qd_nom, human, speed, margin, latency)
        verdict = PflVerdict(checked=True, alpha=0.0, contacts=int(reach.sum()))
        if not reach.any():
            return True, verdict, 1.0
        growth = margin + speed * (latency + self.dt + stop)  # how far the head may bend down
        lim = capsule_pair_limits(
            self.model,
            q,
            human,
            table_zones(k, tracked),
            self.head_from,
            margin=growth,
            payload=self.pfl.payload,
            contact_area=self.pfl.contact_area,
        )
        rate = self._pfl_approach_rates(q, qd_nom, lim.point, lim.normal)  # (c, k) [m/s] at alpha 1
        v_h = speed if self.pfl.human_speed is None else np.full(k, self.pfl.human_speed)
        closing = np.maximum(alpha * rate, 0.0) + v_h[None, :]
        head = reach & (lim.speed <= 0.0)  # head and face: refused whatever the speeds (even both at rest)
        headroom = np.where(reach, np.where(head, -np.inf, lim.speed - closing), np.inf)
        i, j = np.unravel_index(int(np.argmin(headroom)), headroom.shape)
        verdict.region = REGION_NAMES[int(lim.region[i, j])]
        verdict.limit, verdict.speed, verdict.pair = float(lim.speed[i, j]), float(closing[i, j]), (int(i), int(j))
        passed = bool(headroom[i, j] >= -_SPEED_TOL)
        # largest scale these contacts allow: alpha rate <= limit - v_h where the robot approaches
        slack = np.where(reach, lim.speed - v_h[None, :], np.inf)
        if head.any() or float(np.min(slack)) < 0.0:
            return passed, verdict, -1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = np.where(reach & (rate > 0.0), slack / np.where(rate > 0.0, rate, 1.0), np.inf)
        return passed, verdict, float(min(1.0, np.min(bound)))

    def _pfl_approach_rates(self, q, qd_nom, point, normal) -> np.ndarray:
        """``(J_v(p) qd_nom) . n`` (c, k) [m/s] for the robot surface points ``point`` (c, k, 3) on
        their capsules' axes (central difference of the capsule table along ``qd_nom``)."""
        now = capsule_table(self.model, q)
        ahead = capsule_table(self.model, q + _H * qd_nom)
        behind = capsule_table(self.model, q - _H * qd_nom)
        a, b, r = now[:, None, 0:3], now[:, None, 3:6], now[:, None, 6:7]
        axis = point - r * normal  # the closest axis point
        ab = b - a
        length2 = np.sum(ab * ab, axis=-1)
        s = np.where(length2 > 0.0, np.sum((axis - a) * ab, axis=-1) / np.where(length2 > 0.0, length2, 1.0), 0.0)
        s = np.clip(s, 0.0, 1.0)[..., None]
        va = (ahead[:, None, 0:3] - behind[:, None, 0:3]) / (2.0 * _H)
        vb = (ahead[:, None, 3:6] - behind[:, None, 3:6]) / (2.0 * _H)
        return np.sum(((1.0 - s) * va + s * vb) * normal, axis=-1)

    def _pfl_search(self, q, qd_nom, human, tracked: int, latency: float) -> PflVerdict:
        """The largest passing scale (module docstring, step 2); ``alpha`` 0 and not passed if none."""
        passed, verdict, allowed = self.check(q, qd_nom, 1.0, human, tracked, latency)
        if passed:
            verdict.alpha = 1.0
            return verdict
        hi = 1.0
        if allowed > 0.0:
            ok, v, _ = self.check(q, qd_nom, allowed, human, tracked, latency)
            if ok:
                v.alpha = allowed
                return v
            hi = allowed
        # a slower command may keep a capsule (the head) out of reach: standing still must pass first
        ok, v, _ = self.check(q, qd_nom, 0.0, human, tracked, latency)
        if not ok:
            return v
        lo, best = 0.0, None
        for _ in range(self.config.iterations):
            mid = 0.5 * (lo + hi)
            ok, v, _ = self.check(q, qd_nom, mid, human, tracked, latency)
            if ok:
                lo, best = mid, v
                best.alpha = mid
            else:
                hi, verdict = mid, v
        return verdict if best is None else best

    # ------------------------------------------------------------------ the step
    def step(
        self, q, qd, qd_nominal, human, tracked: int, latency: float, *, out: np.ndarray | None = None, reference=False
    ):
        """The command to execute this cycle and why; arguments as :meth:`SafetyShield.step`
        (``reference`` selects the SSM decision's plain-Python twin; the PFL check is Python).

        Returns
        -------
        (ndarray (n,), PflShieldInfo)
        """
        out, sinfo = super().step(q, qd, qd_nominal, human, tracked, latency, out=out, reference=reference)
        info = PflShieldInfo(**{name: getattr(sinfo, name) for name in _SHIELD_FIELDS})
        if sinfo.mode == "free" and sinfo.alpha == 1.0:
            self._pfl_end_braking()
            return out, info
        qv, qdv = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        qd_nom, h = np.asarray(qd_nominal, dtype=float), np.asarray(human, dtype=float)
        verdict = self._pfl_search(qv, qd_nom, h, tracked, float(latency))
        info.pfl = verdict
        ssm_moves = sinfo.mode in ("free", "scaled") or (sinfo.mode == "stopped" and sinfo.verified)
        if verdict.alpha > 0.0 and (not ssm_moves or verdict.alpha > sinfo.alpha):
            np.multiply(qd_nom, verdict.alpha, out=out)
            verdict.applied = True
            info.mode = "free" if verdict.alpha == 1.0 else "scaled"
            info.alpha, info.verified = verdict.alpha, True
            self._pfl_end_braking()
            self._pfl_moved = True
            return out, info
        if ssm_moves:
            self._pfl_end_braking()
            return out, info
        if self._pfl_moved or self._pfl_plan is not None:  # braking after a PFL motion: from the measured state
            self._pfl_follow_braking(qv, qdv, out, info)
        return out, info

    def _pfl_end_braking(self) -> None:
        self._pfl_plan, self._pfl_moved = None, False

    def _pfl_follow_braking(self, q: np.ndarray, qd: np.ndarray, out: np.ndarray, info: PflShieldInfo) -> None:
        """Follow this shield's fail-safe trajectory, planned at the first braking cycle after a PFL
        motion and kept in time over the following ones (as the SSM shield does with its own)."""
        if self._pfl_plan is None:
            over = float(np.max(np.abs(qd) / self.model.qd_max))
            if over > 1.0:  # a measured speed above the limits: brake along it from the limit speed
                qd = qd / over
            self._pfl_plan = braking_trajectory(self.model, q, qd, self.config.braking)
            self._pfl_qd0, self._pfl_t = qd.copy(), 0.0
        self._pfl_moved = False
        plan = self._pfl_plan
        t0, t1 = self._pfl_t, self._pfl_t + self.dt
        du = plan.path_position(t1) - plan.path_position(t0)  # lands on the trajectory at the cycle's end
        np.multiply(self._pfl_qd0, du / self.dt, out=out)
        self._pfl_t = t1
        moving = float(np.max(np.abs(out))) > _STILL
        if not moving:
            out[:] = 0.0
        info.mode, info.alpha, info.verified = ("braking" if moving else "stopped"), 0.0, False
        info.stop_time = float(plan.stop_time)


def _distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Signed distances (ka, kb) [m] between the capsules of tables a (ka, 7) and b (kb, 7)."""
    return pairwise_packed(a, b).distances.copy()


__all__ = ["PflConfig", "PflShield", "PflShieldInfo", "PflVerdict", "smallest_head_start"]
