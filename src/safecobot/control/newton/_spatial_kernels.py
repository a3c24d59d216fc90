"""Numba kernel of the Newton-method potential for a serial arm with capsules (thesis sec. 3.4 in 3-D).

The total potential (3.36) of an arm given as a packed :class:`~safecobot.robots.RobotModel`:
attraction of the TCP to a goal (3.40), repulsion (3.41) of every robot capsule from every
obstacle capsule (base frame), and joint-limit repulsion. The joint gradient is (3.39) and the
joint Hessian (3.38). The Cartesian Hessian of each repulsion is phi''(rho) n n^T (n the unit
vector between the closest points): the Gauss-Newton part of the exact phi'' n n^T + phi'/r P_t.
The dropped tangential part is zero where both closest points lie inside their axes (the
distance of crossing lines does not curve under translation) and negative at an axis end; it
switches on and off as a closest point reaches an end, which would make the command jump, and
without it H is positive semi-definite, so (H + lambda I)^-1 g is always a descent direction.

Parameter layout ``p`` (built by :class:`~.spatial.SpatialParams`)::

    p[0] k_att  p[1] k_rep  p[2] rho0  p[3] rho1  p[4] k_lim  p[5] lim_rho1  p[6] e_min

``e_min`` [m] is the smallest rho - rho0 the repulsion evaluates: a coworker who steps inside
rho0 gets the (large, finite) repulsion at rho0 + e_min instead of an infinite potential.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..._kernel_call import NEGATIVE, NONFINITE, NONFINITE_RESULT, OK
from ...geometry._segment_kernels import closest_params
from ...kinematics._kernels import capsules_from_frames, frames_into, tcp_from_frames
from .._kernels import limit_command
from ._kernels import newton_direction

PARAM_LEN = 7


@njit(cache=True, inline="always")
def _phi(rho, k, rho0, rho1, e_min):
    """phi, phi', phi'' of eq. (3.41) minus its tangent at rho1, at rho <= rho1.

    Eq. (3.41) is continuous at rho1 but its slope there is -k / (rho1 - rho0)^2: a term that
    enters or leaves the influence distance kicks the command (the damped Newton step amplifies
    it by 1 / lambda in the null space), and an arm hovering at rho1 chatters. Subtracting the
    tangent line at rho1 makes the field C1 there; near rho0 it is eq. (3.41) to within
    k (rho1 - rho) / (rho1 - rho0)^2. Below rho - rho0 = e_min the potential continues as its
    second-order Taylor expansion at e_min: finite, convex, pushing harder the deeper the intrusion.
    """
    w = rho1 - rho0
    s1 = k / (w * w)
    e = rho - rho0
    if e >= e_min:
        return k / e - k / w + s1 * (rho - rho1), -k / (e * e) + s1, 2.0 * k / (e * e * e)
    d = e - e_min
    p0 = k / e_min - k / w + s1 * (rho0 + e_min - rho1)
    p1 = -k / (e_min * e_min) + s1
    p2 = 2.0 * k / (e_min * e_min * e_min)
    return p0 + p1 * d + 0.5 * p2 * d * d, p1 + p2 * d, p2


@njit(cache=True, inline="always")
def _outer(nx, ny, nz, f, Hc):
    """Hc = f n n^T."""
    Hc[0, 0], Hc[0, 1], Hc[0, 2] = f * nx * nx, f * nx * ny, f * nx * nz
    Hc[1, 0], Hc[1, 1], Hc[1, 2] = f * ny * nx, f * ny * ny, f * ny * nz
    Hc[2, 0], Hc[2, 1], Hc[2, 2] = f * nz * nx, f * nz * ny, f * nz * nz


@njit(cache=True)
def _add_point(R, pf, ncols, x, y, z, grad, Hc, hess, J, g, H):
    """g += J^T grad, H += J^T Hc J for the point (x, y, z) moving with joints 1..ncols.

    J (3, n) receives the positional Jacobian columns z_a x (x - o_a) (modified DH: joint a turns
    about the z axis of frame a, through its origin); columns beyond ncols are left untouched.
    """
    for a in range(ncols):
        zx, zy, zz = R[a, 0, 2], R[a, 1, 2], R[a, 2, 2]
        rx, ry, rz = x - pf[a, 0], y - pf[a, 1], z - pf[a, 2]
        J[0, a] = zy * rz - zz * ry
        J[1, a] = zz * rx - zx * rz
        J[2, a] = zx * ry - zy * rx
    for a in range(ncols):
        g[a] += J[0, a] * grad[0] + J[1, a] * grad[1] + J[2, a] * grad[2]
    if hess:
        for a in range(ncols):
            h0 = Hc[0, 0] * J[0, a] + Hc[0, 1] * J[1, a] + Hc[0, 2] * J[2, a]
            h1 = Hc[1, 0] * J[0, a] + Hc[1, 1] * J[1, a] + Hc[1, 2] * J[2, a]
            h2 = Hc[2, 0] * J[0, a] + Hc[2, 1] * J[1, a] + Hc[2, 2] * J[2, a]
            for b in range(a, ncols):
                v = h0 * J[0, b] + h1 * J[1, b] + h2 * J[2, b]
                H[a, b] += v
                if b != a:
                    H[b, a] += v


@njit(cache=True)
def evaluate(P, caps, tcp, q, q_min, q_max, goal, obs, planes, p, hess, R, pf, capt, T, J, Jt, g, H, closest):
    """Total potential at q; fills g (n,), H (n, n) if ``hess``, Jt (3, n) the TCP position Jacobian.

    P, caps, tcp: the model's packed DH table, capsule pack (k, 8) and TCP offset (4, 4).
    goal (3,) [m]; obs (m, 7) obstacle capsules (start, end, radius) in the base frame;
    planes (kp, 4): half-spaces to stay above, unit normal (3) and offset c, free side n.x > c
    (the table top). Capsules on links 0 and 1 are not checked against planes: they stand on the
    table and the iiwa's joint 1 turns about its normal.
    Scratch: R (n, 3, 3), pf (n, 3), capt (k, 7), T (4, 4), J (3, n).
    closest (7,) receives the smallest signed robot-obstacle distance, then its points on the
    robot and on the obstacle (inf and zeros without obstacles).

    Returns (u, min rho - rho0, tcp error |x - goal| [m], number of active repulsion pairs).
    """
    n = q.shape[0]
    k_att, k_rep, rho0, rho1, k_lim, l_rho1, e_min = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    frames_into(P, q, R, pf)
    tcp_from_frames(R, pf, tcp, T)
    g[:] = 0.0
    if hess:
        H[:, :] = 0.0
    Hc = np.empty((3, 3))
    grad = np.empty(3)
    Si = np.empty(3)
    Sj = np.empty(3)
    # attraction (3.40) at the TCP: grad k e, Hessian k I
    ex, ey, ez = T[0, 3] - goal[0], T[1, 3] - goal[1], T[2, 3] - goal[2]
    u = 0.5 * k_att * (ex * ex + ey * ey + ez * ez)
    grad[0], grad[1], grad[2] = k_att * ex, k_att * ey, k_att * ez
    for a in range(3):
        for b in range(3):
            Hc[a, b] = k_att if a == b else 0.0
    _add_point(R, pf, n, T[0, 3], T[1, 3], T[2, 3], grad, Hc, hess, Jt, g, H)
    # obstacle repulsion (3.41) between every robot capsule and every obstacle capsule
    capsules_from_frames(R, pf, caps, capt)
    clear = 1e300
    closest[0] = math.inf
    for c in range(1, 7):
        closest[c] = 0.0
    active = 0
    for c in range(capt.shape[0]):
        link = int(caps[c, 0])
        for i in range(3):
            Si[i] = capt[c, 3 + i] - capt[c, i]
        for j in range(obs.shape[0]):
            for i in range(3):
                Sj[i] = obs[j, 3 + i] - obs[j, i]
            s, t = closest_params(
                capt[c, 0] - obs[j, 0],
                capt[c, 1] - obs[j, 1],
                capt[c, 2] - obs[j, 2],
                Si[0],
                Si[1],
                Si[2],
                Sj[0],
                Sj[1],
                Sj[2],
            )
            ax, ay, az = capt[c, 0] + s * Si[0], capt[c, 1] + s * Si[1], capt[c, 2] + s * Si[2]
            bx, by, bz = obs[j, 0] + t * Sj[0], obs[j, 1] + t * Sj[1], obs[j, 2] + t * Sj[2]
            dx, dy, dz = ax - bx, ay - by, az - bz
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            rho = r - capt[c, 6] - obs[j, 6]
            if rho < closest[0]:
                closest[0] = rho
                closest[1], closest[2], closest[3] = ax, ay, az
                closest[4], closest[5], closest[6] = bx, by, bz
            if rho - rho0 < clear:
                clear = rho - rho0
            if rho > rho1 or link == 0 or r == 0.0:
                continue
            uk, d1, d2 = _phi(rho, k_rep, rho0, rho1, e_min)
            nx, ny, nz = dx / r, dy / r, dz / r
            u += uk
            grad[0], grad[1], grad[2] = d1 * nx, d1 * ny, d1 * nz
            if hess:  # phi'' n n^T: see the module docstring
                _outer(nx, ny, nz, d2, Hc)
            _add_point(R, pf, link, ax, ay, az, grad, Hc, hess, J, g, H)
            active += 1
    # planes: each axis end of a capsule is repelled on its own, rho = n.x - c - radius (a segment's
    # point nearest a plane is an end; one term per end keeps the field smooth when the capsule lies
    # parallel to the plane, where "the lower end" would flip); a plane has no curvature: phi'' n n^T
    for c in range(capt.shape[0]):
        link = int(caps[c, 0])
        if link <= 1:
            continue
        for j in range(planes.shape[0]):
            nx, ny, nz = planes[j, 0], planes[j, 1], planes[j, 2]
            for e0 in range(0, 6, 3):
                rho = nx * capt[c, e0] + ny * capt[c, e0 + 1] + nz * capt[c, e0 + 2] - planes[j, 3] - capt[c, 6]
                if rho - rho0 < clear:
                    clear = rho - rho0
                if rho > rho1:
                    continue
                uk, d1, d2 = _phi(rho, k_rep, rho0, rho1, e_min)
                u += uk
                grad[0], grad[1], grad[2] = d1 * nx, d1 * ny, d1 * nz
                if hess:
                    _outer(nx, ny, nz, d2, Hc)
                _add_point(R, pf, link, capt[c, e0], capt[c, e0 + 1], capt[c, e0 + 2], grad, Hc, hess, J, g, H)
                active += 1
    # joint-limit repulsion: rho = q - q_min and q_max - q [rad], Jacobian +-1
    if k_lim > 0.0:
        for a in range(n):
            for side in range(2):
                rho = q[a] - q_min[a] if side == 0 else q_max[a] - q[a]
                if rho <= l_rho1:
                    uk, d1, d2 = _phi(rho, k_lim, 0.0, l_rho1, 1e-3)
                    u += uk
                    g[a] += d1 if side == 0 else -d1
                    if hess:
                        H[a, a] += d2
    return u, clear, math.sqrt(ex * ex + ey * ey + ez * ez), active


#: Controller constants layout ``c`` (built by NewtonAvoidanceController)
C_GAIN, C_EPS, C_LAMBDA_MAX, C_ZONE, C_VMAX = 0, 1, 2, 3, 4
#: Info layout: u, clearance, tcp error, active pairs, damping, sigma_min, limit bits, scale, closest (7)
I_U, I_CLEAR, I_ERR, I_PAIRS, I_LAMBDA, I_SIGMA, I_LIMITED, I_SCALE, I_CLOSEST = 0, 1, 2, 3, 4, 5, 6, 7, 8
INFO_LEN = 15


@njit(cache=True)
def _inputs_status(q, goal, table, m, planes):
    acc = 0.0
    for i in range(q.shape[0]):
        acc += q[i] - q[i]
    for i in range(3):
        acc += goal[i] - goal[i]
    for j in range(m):
        for i in range(7):
            acc += table[j, i] - table[j, i]
    for j in range(planes.shape[0]):
        for i in range(4):
            acc += planes[j, i] - planes[j, i]
    if acc != 0.0:
        return NONFINITE
    for j in range(m):
        if table[j, 6] < 0.0:
            return NEGATIVE
    return OK


@njit(cache=True)
def newton_control_kernel(
    P,
    caps,
    tcp,
    q,
    q_min,
    q_max,
    qd_max,
    goal,
    table,
    m,
    planes,
    p,
    c,
    R,
    pf,
    capt,
    T,
    J,
    Jt,
    g,
    H,
    s,
    closest,
    out,
    info,
):
    """One control cycle: evaluate at q, damped Newton direction s (3.37), out = -gain s, limits.

    ``table[:m]`` are the obstacle capsules, ``planes`` (kp, 4) the half-spaces; ``c`` the controller
    constants (C_*); ``info`` (INFO_LEN,) receives the I_* record (closest: distance, point on the
    robot, point on the obstacle).
    Returns a status (OK; NONFINITE for a non-finite input; NEGATIVE for an obstacle radius < 0;
    NONFINITE_RESULT when the command would not be finite); on any status but OK ``out`` is zero.
    """
    n = q.shape[0]
    status = _inputs_status(q, goal, table, m, planes)
    if status != OK:
        for a in range(n):
            out[a] = 0.0
        return status
    u, clear, err, active = evaluate(
        P, caps, tcp, q, q_min, q_max, goal, table[:m], planes, p, True, R, pf, capt, T, J, Jt, g, H, closest
    )
    lam, smin = newton_direction(H, g, c[C_EPS], c[C_LAMBDA_MAX], s)
    for a in range(n):
        out[a] = -c[C_GAIN] * s[a]
    limited, scale = limit_command(out, q, q_min, q_max, qd_max, c[C_ZONE], Jt, c[C_VMAX])
    acc = 0.0
    for a in range(n):
        acc += out[a] - out[a]
    if acc != 0.0:  # never command NaN
        for a in range(n):
            out[a] = 0.0
        return NONFINITE_RESULT
    info[I_U], info[I_CLEAR], info[I_ERR], info[I_PAIRS] = u, clear, err, active
    info[I_LAMBDA], info[I_SIGMA], info[I_LIMITED], info[I_SCALE] = lam, smin, limited, scale
    for i in range(7):
        info[I_CLOSEST + i] = closest[i]
    return OK
