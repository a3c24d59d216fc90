"""The fail-safe braking's S-curve in scalar arithmetic: one implementation for the shield's kernel
and for :mod:`.braking` (the path speed falls from 1 to 0 with path deceleration A and jerk J)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def braking_phases(A, J):
    """(ramp time, constant time) [s] of the S-curve of path speed from 1 to 0, path deceleration A
    and jerk J (J limits first: a triangular deceleration peaking at sqrt(J))."""
    if A * A / J >= 1.0:
        return 1.0 / math.sqrt(J), 0.0
    return A / J, (1.0 - A * A / J) / A


@njit(cache=True)
def braking_profile(A, J, t):
    """(u, sigma, sigma') of the S-curve at t [s] (clipped to [0, T]): path position, speed, acceleration."""
    t1, t2 = braking_phases(A, J)
    a_peak = J * t1
    T = 2.0 * t1 + t2
    t = min(max(t, 0.0), T)
    s1, u1 = 1.0 - 0.5 * J * t1 * t1, t1 - J * t1**3 / 6.0
    s2, u2 = s1 - a_peak * t2, u1 + s1 * t2 - 0.5 * a_peak * t2 * t2
    if t <= t1:
        return t - J * t**3 / 6.0, max(1.0 - 0.5 * J * t * t, 0.0), -J * t
    if t <= t1 + t2:
        tau = t - t1
        return u1 + s1 * tau - 0.5 * a_peak * tau * tau, max(s1 - a_peak * tau, 0.0), -a_peak
    tau = t - t1 - t2
    u = u2 + s2 * tau - 0.5 * a_peak * tau * tau + J * tau**3 / 6.0
    return u, max(s2 - a_peak * tau + 0.5 * J * tau * tau, 0.0), -a_peak + J * tau


__all__ = ["braking_phases", "braking_profile"]
