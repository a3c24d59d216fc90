"""Numba kernels of the planning layer: path-projected dynamics and TOPP-RA reachability.

Kernels return a :class:`safecobot._kernel_call.Status`: OK, NONFINITE (a non-finite input),
EMPTY_SET (the path is not feasible: a controllable set is empty) or START_UNREACHABLE (the start
state is not controllable to the end state).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import EMPTY_SET, NONFINITE, OK, START_UNREACHABLE
from ..dynamics._christoffel_kernels import christoffel_from_frames
from ..dynamics._mass_kernels import gdahj_from_frames
from ..dynamics._rnea_kernels import gravity_kernel
from ..kinematics._kernels import frames_into

#: Relative slack accepted when two bounds of a one-dimensional LP cross by rounding only.
_SLACK = 1e-9


@njit(cache=True)
def path_dynamics_kernel(P, g, Q, Qs, Qss, m, c, d):
    """m, c, d (N, n) along a sampled path (eqs. 5.37, 5.50): M q', M q'' + G[q', q'], g(q)."""
    N, n = Q.shape
    for i in range(N):
        for j in range(n):
            if not (np.isfinite(Q[i, j]) and np.isfinite(Qs[i, j]) and np.isfinite(Qss[i, j])):
                return NONFINITE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    M = np.empty((n, n))
    W = np.empty((12, n))
    G = np.empty((n, n, n))
    for i in range(N):
        q = Q[i]
        frames_into(P, q, R, p)
        gdahj_from_frames(P, R, p, M, W)
        christoffel_from_frames(P, R, p, G)
        gravity_kernel(P, q, g, d[i])
        for k in range(n):
            mk = 0.0
            ck = 0.0
            for j in range(n):
                mk += M[k, j] * Qs[i, j]
                ck += M[k, j] * Qss[i, j]
                acc = 0.0
                for l in range(n):
                    acc += G[k, j, l] * Qs[i, l]
                ck += acc * Qs[i, j]
            m[i, k] = mk
            c[i, k] = ck
    return OK


@njit(cache=True, inline="always")
def _half_plane(A, B, lo, hi, i, m, k, ds2, klo, khi):
    """Half-plane k of stage i as (alpha, beta, gamma) of alpha u + beta x <= gamma: 2r the upper and
    2r+1 the lower side of row r of ``lo <= A u + B x <= hi``; 2m and 2m+1 the two sides of
    ``klo <= x + ds2 u <= khi``."""
    if k < 2 * m:
        r = k // 2
        if k % 2 == 0:
            return A[i, r], B[i, r], hi[i, r]
        return -A[i, r], -B[i, r], -lo[i, r]
    if k == 2 * m:
        return ds2, 1.0, khi
    return -ds2, -1.0, -klo


@njit(cache=True, inline="always")
def _x_bounds(A, B, lo, hi, i, xlo, xhi, klo, khi, ds2):
    """Feasible x-interval at stage i for ``lo <= A u + B x <= hi`` and ``klo <= x + ds2 u <= khi``.

    Fourier-Motzkin elimination of u over every pair (lower-u half-plane, upper-u half-plane).
    Returns (x_min, x_max, index of the constraint that sets x_max): -1 velocity / x bound,
    -2 the next stage's set; else row r (half-plane 2r: upper side, 2r+1: lower side).
    """
    m = A.shape[1]
    xmin = xlo
    xmax = xhi
    arg = -1
    # half-planes alpha u + beta x <= gamma: rows of (A, B, hi), (-A, -B, -lo), (ds2, 1, khi), (-ds2, -1, -klo)
    nh = 2 * m + 2
    for a_ in range(nh):
        al, be, ga = _half_plane(A, B, lo, hi, i, m, a_, ds2, klo, khi)
        if al == 0.0:
            if be > 0.0:
                v = ga / be
                if v < xmax:
                    xmax = v
                    arg = a_ // 2 if a_ < 2 * m else -2
            elif be < 0.0:
                v = ga / be
                if v > xmin:
                    xmin = v
            elif ga < 0.0:
                return 1.0, 0.0, arg  # 0 <= negative: empty
            continue
        if al > 0.0:
            continue  # pair upper sides with lower sides from the lower side's loop
        for b_ in range(nh):
            al2, be2, ga2 = _half_plane(A, B, lo, hi, i, m, b_, ds2, klo, khi)
            if al2 <= 0.0:
                continue
            # al < 0 < al2: al2 * (row a) + (-al) * (row b) eliminates u
            e = al2 * be - al * be2
            f = al2 * ga - al * ga2
            scale = abs(al2 * be) + abs(al * be2) + 1e-300
            if abs(e) <= 1e-13 * scale:
                if f < -1e-9 * (abs(al2 * ga) + abs(al * ga2) + 1e-300):
                    return 1.0, 0.0, arg
                continue
            v = f / e
            if e > 0.0:
                if v < xmax:
                    xmax = v
                    if a_ >= 2 * m and b_ >= 2 * m:
                        arg = -2
                    elif a_ >= 2 * m:
                        arg = b_ // 2
                    else:
                        arg = a_ // 2
            else:
                if v > xmin:
                    xmin = v
    return xmin, xmax, arg


@njit(cache=True, inline="always")
def _u_bounds(A, B, lo, hi, i, x):
    """u-interval of stage i's own constraints at x, and the rows setting each end (-1: none)."""
    m = A.shape[1]
    ulo = -np.inf
    uhi = np.inf
    rlo = -1
    rhi = -1
    for r in range(m):
        a = A[i, r]
        if a == 0.0:
            continue
        bx = B[i, r] * x
        v1 = (hi[i, r] - bx) / a
        v2 = (lo[i, r] - bx) / a
        if a > 0.0:
            if v1 < uhi:
                uhi, rhi = v1, r
            if v2 > ulo:
                ulo, rlo = v2, r
        else:
            if v2 < uhi:
                uhi, rhi = v2, r
            if v1 > ulo:
                ulo, rlo = v1, r
    return ulo, uhi, rlo, rhi


@njit(cache=True)
def reachability_kernel(A, B, lo, hi, xmax, ds, x_start, x_end, K, x, u, active):
    """TOPP-RA on a grid: controllable sets backwards, greedy maximal u forwards.

    Stage i (0..N) constraints: ``lo[i] <= A[i] u + B[i] x <= hi[i]``, ``0 <= x <= xmax[i]``,
    with x = sdot^2, u = sddot and ``x[i+1] = x[i] + 2 ds[i] u[i]``.

    Outputs: K (N+1, 2) controllable sets, x (N+1,), u (N,), active (N,) the row bounding u[i]
    (>= 0), or -1 (a velocity bound holds x), -2 (the next stage's set: the motion is limited by
    what comes later and no single row of this stage binds).
    """
    N1, m = A.shape
    N = N1 - 1
    for i in range(N1):
        if not (np.isfinite(xmax[i]) or xmax[i] == np.inf):
            return NONFINITE
        for r in range(m):
            if not (np.isfinite(A[i, r]) and np.isfinite(B[i, r])):
                return NONFINITE
    # ---- backward pass: controllable sets
    xe_hi = min(x_end, xmax[N])
    xe_lo = x_end
    if xe_lo > xe_hi * (1.0 + _SLACK) + _SLACK:
        return EMPTY_SET
    # the end state must satisfy stage N's constraints for some u (u is free at the last point)
    ulo_n, uhi_n, _, _ = _u_bounds(A, B, lo, hi, N, x_end)
    if ulo_n > uhi_n + _SLACK * (1.0 + abs(uhi_n)):
        K[N, 0] = 1.0
        K[N, 1] = 0.0
        return EMPTY_SET
    K[N, 0] = x_end
    K[N, 1] = x_end
    for i in range(N - 1, -1, -1):
        klo = K[i + 1, 0]
        khi = K[i + 1, 1]
        xmn, xmx, _ = _x_bounds(A, B, lo, hi, i, 0.0, xmax[i], klo, khi, 2.0 * ds[i])
        if xmx < 0.0 or xmn > xmx + _SLACK * (1.0 + abs(xmx)):
            for j in range(i + 1):
                K[j, 0] = 1.0
                K[j, 1] = 0.0
            return EMPTY_SET
        if xmn < 0.0:
            xmn = 0.0
        if xmn > xmx:
            xmn = xmx
        K[i, 0] = xmn
        K[i, 1] = xmx
    if x_start < K[0, 0] - _SLACK * (1.0 + K[0, 0]) or x_start > K[0, 1] + _SLACK * (1.0 + K[0, 1]):
        return START_UNREACHABLE
    # ---- forward pass: the largest u that keeps the next state controllable
    x[0] = min(max(x_start, K[0, 0]), K[0, 1])
    for i in range(N):
        ds2 = 2.0 * ds[i]
        xi = x[i]
        ulo, uhi, rlo, rhi = _u_bounds(A, B, lo, hi, i, xi)
        kuhi = (K[i + 1, 1] - xi) / ds2
        kulo = (K[i + 1, 0] - xi) / ds2
        if kuhi < uhi:
            ui = kuhi
            # decelerating on the boundary of the controllable sets: the stage's lower bound binds
            tol = 1e-6 * (1.0 + abs(ui))
            if rlo >= 0 and abs(ui - ulo) <= tol:
                active[i] = rlo
            else:
                active[i] = -2
        else:
            ui = uhi
            active[i] = rhi
        lower = max(ulo, kulo)
        if ui < lower:
            if lower - ui <= 1e-6 * (1.0 + abs(lower)):
                ui = lower  # rounding
            else:
                return EMPTY_SET
        xn = xi + ds2 * ui
        if xn < 0.0:
            xn = 0.0
            ui = -xi / ds2
        if xn >= xmax[i + 1] * (1.0 - 1e-9) and i + 1 < N and active[i] == -2:
            active[i] = -1
        x[i + 1] = xn
        u[i] = ui
    x[N] = max(x[N], 0.0)
    return OK
