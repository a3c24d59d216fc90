"""Parameters of the collision-avoidance controller (thesis sec. 3.3.5), with units and equations.

The thesis gives the equations but no parameter values, and the author's public code has no
collision-avoidance demo (none of d0, d_cr, k1, k2, l1, l2, tau, K_p, K_i appears in it). The defaults
below are chosen here from what the thesis reports about its experiments (test 1: EEF at about
0.26 m/s along y, closest approach about 5 cm; test 2: the robot starts reacting when the walking
coworker is about 0.5 m away) and from the stability of the loop at 1 kHz; docs/avoidance.md
explains each choice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..errors import ConfigurationError


@dataclass(frozen=True)
class AvoidanceConfig:
    """Gains and limits of :class:`~safecobot.control.AvoidanceController`.

    All distances in m, velocities in m/s (Cartesian) or rad (joint), times in s, in the robot
    base frame. Equation numbers refer to the thesis, sec. 3.3.5.

    Attributes
    ----------
    dt : float
        Control period [s] (1 ms for the iiwa's servo interface). Integrates the quasi-integral
        term (Alg. 3.3) and advances the reshaping clock (Alg. 3.2).
    d1 : float
        Minimum size of the influence zone around the human capsules [m] (eq. 3.26):
        ``d0 = d1 - c_v v_rel`` while approaching (v_rel < 0), ``d0 = d1`` otherwise.
    c_v : float
        Growth of the influence zone with the approach speed [s] (eq. 3.26).
    d_cr : float
        Critical distance [m] below which the robot must not come (eqs. 3.25, 3.32, Alg. 3.3).
        Repulsion saturates at ``v_rep_max`` at and below it.
    k1 : float
        Distance-repulsion gain [m/s] (eq. 3.25): ``v_rep1 = k1 (d0 / (d_min - d_cr) - 1)``,
        i.e. v_rep1 = k1 where ``d_min - d_cr = d0 / 2``.
    k2 : float
        Velocity-repulsion (damping) gain [-] (eq. 3.27): ``v_rep2 = -c k2 v_rel`` while
        approaching. Must be < 1: the robot's own velocity is part of v_rel, and with k2 >= 1 the
        loop through the measured (or last commanded) joint velocity oscillates at the control rate.
    l1, l2 : float
        Proximity blend of the velocity repulsion [m] (eq. 3.28): c = 1 for ``d_min <= l1``,
        a raised cosine down to c = 0 at ``d_min = l2``, 0 beyond. ``0 <= l1 < l2``.
    v_rep_max : float
        Cap on the repulsion amplitude ``v_rep = v_rep1 + v_rep2`` [m/s] (not in the thesis:
        eq. 3.25 is singular at ``d_min = d_cr`` and negative below it).
    v_max : float
        Largest EEF speed during collision avoidance [m/s]. Caps the commanded EEF speed and,
        with ``a_max``, sets the reshaping time constant ``tau = v_max / (5 a_max)`` (Alg. 3.2).
    a_max : float
        Largest EEF acceleration during collision avoidance [m/s^2] (Alg. 3.2, tau).
    kp : float
        Proportional attraction gain K_p [1/s] (eq. 3.31): ``psi_p = -K_p e``.
    ki : float
        Quasi-integral gain K_i [1/s^2] (Alg. 3.3): ``psi_i <- psi_i - K_i e dt`` while
        ``d_min - d_cr > d0``. ``ki = kp^2 / 4`` makes the EEF loop critically damped.
    integral_max : float
        Bound on the norm of the quasi-integral term psi_i [m/s] (anti-windup for when the speed
        and joint limits, not the human, hold the EEF back). Not in the thesis.
    v_rel_filter : float
        Time constant of a first-order low-pass on v_rel before eqs. 3.26-3.27 [s]; 0 = none
        (the thesis). v_rel contains the robot's own velocity, so at 1 kHz the unfiltered
        loop ``qd -> v_rel -> v_rep -> qd`` is algebraic and chatters at the control rate (the
        real robot's dynamics filter it; a kinematic twin does not). Not in the thesis.
    damping : float
        Damping constant lambda of both damped-least-squares solves [m] (eqs. 3.33, 3.34).
    limit_zone : float
        Width of the slow-down zone inside each joint's position limits [rad]: the velocity
        towards a limit is bounded by ``qd_max * (distance to the limit) / limit_zone``, so a
        joint slows down to a stop at its limit and never passes it. Must be at least
        ``2 * qd_max * dt`` for every joint (checked by the controller).
    limit_margin : float
        The command stops this far [rad] inside each joint's position limits (the zone then ends
        there): the robot's position target runs ahead of the measured q the controller sees by
        the servo lag, and it is the target that must never pass a limit. Must be >= 0 and below
        half the smallest joint range (checked by the controller). Not in the thesis.
    """

    dt: float = 0.001
    d1: float = 0.10
    c_v: float = 0.35
    d_cr: float = 0.05
    k1: float = 0.08
    k2: float = 0.5
    l1: float = 0.15
    l2: float = 0.50
    v_rep_max: float = 0.5
    v_max: float = 0.5
    a_max: float = 1.0
    kp: float = 4.0
    ki: float = 4.0
    integral_max: float = 0.3
    v_rel_filter: float = 0.02
    damping: float = 0.05
    limit_zone: float = 0.1
    limit_margin: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigurationError(f"AvoidanceConfig.{f.name} must be a number, got {type(v).__name__}")
            if not math.isfinite(v):
                raise ConfigurationError(f"AvoidanceConfig.{f.name} must be finite, got {v}")
            object.__setattr__(self, f.name, float(v))
        positive = ("dt", "d1", "v_rep_max", "v_max", "a_max", "kp", "damping", "limit_zone")
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ConfigurationError(f"AvoidanceConfig.{name} must be > 0, got {getattr(self, name)}")
        for name in ("c_v", "d_cr", "k1", "ki", "integral_max", "l1", "v_rel_filter", "limit_margin"):
            if getattr(self, name) < 0.0:
                raise ConfigurationError(f"AvoidanceConfig.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.k2 < 1.0:
            raise ConfigurationError(f"AvoidanceConfig.k2 must lie in [0, 1) (see its docstring), got {self.k2}")
        if not self.l1 < self.l2:
            raise ConfigurationError(f"AvoidanceConfig needs l1 < l2 (eq. 3.28), got l1={self.l1}, l2={self.l2}")

    @property
    def tau(self) -> float:
        """Reshaping time constant [s]: ``v_max / (5 a_max)`` (Alg. 3.2)."""
        return self.v_max / (5.0 * self.a_max)


__all__ = ["AvoidanceConfig"]
