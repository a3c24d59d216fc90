"""Numba kernels of the Newton-method collision avoidance for the planar arm (thesis sec. 3.4).

World layout (one packed float64 array ``w``, built once by :class:`~.planar.PlanarWorld`)::

    w[0] n          w[1] link length L   w[2] link radius   w[3] m (number of circles)
    w[4:6] goal (x, y)
    w[6:6+3m] circles (cx, cy, r)

Parameter layout (``p``, built by :class:`~.potentials.PotentialParams`)::

    p[0] k_att  p[1] k_rep  p[2] rho0  p[3] rho1  p[4] k_lim  p[5] lim_rho1
    p[6] q_min  p[7] q_max  p[8] k_self p[9] self_rho1  p[10] eps (damping threshold)
    p[11] lambda_max

Every kernel works on plain float64 arrays with scalar 2-D arithmetic (no temporaries in the
inner loops). Link i (0-based) is the segment from joint i to joint i+1; a point p on link i
moves with joint a <= i as perp(p - o_a), perp(x, y) = (-y, x).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..._kernel_call import NONFINITE, NONFINITE_RESULT, OK

INSIDE = 1.0e300  # potential value reported when a distance is inside the forbidden zone rho0


@njit(cache=True)
def chain_points(q, L, o):
    """Joint positions o[0..n] (o[n] = tip) of the planar chain; returns nothing."""
    n = q.shape[0]
    th = 0.0
    o[0, 0] = 0.0
    o[0, 1] = 0.0
    for i in range(n):
        th += q[i]
        o[i + 1, 0] = o[i, 0] + L * math.cos(th)
        o[i + 1, 1] = o[i, 1] + L * math.sin(th)


@njit(cache=True)
def _rep_phi(rho, k, rho0, rho1):
    """phi, phi', phi'' of eq. (3.41) at rho (rho0 < rho <= rho1)."""
    e = rho - rho0
    return k / e - k / (rho1 - rho0), -k / (e * e), 2.0 * k / (e * e * e)


@njit(cache=True)
def _closest_on_segment(ax, ay, bx, by, px, py):
    """Parameter t in [0, 1] of the point of segment a-b closest to p."""
    dx = bx - ax
    dy = by - ay
    dd = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / dd
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return t


@njit(cache=True)
def _segseg(ax, ay, bx, by, cx, cy, dx, dy):
    """Closest points of two 2-D segments a-b and c-d: (s, t) along each (Ericson 5.1.9)."""
    d1x = bx - ax
    d1y = by - ay
    d2x = dx - cx
    d2y = dy - cy
    rx = ax - cx
    ry = ay - cy
    a = d1x * d1x + d1y * d1y
    e = d2x * d2x + d2y * d2y
    f = d2x * rx + d2y * ry
    c = d1x * rx + d1y * ry
    b = d1x * d2x + d1y * d2y
    den = a * e - b * b
    s = 0.0
    if den > 1e-14 * a * e:
        s = (b * f - c * e) / den
        s = min(max(s, 0.0), 1.0)
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = min(max(-c / a, 0.0), 1.0)
    elif t > 1.0:
        t = 1.0
        s = min(max((b - c) / a, 0.0), 1.0)
    return s, t


@njit(cache=True)
def _add_columns(jac, ncols, gx, gy, hxx, hxy, hyy, g, H, hess):
    """g += J^T grad and H += J^T hess J for a Cartesian term whose Jacobian columns 0..ncols-1 are
    ``jac[0, a], jac[1, a]`` (x, y); hess (hxx, hxy, hyy) symmetric."""
    for a in range(ncols):
        g[a] += jac[0, a] * gx + jac[1, a] * gy
    if hess:
        for a in range(ncols):
            ha_x = hxx * jac[0, a] + hxy * jac[1, a]
            ha_y = hxy * jac[0, a] + hyy * jac[1, a]
            for b in range(a, ncols):
                v = ha_x * jac[0, b] + ha_y * jac[1, b]
                H[a, b] += v
                if b != a:
                    H[b, a] += v


@njit(cache=True)
def _add_point_term(o, link, px, py, gx, gy, hxx, hxy, hyy, jac, g, H, hess, sign):
    """g += J^T grad, H += J^T hess J for a point p on ``link`` (columns 0..link); sign scales J."""
    for a in range(link + 1):
        jac[0, a] = -(py - o[a, 1]) * sign
        jac[1, a] = (px - o[a, 0]) * sign
    _add_columns(jac, link + 1, gx, gy, hxx, hxy, hyy, g, H, hess)


@njit(cache=True)
def _rep_cart(dx, dy, R, k, rho0, rho1, slides):
    """Repulsion (3.41) of the relative vector d with rho = |d| - R: u, grad (2), Hessian (3).

    ``slides``: the closest point lies inside a link (not at a joint), so d is normal to that link
    and a motion along it slides the closest point instead of changing rho: the distance has no
    curvature in the tangential direction and the Hessian keeps only phi'' n n^T. At a link end
    the point-distance Hessian phi'' n n^T + phi'/r (I - n n^T) holds (its tangential part is < 0).
    """
    r = math.sqrt(dx * dx + dy * dy)
    rho = r - R
    if rho > rho1:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, rho
    if rho <= rho0 or r == 0.0:
        return INSIDE, 0.0, 0.0, 0.0, 0.0, 0.0, rho
    u, d1, d2 = _rep_phi(rho, k, rho0, rho1)
    nx = dx / r
    ny = dy / r
    t = 0.0 if slides else d1 / r
    hxx = d2 * nx * nx + t * (1.0 - nx * nx)
    hxy = d2 * nx * ny - t * nx * ny
    hyy = d2 * ny * ny + t * (1.0 - ny * ny)
    return u, d1 * nx, d1 * ny, hxx, hxy, hyy, rho


@njit(cache=True)
def evaluate(q, w, p, o, jac, g, H, hess):
    """Total potential (3.36) at q; g = joint gradient (3.39); H = joint Hessian (3.38) if ``hess``.

    o (n + 1, 2) and jac (2, n) are scratch: joint positions and one term's Jacobian columns.

    Returns (u, min_clearance) where min_clearance is the smallest rho - rho0 over every link and
    circle (the thesis' "reach distance"); u is INSIDE when some distance is inside rho0.
    """
    n = q.shape[0]
    L = w[1]
    rl = w[2]
    m = int(w[3])
    k_att = p[0]
    k_rep = p[1]
    rho0 = p[2]
    rho1 = p[3]
    chain_points(q, L, o)
    g[:] = 0.0
    if hess:
        H[:, :] = 0.0
    # attraction (3.40) at the tip
    ex = o[n, 0] - w[4]
    ey = o[n, 1] - w[5]
    u = 0.5 * k_att * (ex * ex + ey * ey)
    _add_point_term(o, n - 1, o[n, 0], o[n, 1], k_att * ex, k_att * ey, k_att, 0.0, k_att, jac, g, H, hess, 1.0)
    # obstacle repulsion (3.41): the point of each link closest to each circle
    min_clear = 1e300
    inside = False
    for j in range(m):
        cx = w[6 + 3 * j]
        cy = w[7 + 3 * j]
        R = w[8 + 3 * j] + rl
        for i in range(n):
            t = _closest_on_segment(o[i, 0], o[i, 1], o[i + 1, 0], o[i + 1, 1], cx, cy)
            px = o[i, 0] + t * (o[i + 1, 0] - o[i, 0])
            py = o[i, 1] + t * (o[i + 1, 1] - o[i, 1])
            uk, gx, gy, hxx, hxy, hyy, rho = _rep_cart(px - cx, py - cy, R, k_rep, rho0, rho1, 0.0 < t < 1.0)
            if rho - rho0 < min_clear:
                min_clear = rho - rho0
            if uk == INSIDE:
                inside = True
            elif uk != 0.0 or gx != 0.0:
                u += uk
                _add_point_term(o, i, px, py, gx, gy, hxx, hxy, hyy, jac, g, H, hess, 1.0)
    # self-collision repulsion between non-adjacent links (relative vector pa - pb)
    k_self = p[8]
    if k_self > 0.0:
        s_rho1 = p[9]
        for i in range(n):
            for k in range(i + 2, n):
                s, t = _segseg(o[i, 0], o[i, 1], o[i + 1, 0], o[i + 1, 1], o[k, 0], o[k, 1], o[k + 1, 0], o[k + 1, 1])
                pax = o[i, 0] + s * (o[i + 1, 0] - o[i, 0])
                pay = o[i, 1] + s * (o[i + 1, 1] - o[i, 1])
                pbx = o[k, 0] + t * (o[k + 1, 0] - o[k, 0])
                pby = o[k, 1] + t * (o[k + 1, 1] - o[k, 1])
                uk, gx, gy, hxx, hxy, hyy, rho = _rep_cart(
                    pax - pbx, pay - pby, 2.0 * rl, k_self, rho0, s_rho1, 0.0 < s < 1.0 or 0.0 < t < 1.0
                )
                if uk == INSIDE:
                    inside = True
                elif uk != 0.0 or gx != 0.0:
                    u += uk
                    # d = pa - pb: column a <= i: perp(pa - pb); i < a <= k: -perp(pb - o_a)
                    for a in range(i + 1):
                        jac[0, a] = -(pay - pby)
                        jac[1, a] = pax - pbx
                    for a in range(i + 1, k + 1):
                        jac[0, a] = pby - o[a, 1]
                        jac[1, a] = -(pbx - o[a, 0])
                    _add_columns(jac, k + 1, gx, gy, hxx, hxy, hyy, g, H, hess)
    # joint-limit repulsion: rho = q - q_min and q_max - q, J = +-1 (joint space directly)
    k_lim = p[4]
    if k_lim > 0.0:
        l_rho1 = p[5]
        for a in range(n):
            for side in range(2):
                if side == 0:
                    rho = q[a] - p[6]
                    sg = 1.0
                else:
                    rho = p[7] - q[a]
                    sg = -1.0
                if rho <= 0.0:
                    inside = True
                elif rho <= l_rho1:
                    uk, d1, d2 = _rep_phi(rho, k_lim, 0.0, l_rho1)
                    u += uk
                    g[a] += sg * d1
                    if hess:
                        H[a, a] += d2
    if inside:
        u = INSIDE
    return u, min_clear


@njit(cache=True)
def damping(sigma_min, eps, lam_max):
    """Damping factor from the smallest singular value (Nakamura-Hanafusa / Chiaverini form)."""
    if sigma_min >= eps:
        return 0.0
    r = sigma_min / eps
    return lam_max * (1.0 - r * r)


@njit(cache=True)
def newton_direction(H, g, eps, lam_max, s):
    """s = (H + lambda I)^-1 g (3.37) with lambda from the smallest singular value of H.

    H is symmetric: its singular values are |eigenvalues|. The solve uses H's eigenvectors with
    |w_i| + lambda on the diagonal, which is (H + lambda I)^-1 g whenever H is positive
    semi-definite and stays a descent direction where repulsion makes H indefinite.
    Returns (lambda, sigma_min).
    """
    n = g.shape[0]
    wv, V = np.linalg.eigh(H)
    smin = 1e300
    for i in range(n):
        a = abs(wv[i])
        if a < smin:
            smin = a
    lam = damping(smin, eps, lam_max)
    for i in range(n):
        s[i] = 0.0
    for k in range(n):
        c = 0.0
        for i in range(n):
            c += V[i, k] * g[i]
        c /= abs(wv[k]) + lam
        for i in range(n):
            s[i] += V[i, k] * c
    return lam, smin


@njit(cache=True)
def newton_iteration(q, w, p, alpha, normalize, o, jac, g, H, s, q_out):
    """One damped Newton iteration: evaluate, solve, q_out = q - alpha s (s normalised if asked).

    Returns (status, u, min_clearance, lambda): status NONFINITE for a non-finite q or alpha (nothing
    computed), NONFINITE_RESULT when q_out is not finite, else OK; u is INSIDE when q lies inside
    the forbidden zone of an obstacle or a limit.
    """
    n = q.shape[0]
    acc = alpha - alpha
    for i in range(n):
        acc += q[i] - q[i]
    if acc != 0.0:
        return NONFINITE, 0.0, 0.0, 0.0
    u, clear = evaluate(q, w, p, o, jac, g, H, True)
    lam, _ = newton_direction(H, g, p[10], p[11], s)
    scale = alpha
    if normalize:
        nn = 0.0
        for i in range(n):
            nn += s[i] * s[i]
        nn = math.sqrt(nn)
        if nn > 0.0:
            scale = alpha / nn
    for i in range(n):
        q_out[i] = q[i] - scale * s[i]
        acc += q_out[i] - q_out[i]
    if acc != 0.0 and u != INSIDE:
        return NONFINITE_RESULT, u, clear, lam
    return OK, u, clear, lam


@njit(cache=True)
def clearance(q, w, p, o):
    """Smallest rho - rho0 between any link and any circle at q (no potential, no derivatives)."""
    n = q.shape[0]
    chain_points(q, w[1], o)
    m = int(w[3])
    c = 1e300
    for j in range(m):
        cx = w[6 + 3 * j]
        cy = w[7 + 3 * j]
        R = w[8 + 3 * j] + w[2]
        for i in range(n):
            t = _closest_on_segment(o[i, 0], o[i, 1], o[i + 1, 0], o[i + 1, 1], cx, cy)
            px = o[i, 0] + t * (o[i + 1, 0] - o[i, 0]) - cx
            py = o[i, 1] + t * (o[i + 1, 1] - o[i, 1]) - cy
            v = math.sqrt(px * px + py * py) - R - p[2]
            if v < c:
                c = v
    return c


@njit(cache=True)
def motion_clear(q0, q1, c0, w, p, o, qt):
    """Does the straight joint-space motion q0 -> q1 keep rho > rho0 everywhere? (conservative advancement)

    ``c0`` is the clearance at q0. A point of link i moves at most sum_{a<=i} |dq_a| (n - a) L
    per unit of the motion parameter, and the clearance is 1-Lipschitz in point motion, so
    advancing by (clearance / bound) never skips a contact. Returns the smallest clearance met
    (<= 0 means the motion passes into or through the forbidden zone).
    """
    n = q0.shape[0]
    L = w[1]
    D = 0.0
    for a in range(n):
        D += abs(q1[a] - q0[a]) * (n - a) * L
    if D == 0.0:
        return c0
    t = 0.0
    c = c0
    cmin = c0
    for _ in range(10000):
        if c <= 1e-9:
            return c if c < 0.0 else 0.0
        t += c / D
        if t >= 1.0:
            t = 1.0
        for a in range(n):
            qt[a] = q0[a] + t * (q1[a] - q0[a])
        c = clearance(qt, w, p, o)
        if c < cmin:
            cmin = c
        if t >= 1.0:
            return cmin
    return 0.0


METHOD_NEWTON = 0
METHOD_GD = 1
METHOD_MOMENTUM = 2
METHOD_NEWTON_UNIT = 3
METHOD_GD_UNIT = 4

#: How a run of ``run_method`` ended (its second result): outcomes of an iteration, not Status codes.
RUN_REACHED = 0  # the tip came within tol of the goal
RUN_CAPPED = 1  # max_iter iterations without reaching it
RUN_UNSAFE = 2  # a step passed into rho0 of an obstacle or a limit
RUN_NONFINITE = 3  # an iterate became non-finite


@njit(cache=True)
def run_method(q0, w, p, method, alpha, beta, tol, max_iter, record, Q, C, D):
    """Iterate one method from q0 until |tip - goal| < tol, max_iter or an unsafe step.

    Methods: 0 Newton (3.37), 1 fixed-step gradient descent q -= alpha g, 2 momentum
    v = beta v - alpha g, q += v, 3 Newton with the normalised direction (3.42-3.43), 4 gradient
    with the normalised direction (3.44). Q (record+1, n) receives the joint positions, C the
    clearance (rho - rho0, every link) and D (record+1, m) rho - rho0 of the last link to each
    circle, for the first ``record`` iterations.
    Returns (iterations, outcome, min_clearance, final_error) with outcome one of RUN_REACHED,
    RUN_CAPPED, RUN_UNSAFE (a step passed into rho0 of an obstacle or a limit), RUN_NONFINITE.
    """
    n = q0.shape[0]
    m = int(w[3])
    o = np.empty((n + 1, 2))
    jac = np.empty((2, n))
    g = np.empty(n)
    H = np.empty((n, n))
    s = np.empty(n)
    q = q0.copy()
    qn = np.empty(n)
    qt = np.empty(n)
    v = np.zeros(n)
    use_h = method in (METHOD_NEWTON, METHOD_NEWTON_UNIT)
    cmin = 1e300
    it = 0
    outcome = RUN_CAPPED
    err = 0.0
    for it in range(max_iter + 1):
        u, c = evaluate(q, w, p, o, jac, g, H, use_h)
        if c < cmin:
            cmin = c
        ex = o[n, 0] - w[4]
        ey = o[n, 1] - w[5]
        err = math.sqrt(ex * ex + ey * ey)
        if it < record + 1 and record > 0:
            for a in range(n):
                Q[it, a] = q[a]
            C[it] = c
            for j in range(m):
                cx = w[6 + 3 * j]
                cy = w[7 + 3 * j]
                tt = _closest_on_segment(o[n - 1, 0], o[n - 1, 1], o[n, 0], o[n, 1], cx, cy)
                px = o[n - 1, 0] + tt * (o[n, 0] - o[n - 1, 0]) - cx
                py = o[n - 1, 1] + tt * (o[n, 1] - o[n - 1, 1]) - cy
                D[it, j] = math.sqrt(px * px + py * py) - w[8 + 3 * j] - w[2] - p[2]
        if u == INSIDE:
            outcome = RUN_UNSAFE
            break
        if err < tol:
            outcome = RUN_REACHED
            break
        if it == max_iter:
            outcome = RUN_CAPPED
            break
        if use_h:
            newton_direction(H, g, p[10], p[11], s)
        else:
            for a in range(n):
                s[a] = g[a]
        scale = alpha
        if method in (METHOD_NEWTON_UNIT, METHOD_GD_UNIT):
            nn = 0.0
            for a in range(n):
                nn += s[a] * s[a]
            nn = math.sqrt(nn)
            if nn > 0.0:
                scale = alpha / nn
        if method == METHOD_MOMENTUM:
            for a in range(n):
                v[a] = beta * v[a] - alpha * g[a]
                qn[a] = q[a] + v[a]
        else:
            for a in range(n):
                qn[a] = q[a] - scale * s[a]
        finite = True
        for a in range(n):
            if not math.isfinite(qn[a]):
                finite = False
        if not finite:
            outcome = RUN_NONFINITE
            break
        cm = motion_clear(q, qn, c, w, p, o, qt)
        if cm <= 0.0:
            outcome = RUN_UNSAFE
            cmin = min(cmin, cm)
            break
        for a in range(n):
            q[a] = qn[a]
    return it, outcome, cmin, err
