"""Numba kernel of :func:`safecobot.safety.pfl.pfl_speed_limits`: p contacts from one mass matrix.

One forward-kinematics pass, one GDAHJ mass matrix (plus a point payload at the TCP), one
Cholesky factorisation ``M = L L^T``; per contact the normal's Jacobian row ``a = J_v^T n``, one
forward substitution ``L y = a`` and the mobility ``w = |y|^2 = n^T J_v M^-1 J_v^T n`` (= 1/m_R).
The speed limit of each region then needs no division by m_R: ``1/mu = 1/m_H + w``.
Status: OK, SHAPE (lengths), NONFINITE (q, points or normals), NEGATIVE (a zero normal, a link or
zone out of range), SINGULAR (M not positive definite).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernel_call import NEGATIVE, NONFINITE, OK, SHAPE, SINGULAR
from ..dynamics._mass_kernels import gdahj_from_frames
from ..kinematics._kernels import check_vec, frames_into

__all__ = ["pfl_limits_kernel"]


@njit(cache=True)
def _cholesky(M):
    """Lower factor L of M (in place, upper part left as is); False when M is not positive definite."""
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        if not s > 1e-300:
            return False
        d = math.sqrt(s)
        M[j, j] = d
        for i in range(j + 1, n):
            t = M[i, j]
            for k in range(j):
                t -= M[i, k] * M[j, k]
            M[i, j] = t / d
    return True


@njit(cache=True)
def pfl_limits_kernel(
    P,
    q,
    tcp,
    payload,
    links,
    points,
    normals,
    zones,
    stiffness,
    human_mass,
    force,
    permissible,
    member,
    speed,
    mass,
    region,
):
    """Fill speed (p,) [m/s], mass (p,) [kg] and region (p,) of p contacts.

    P packed model (n rows), q (n,), tcp (3,) the TCP in frame n, payload [kg] >= 0, links (p,)
    0..n, points (p, 3) and normals (p, 3) base frame, zones (p,); per region (r,): stiffness [N/m],
    human_mass [kg], force (the effective F_max [N]), permissible (1.0 / 0.0); member (z, r) 1.0
    where zone z presents region r.
    """
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    c = links.shape[0]
    nr = stiffness.shape[0]
    nz = member.shape[0]
    if (
        points.shape[0] != c
        or points.shape[1] != 3
        or normals.shape[0] != c
        or normals.shape[1] != 3
        or zones.shape[0] != c
        or speed.shape[0] != c
        or mass.shape[0] != c
        or region.shape[0] != c
        or human_mass.shape[0] != nr
        or force.shape[0] != nr
        or permissible.shape[0] != nr
        or member.shape[1] != nr
        or tcp.shape[0] != 3
    ):
        return SHAPE
    for i in range(c):
        for k in range(3):
            if not (math.isfinite(points[i, k]) and math.isfinite(normals[i, k])):
                return NONFINITE
        if links[i] < 0 or links[i] > n or zones[i] < 0 or zones[i] >= nz:
            return NEGATIVE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    M = np.empty((n, n))
    gdahj_from_frames(P, R, p, M, np.empty((12, n)))
    if payload > 0.0:
        # M += m_L J_tcp^T J_tcp, J_tcp column j = z_j x (x_tcp - o_j): a point mass at the TCP
        e = n - 1
        x0 = R[e, 0, 0] * tcp[0] + R[e, 0, 1] * tcp[1] + R[e, 0, 2] * tcp[2] + p[e, 0]
        x1 = R[e, 1, 0] * tcp[0] + R[e, 1, 1] * tcp[1] + R[e, 1, 2] * tcp[2] + p[e, 1]
        x2 = R[e, 2, 0] * tcp[0] + R[e, 2, 1] * tcp[1] + R[e, 2, 2] * tcp[2] + p[e, 2]
        J = np.empty((n, 3))
        for j in range(n):
            z0, z1, z2 = R[j, 0, 2], R[j, 1, 2], R[j, 2, 2]
            d0, d1, d2 = x0 - p[j, 0], x1 - p[j, 1], x2 - p[j, 2]
            J[j, 0] = z1 * d2 - z2 * d1
            J[j, 1] = z2 * d0 - z0 * d2
            J[j, 2] = z0 * d1 - z1 * d0
        for i in range(n):
            for j in range(n):
                M[i, j] += payload * (J[i, 0] * J[j, 0] + J[i, 1] * J[j, 1] + J[i, 2] * J[j, 2])
    if not _cholesky(M):
        return SINGULAR
    a = np.empty(n)
    for i in range(c):
        n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
        norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        if not norm > 1e-9:
            return NEGATIVE
        n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
        k = links[i]
        # a_j = (z_j x (x - o_j)) . n = z_j . ((x - o_j) x n) for the joints that move the point
        w = 0.0
        for j in range(n):
            if j < k:
                d0, d1, d2 = points[i, 0] - p[j, 0], points[i, 1] - p[j, 1], points[i, 2] - p[j, 2]
                aj = (
                    R[j, 0, 2] * (d1 * n2 - d2 * n1)
                    + R[j, 1, 2] * (d2 * n0 - d0 * n2)
                    + R[j, 2, 2] * (d0 * n1 - d1 * n0)
                )
            else:
                aj = 0.0
            # forward substitution L y = a, y overwriting a
            for m in range(j):
                aj -= M[j, m] * a[m]
            aj /= M[j, j]
            a[j] = aj
            w += aj * aj
        mass[i] = 1.0 / w if w > 0.0 else np.inf
        best = np.inf
        arg = -1
        z = zones[i]
        for r in range(nr):
            if member[z, r] == 0.0:
                continue
            v = force[r] * math.sqrt((1.0 / human_mass[r] + w) / stiffness[r]) if permissible[r] != 0.0 else 0.0
            if v < best:
                best = v
                arg = r
        speed[i] = best
        region[i] = arg
    return OK
