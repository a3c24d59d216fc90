"""Plain-numpy reference of the planar total potential, its joint gradient and Hessians."""

from __future__ import annotations

import numpy as np


def points(q, L):
    th = np.cumsum(q)
    o = np.zeros((len(q) + 1, 2))
    o[1:] = np.cumsum(L * np.stack([np.cos(th), np.sin(th)], 1), axis=0)
    return o


def closest_t(a, b, c):
    d = b - a
    return float(np.clip((c - a) @ d / (d @ d), 0.0, 1.0))


def point_jacobian(o, link, p):
    """(2, n) Jacobian of a point p fixed on link ``link`` (0-based)."""
    n = len(o) - 1
    J = np.zeros((2, n))
    for a in range(link + 1):
        r = p - o[a]
        J[:, a] = [-r[1], r[0]]
    return J


def point_curvature(o, link, p, grad):
    """sum_m grad_m d^2 p_m / dq_a dq_b for p fixed on ``link``: -grad . (p - o_max(a,b))."""
    n = len(o) - 1
    C = np.zeros((n, n))
    for a in range(link + 1):
        for b in range(link + 1):
            C[a, b] = -grad @ (p - o[max(a, b)])
    return C


def rep(rho, k, rho0, rho1):
    if rho > rho1:
        return 0.0, 0.0, 0.0
    e = rho - rho0
    return k / e - k / (rho1 - rho0), -k / e**2, 2 * k / e**3


def total(world, params, q, frozen=None, curvature=False, sliding=True):
    """u, g, H of the obstacle + attraction + joint-limit terms (no self-collision: k_self must be 0).

    ``frozen``: dict (i, j) -> t fixing the control point of link i to circle j (for finite
    differences of the gradient at fixed control points); ``curvature`` adds the
    sum_k grad u_k . d^2 x_k/dq^2 terms (the full Hessian with the control points fixed).
    ``sliding``: the kernel's rule -- a closest point inside a link (0 < t < 1) has no tangential
    curvature; ``False`` keeps the point-distance Hessian everywhere (the control point as a fixed
    point of the link). Returns also the dict of control-point parameters used.
    """
    n, L, rl = world.n, world.link_length, world.link_radius
    o = points(q, L)
    g = np.zeros(n)
    H = np.zeros((n, n))
    e = o[n] - world.goal
    u = 0.5 * params.k_att * e @ e
    J = point_jacobian(o, n - 1, o[n])
    gc = params.k_att * e
    g += J.T @ gc
    H += J.T @ (params.k_att * np.eye(2)) @ J
    if curvature:
        H += point_curvature(o, n - 1, o[n], gc)
    used = {}
    for j, (cx, cy, r) in enumerate(world.obstacles):
        c = np.array([cx, cy])
        for i in range(n):
            t = frozen[(i, j)] if frozen is not None else closest_t(o[i], o[i + 1], c)
            used[(i, j)] = t
            p = o[i] + t * (o[i + 1] - o[i])
            d = p - c
            dist = np.linalg.norm(d)
            uk, d1, d2 = rep(dist - r - rl, params.k_rep, params.rho0, params.rho1)
            if d1 == 0.0:
                continue
            nv = d / dist
            gcart = d1 * nv
            tangential = 0.0 if (sliding and 0.0 < t < 1.0) else d1 / dist
            hcart = d2 * np.outer(nv, nv) + tangential * (np.eye(2) - np.outer(nv, nv))
            J = point_jacobian(o, i, p)
            u += uk
            g += J.T @ gcart
            H += J.T @ hcart @ J
            if curvature:
                H += point_curvature(o, i, p, gcart)
    for a in range(n):
        for rho, sg in ((q[a] - params.q_min, 1.0), (params.q_max - q[a], -1.0)):
            uk, d1, d2 = rep(rho, params.k_lim, 0.0, params.lim_rho1)
            u += uk
            g[a] += sg * d1
            H[a, a] += d2
    return u, g, H, used
