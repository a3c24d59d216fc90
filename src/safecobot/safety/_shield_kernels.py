"""The compiled shield decision: candidate checks, the retreat test and the scale search in one kernel.

The compiled twin of :meth:`safecobot.safety.SafetyShield.evaluate` and the decision part of its
``step`` (same profile, same samples, same comparisons; tests hold the two equal). Inputs are
checked by the Python wrapper; this kernel only computes.

``settings`` (float64): S_DT, S_SAMPLES, S_RETRIES, S_BACKOFF, S_CLEARANCE, S_ITERATIONS,
S_LATENCY, S_PRIOR (the grid scale k the search starts from, -1: plain bisection). ``lim`` (6, n): the joint
limits (L_*). ``result`` (float64, RESULT_LEN): R_MODE
(0 free, 1 scaled, 2 needs braking, 3 stopped), R_ALPHA, R_VERIFIED, R_RETREAT, R_DMIN, R_STOP,
R_CAPSULE, R_HUMAN, R_SAMPLE.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernel_call import NEGATIVE, NONFINITE, OK
from ..dynamics._rnea_kernels import rnea_from_frames
from ..geometry._segment_kernels import closest_params
from ..kinematics._kernels import all_finite, capsules_from_frames, frames_into
from ._braking_kernels import braking_phases as _phases
from ._braking_kernels import braking_profile as _profile

S_DT, S_SAMPLES, S_RETRIES, S_BACKOFF, S_CLEARANCE, S_ITERATIONS, S_LATENCY, S_PRIOR = range(8)
SETTINGS_LEN = 8
R_MODE, R_ALPHA, R_VERIFIED, R_RETREAT, R_DMIN, R_STOP, R_CAPSULE, R_HUMAN, R_SAMPLE = range(9)
RESULT_LEN = 9
#: Rows of ``lim`` (6, n): tau_max [N m], q_min, q_max [rad], a_max [rad/s^2], j_max [rad/s^3], qd_max [rad/s].
L_TAU, L_QMIN, L_QMAX, L_AMAX, L_JMAX, L_QDMAX = range(6)
MODE_FREE, MODE_SCALED, MODE_BRAKING, MODE_STOPPED = 0, 1, 2, 3

# the same constants as braking.py / shield.py
_STILL = 1e-9
_RETREAT_SPEED = 1e-3
_RATE_TOL = 1e-9
_SPEED_TOL = 1e-9


@njit(cache=True)
def _capsule_gap(A, i, B, j):
    """Signed distance of capsule rows A[i] and B[j] (start, end, radius)."""
    yx, yy, yz = A[i, 0] - B[j, 0], A[i, 1] - B[j, 1], A[i, 2] - B[j, 2]
    six, siy, siz = A[i, 3] - A[i, 0], A[i, 4] - A[i, 1], A[i, 5] - A[i, 2]
    sjx, sjy, sjz = B[j, 3] - B[j, 0], B[j, 4] - B[j, 1], B[j, 5] - B[j, 2]
    s, t = closest_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz)
    dx, dy, dz = yx + s * six - t * sjx, yy + s * siy - t * sjy, yz + s * siz - t * sjz
    return math.sqrt(dx * dx + dy * dy + dz * dz) - A[i, 6] - B[j, 6]


@njit(cache=True)
def _sphere_gap(A, i, B, j):
    """A lower bound of ``_capsule_gap``: the gap of the spheres around the two capsules."""
    dx = 0.5 * (A[i, 0] + A[i, 3] - B[j, 0] - B[j, 3])
    dy = 0.5 * (A[i, 1] + A[i, 4] - B[j, 1] - B[j, 4])
    dz = 0.5 * (A[i, 2] + A[i, 5] - B[j, 2] - B[j, 5])
    la = 0.5 * math.sqrt((A[i, 3] - A[i, 0]) ** 2 + (A[i, 4] - A[i, 1]) ** 2 + (A[i, 5] - A[i, 2]) ** 2)
    lb = 0.5 * math.sqrt((B[j, 3] - B[j, 0]) ** 2 + (B[j, 4] - B[j, 1]) ** 2 + (B[j, 5] - B[j, 2]) ** 2)
    return math.sqrt(dx * dx + dy * dy + dz * dz) - la - lb - A[i, 6] - B[j, 6]


@njit(cache=True)
def _interval(table, occ, human, speed, margin, t_occ, best, j):
    """Compare the swept robot capsules ``table`` with the occupancy at ``t_occ``; keep the closest
    pair in best[0..3] (bounding spheres first: a pair that cannot beat the best so far is skipped)."""
    k = human.shape[0]
    for b in range(k):
        for r in range(6):
            occ[b, r] = human[b, r]
        occ[b, 6] = human[b, 6] + margin[b] + speed[b] * t_occ
    for a in range(table.shape[0]):
        for b in range(k):
            if _sphere_gap(table, a, occ, b) >= best[0]:
                continue
            d = _capsule_gap(table, a, occ, b)
            if d < best[0]:
                best[0], best[1], best[2], best[3] = d, a, b, j


@njit(cache=True)
def _candidate(P, caps, reach, g, lim, settings, q, qd1, human, speed, margin, best):
    """Check one candidate (one cycle at qd1, then brake); fill best[0..4] = (d_min, capsule, human,
    sample, stop time) and return whether it passed.

    The intervals first, from the last back to the first (a failed one fails the candidate at
    once), then the torques at every sample on the same frames (shield docstring).
    """
    n = q.shape[0]
    tau_max, q_min, q_max, a_max, j_max = lim[L_TAU], lim[L_QMIN], lim[L_QMAX], lim[L_AMAX], lim[L_JMAX]
    dt = settings[S_DT]
    s = int(settings[S_SAMPLES])
    clearance = settings[S_CLEARANCE]
    latency = settings[S_LATENCY]
    q1 = np.empty(n)
    for i in range(n):
        q1[i] = q[i] + dt * qd1[i]
    vmax = 0.0
    for i in range(n):
        vmax = max(vmax, abs(qd1[i]))
    best[0], best[1], best[2], best[3], best[4] = np.inf, -1.0, -1.0, -1.0, 0.0
    qd_max = lim[L_QDMAX]
    for i in range(n):
        if abs(qd1[i]) > qd_max[i] * (1.0 + _SPEED_TOL):
            best[0], best[4] = -np.inf, np.inf
            return False
    c = caps.shape[0]
    table = np.empty((c, 7))  # the robot capsules at an interval's start, swept over it
    occ = np.empty((human.shape[0], 7))
    if vmax <= _STILL:
        # standing (all but): one interval q -> q1, then rest at q1 inside it; times are all 0
        R = np.empty((n, 3, 3))
        p = np.empty((n, 3))
        frames_into(P, q, R, p)
        capsules_from_frames(R, p, caps, table)
        for a in range(c):
            grow = 0.0
            for i in range(n):
                grow += abs(q1[i] - q[i]) * reach[a, i]
            table[a, 6] += grow
        _interval(table, occ, human, speed, margin, latency + dt, best, 0)
        return best[0] > clearance
    # ---- the braking profile (braking.braking_trajectory)
    A, J = np.inf, np.inf
    u_limit = np.inf
    for i in range(n):
        v = abs(qd1[i])
        if v > _STILL:
            A = min(A, a_max[i] / v)
            J = min(J, j_max[i] / v)
            room = (q_max[i] - q1[i]) / qd1[i] if qd1[i] > 0.0 else (q_min[i] - q1[i]) / qd1[i]
            u_limit = min(u_limit, room)
    retries = int(settings[S_RETRIES])
    backoff = settings[S_BACKOFF]
    tau = np.empty(n)
    vel = np.empty(n)
    acc = np.empty(n)
    Q = np.empty((s + 1, n))  # q, q1, the braking samples 1 .. s-1
    Rs = np.empty((s + 1, n, 3, 3))  # their frames
    ps = np.empty((s + 1, n, 3))
    sig = np.empty(s)
    dec = np.empty(s)
    times = np.empty(s)
    for i in range(n):
        Q[0, i] = q[i]
    frames_into(P, q, Rs[0], ps[0])
    T = 0.0
    for _ in range(retries + 1):
        t1, t2 = _phases(A, J)
        T = 2.0 * t1 + t2
        if u_limit < 0.0 or u_limit < T / 2.0:
            best[0], best[1], best[2], best[3], best[4] = -np.inf, -1.0, -1.0, -1.0, T
            return False
        best[0], best[1], best[2], best[3], best[4] = np.inf, -1.0, -1.0, -1.0, T
        for j in range(s):
            times[j] = T * j / (s - 1)
            u, sig[j], dec[j] = _profile(A, J, times[j])
            for i in range(n):
                Q[j + 1, i] = q1[i] + u * qd1[i]
        # interval j: Q[j] -> Q[j+1] against the occupancy at its end, from the last back
        for j in range(s - 1, -1, -1):
            if j > 0:
                frames_into(P, Q[j], Rs[j], ps[j])
            capsules_from_frames(Rs[j], ps[j], caps, table)
            for r in range(c):
                grow = 0.0
                for i in range(n):
                    grow += abs(Q[j + 1, i] - Q[j, i]) * reach[r, i]
                table[r, 6] += grow
            _interval(table, occ, human, speed, margin, latency + dt + times[j], best, j)
            if best[0] <= clearance:
                return False
        # the torques at every sample (eq. 5.1 by RNEA) on the same frames
        frames_into(P, Q[s], Rs[s], ps[s])
        fits = True
        for j in range(s):
            for i in range(n):
                vel[i] = sig[j] * qd1[i]
                acc[i] = dec[j] * qd1[i]
            rnea_from_frames(P, Rs[j + 1], ps[j + 1], vel, acc, g, tau)
            for i in range(n):
                if abs(tau[i]) / tau_max[i] > 1.0:
                    fits = False
            if not fits:
                break
        if fits:
            return True
        A *= backoff
    best[0], best[1], best[2], best[3], best[4] = -np.inf, -1.0, -1.0, -1.0, T
    return False


@njit(cache=True)
def _retreating(P, caps, q, qd_nom, human, dt, qd_max):
    """Central-difference retreat test of shield._retreating."""
    n = q.shape[0]
    vmax = 0.0
    for i in range(n):
        vmax = max(vmax, abs(qd_nom[i]))
        if abs(qd_nom[i]) > qd_max[i] * (1.0 + _SPEED_TOL):
            return False
    if vmax <= _STILL:
        return False
    c, k = caps.shape[0], human.shape[0]
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    table = np.empty((c, 7))
    qq = np.empty(n)
    d = np.empty((3, c, k))
    for side in range(3):  # now, ahead, behind
        h = (0.0, dt, -dt)[side]
        for i in range(n):
            qq[i] = q[i] + h * qd_nom[i]
        frames_into(P, qq, R, p)
        capsules_from_frames(R, p, caps, table)
        for a in range(c):
            for b in range(k):
                d[side, a, b] = _capsule_gap(table, a, human, b)
    ca, cb, dmin = 0, 0, np.inf
    for a in range(c):
        for b in range(k):
            if d[0, a, b] < dmin:
                dmin, ca, cb = d[0, a, b], a, b
    for a in range(c):
        for b in range(k):
            if (d[1, a, b] - d[2, a, b]) / (2.0 * dt) < -_RATE_TOL:
                return False
    return (d[1, ca, cb] - d[2, ca, cb]) / (2.0 * dt) > _RETREAT_SPEED


@njit(cache=True)
def _scale_search(P, caps, reach, g, lim, settings, q, qd_nom, human, speed, margin, best):
    """The largest grid scale k / 2^iterations (k < 2^iterations: the nominal command failed) that
    passes, found from the guess S_PRIOR by a probe, galloping and bisection; returns k, best[]
    holding the passing candidate's check (k = 0: not checked)."""
    n = q.shape[0]
    N = 1 << int(settings[S_ITERATIONS])
    prior = int(settings[S_PRIOR])
    cand = np.empty(n)
    trial = np.empty(5)
    lo, hi = 0, N  # lo passes (or is 0, unchecked), hi fails (N: the nominal command)
    if prior >= 0:
        k = min(max(prior, 1), N - 1)
        for i in range(n):
            cand[i] = (k / N) * qd_nom[i]
        if _candidate(P, caps, reach, g, lim, settings, q, cand, human, speed, margin, trial):
            lo = k
            for r in range(5):
                best[r] = trial[r]
            step = 1
            while lo + step < hi:  # gallop up
                k = lo + step
                for i in range(n):
                    cand[i] = (k / N) * qd_nom[i]
                if not _candidate(P, caps, reach, g, lim, settings, q, cand, human, speed, margin, trial):
                    hi = k
                    break
                lo = k
                for r in range(5):
                    best[r] = trial[r]
                step *= 2
        else:
            hi = k
            step = 1
            while hi - step > 0:  # gallop down
                k = hi - step
                for i in range(n):
                    cand[i] = (k / N) * qd_nom[i]
                if _candidate(P, caps, reach, g, lim, settings, q, cand, human, speed, margin, trial):
                    lo = k
                    for r in range(5):
                        best[r] = trial[r]
                    break
                hi = k
                step *= 2
    while hi - lo > 1:  # bisection on the grid
        k = (lo + hi) // 2
        for i in range(n):
            cand[i] = (k / N) * qd_nom[i]
        if _candidate(P, caps, reach, g, lim, settings, q, cand, human, speed, margin, trial):
            lo = k
            for r in range(5):
                best[r] = trial[r]
        else:
            hi = k
    return lo


@njit(cache=True)
def shield_decision_kernel(P, caps, reach, g, lim, settings, q, qd, qd_nom, human, speed, margin, cmd, result):
    """Decide this cycle's command: cmd (n,) and result (RESULT_LEN,); MODE_BRAKING leaves cmd to the caller.

    Returns NONFINITE if q, qd, qd_nom or human hold NaN or infinity, NEGATIVE for a negative
    human radius, else OK (shapes are the caller's guarantee).
    """
    n = q.shape[0]
    if not (all_finite(q) and all_finite(qd) and all_finite(qd_nom)):
        return NONFINITE
    for b in range(human.shape[0]):
        if not all_finite(human[b]):
            return NONFINITE
        if human[b, 6] < 0.0:
            return NEGATIVE
    best = np.empty(5)
    passed = _candidate(P, caps, reach, g, lim, settings, q, qd_nom, human, speed, margin, best)
    retreat = False
    if not passed:
        retreat = _retreating(P, caps, q, qd_nom, human, settings[S_DT], lim[L_QDMAX])
    result[R_RETREAT] = 1.0 if retreat else 0.0
    if passed or retreat:
        for i in range(n):
            cmd[i] = qd_nom[i]
        result[R_MODE], result[R_ALPHA], result[R_VERIFIED] = MODE_FREE, 1.0, 1.0 if passed else 0.0
    else:
        k = _scale_search(P, caps, reach, g, lim, settings, q, qd_nom, human, speed, margin, best)
        ok = k > 0
        if not ok:  # nothing above 0 passed: standing still must
            ok = _candidate(P, caps, reach, g, lim, settings, q, np.zeros(n), human, speed, margin, best)
        if not ok:
            result[R_MODE], result[R_ALPHA], result[R_VERIFIED] = MODE_BRAKING, 0.0, 0.0
        else:
            alpha = k / (1 << int(settings[S_ITERATIONS]))
            for i in range(n):
                cmd[i] = alpha * qd_nom[i]
            result[R_MODE] = MODE_SCALED if k > 0 else MODE_STOPPED
            result[R_ALPHA], result[R_VERIFIED] = alpha, 1.0
    result[R_DMIN], result[R_CAPSULE], result[R_HUMAN], result[R_SAMPLE], result[R_STOP] = (
        best[0],
        best[1],
        best[2],
        best[3],
        best[4],
    )
    return OK


__all__ = ["RESULT_LEN", "SETTINGS_LEN", "shield_decision_kernel"]
