"""Numba kernels of precision hand-guiding: the SVD pseudo-inverse (eqs. 4.19-4.20) and Alg. 4.1.

``solve_step`` builds the goal pose ``x_g = x_ref + alpha xdot dt`` (orientation: the rotation
``exp(alpha w dt)`` applied in the base frame) and runs Alg. 4.1 from ``q_seed``: repeat
``q += J^+(q) e`` with ``e = [p_g - p; rotvec(R_g R^T)]`` until the position error is below
``eps_p`` and the orientation error below ``eps_o``. Status (:class:`safecobot._kernel_call.Status`):
OK, NONFINITE (a non-finite input), NONFINITE_RESULT (the iteration diverged), NOT_CONVERGED within
``max_iter`` (``q_out`` then holds the last iterate; the caller must not use it).
Plain-numpy references live in the tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..._kernel_call import HELD_LIMIT, HELD_SPEED, NONFINITE, NONFINITE_RESULT, NOT_CONVERGED, OK
from ...kinematics._kernels import all_finite, frames_into, jacobian_from_frames, tcp_from_frames


@njit(cache=True)
def pinv_svd_kernel(J, rcond, out):
    """out (n, m) = sum_i v_i u_i^T / sigma_i over sigma_i > rcond sigma_max (eq. 4.20). Returns the rank."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    k = s.shape[0]
    cut = rcond * s[0] if k > 0 else 0.0
    if cut < 1e-150:
        cut = 1e-150
    m, n = J.shape
    for i in range(n):
        for j in range(m):
            out[i, j] = 0.0
    rank = 0
    for r in range(k):
        if s[r] > cut:
            rank += 1
            inv = 1.0 / s[r]
            for i in range(n):
                vi = Vt[r, i] * inv
                for j in range(m):
                    out[i, j] += vi * U[j, r]
    return rank


@njit(cache=True, inline="always")
def _rotvec(r00, r01, r02, r10, r11, r12, r20, r21, r22, out, off):
    """Rotation vector of R into out[off:off+3], exact up to and including pi (Shepperd's quaternion)."""
    t = r00 + r11 + r22
    if t >= r00 and t >= r11 and t >= r22:
        w = 0.5 * math.sqrt(1.0 + t)
        x, y, z = (r21 - r12) / (4 * w), (r02 - r20) / (4 * w), (r10 - r01) / (4 * w)
    elif r00 >= r11 and r00 >= r22:
        x = 0.5 * math.sqrt(max(1.0 + 2 * r00 - t, 0.0))
        w, y, z = (r21 - r12) / (4 * x), (r01 + r10) / (4 * x), (r02 + r20) / (4 * x)
    elif r11 >= r22:
        y = 0.5 * math.sqrt(max(1.0 + 2 * r11 - t, 0.0))
        w, x, z = (r02 - r20) / (4 * y), (r01 + r10) / (4 * y), (r12 + r21) / (4 * y)
    else:
        z = 0.5 * math.sqrt(max(1.0 + 2 * r22 - t, 0.0))
        w, x, y = (r10 - r01) / (4 * z), (r02 + r20) / (4 * z), (r12 + r21) / (4 * z)
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    sn = math.sqrt(x * x + y * y + z * z)
    if sn < 1e-12:
        f = 2.0
    else:
        f = 2.0 * math.atan2(sn, w) / sn
    out[off], out[off + 1], out[off + 2] = f * x, f * y, f * z


@njit(cache=True)
def goal_pose(T_ref, xdot, scale, dt, out):
    """out (4, 4) = goal pose: p_ref + scale v dt, exp(scale w dt) R_ref (rotation about base axes)."""
    h = scale * dt
    for r in range(3):
        out[r, 3] = T_ref[r, 3] + h * xdot[r]
    wx, wy, wz = h * xdot[3], h * xdot[4], h * xdot[5]
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    if th < 1e-12:
        a, b = 1.0, 0.5  # sin(th)/th, (1 - cos th)/th^2
    else:
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / (th * th)
    # Rodrigues: E = I + a K + b K^2, K = [w]x
    k = np.empty((3, 3))
    k[0, 0], k[0, 1], k[0, 2] = -b * (wy * wy + wz * wz), -a * wz + b * wx * wy, a * wy + b * wx * wz
    k[1, 0], k[1, 1], k[1, 2] = a * wz + b * wx * wy, -b * (wx * wx + wz * wz), -a * wx + b * wy * wz
    k[2, 0], k[2, 1], k[2, 2] = -a * wy + b * wx * wz, a * wx + b * wy * wz, -b * (wx * wx + wy * wy)
    for r in range(3):
        k[r, r] += 1.0
    for r in range(3):
        for c in range(3):
            out[r, c] = k[r, 0] * T_ref[0, c] + k[r, 1] * T_ref[1, c] + k[r, 2] * T_ref[2, c]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True)
def pose_error_kernel(T_goal, T, out):
    """out (6,) = [p_g - p; rotvec(R_g R^T)] (base frame)."""
    for r in range(3):
        out[r] = T_goal[r, 3] - T[r, 3]
    m = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            m[r, c] = T_goal[r, 0] * T[c, 0] + T_goal[r, 1] * T[c, 1] + T_goal[r, 2] * T[c, 2]
    _rotvec(m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2], out, 3)


@njit(cache=True)
def solve_step(P, tcp, q_seed, T_ref, xdot, scale, dt, eps_p, eps_o, max_iter, rcond, q_out, T_goal, res):
    """Alg. 4.1 towards ``goal_pose(T_ref, xdot, scale, dt)`` from ``q_seed``.

    res (3,) receives [iterations, position error [m], orientation error [rad]] at exit.
    """
    n = q_seed.shape[0]
    if q_seed.shape[0] != P.shape[0] or not all_finite(q_seed) or not all_finite(xdot):
        return NONFINITE
    goal_pose(T_ref, xdot, scale, dt, T_goal)
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    T = np.empty((4, 4))
    J = np.empty((6, n))
    Jp = np.empty((n, 6))
    e = np.empty(6)
    for i in range(n):
        q_out[i] = q_seed[i]
    it = 0
    while True:
        frames_into(P, q_out, R, p)  # line 09: forward kinematics
        tcp_from_frames(R, p, tcp, T)
        pose_error_kernel(T_goal, T, e)  # lines 05/10: error
        ep = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        eo = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
        res[0], res[1], res[2] = it, ep, eo
        if ep <= eps_p and eo <= eps_o:  # line 06
            return OK
        if it >= max_iter:
            return NOT_CONVERGED
        jacobian_from_frames(R, p, n - 1, T[0, 3], T[1, 3], T[2, 3], J)
        pinv_svd_kernel(J, rcond, Jp)  # line 07: eq. 4.20
        for i in range(n):  # line 08
            s = 0.0
            for j in range(6):
                s += Jp[i, j] * e[j]
            q_out[i] += s
        if not all_finite(q_out):
            return NONFINITE_RESULT
        it += 1


@njit(cache=True)
def limit_factors_kernel(q, qd, lo, hi, zone, out):
    """alpha_i of eq. 4.22 into out (n,); returns their product (eq. 4.23)."""
    prod = 1.0
    for i in range(q.shape[0]):
        a = 1.0
        if qd[i] < 0.0:
            d = (q[i] - lo[i]) / zone
            d = 0.0 if d < 0.0 else (1.0 if d > 1.0 else d)
            a = 0.5 * (1.0 - math.cos(math.pi * d))
        elif qd[i] > 0.0:
            d = (hi[i] - q[i]) / zone
            d = 0.0 if d < 0.0 else (1.0 if d > 1.0 else d)
            a = 0.5 * (1.0 - math.cos(math.pi * d))
        out[i] = a
        prod *= a
    return prod


@njit(cache=True)
def guide_kernel(
    P,
    tcp,
    seed,
    q_prev,
    T_ref,
    xdot,
    dt,
    eps_p,
    eps_o,
    max_iter,
    rcond,
    lo,
    hi,
    zone,
    step_max,
    q_min,
    q_max,
    q_out,
    T_goal,
    factors,
    res,
):
    """The position update of sec. 4.1.7-4.1.9 in one call.

    Alg. 4.1 for ``xdot`` (alpha = 1) -> q1; alpha_min (eqs. 4.22-4.23) at q1 for the motion
    q1 - seed; if alpha_min < 1 solve again for alpha_min xdot; if a joint would then move more than
    ``step_max`` from ``q_prev`` in this cycle, solve again slower. res (5,) = [iterations,
    position residual [m], alpha_min at q1, scale applied, 1 if speed-limited]. Status: OK, NONFINITE,
    NONFINITE_RESULT, NOT_CONVERGED, or the outcomes HELD_SPEED (still too fast) and HELD_LIMIT
    (outside [q_min, q_max]): the step is refused and the robot holds.
    """
    n = seed.shape[0]
    r = np.empty(3)
    qd = np.empty(n)
    status = solve_step(P, tcp, seed, T_ref, xdot, 1.0, dt, eps_p, eps_o, max_iter, rcond, q_out, T_goal, r)
    its = r[0]
    res[0], res[1], res[2], res[3], res[4] = its, r[1], 1.0, 1.0, 0.0
    if status != OK:
        return status
    for i in range(n):
        qd[i] = q_out[i] - seed[i]
    alpha = limit_factors_kernel(q_out, qd, lo, hi, zone, factors)
    res[2] = alpha
    scale = 1.0
    if alpha < 1.0:
        scale = alpha
        status = solve_step(P, tcp, seed, T_ref, xdot, scale, dt, eps_p, eps_o, max_iter, rcond, q_out, T_goal, r)
        its += r[0]
        res[0], res[1], res[3] = its, r[1], scale
        if status != OK:
            return status
    ratio = 0.0
    for i in range(n):
        v = abs(q_out[i] - q_prev[i]) / step_max[i]
        if v > ratio:
            ratio = v
    if ratio > 1.0:
        scale *= 0.999 / ratio
        res[3], res[4] = scale, 1.0
        status = solve_step(P, tcp, seed, T_ref, xdot, scale, dt, eps_p, eps_o, max_iter, rcond, q_out, T_goal, r)
        its += r[0]
        res[0], res[1] = its, r[1]
        if status != OK:
            return status
        for i in range(n):
            if abs(q_out[i] - q_prev[i]) > step_max[i]:
                return HELD_SPEED
    for i in range(n):
        if q_out[i] < q_min[i] or q_out[i] > q_max[i]:
            return HELD_LIMIT
    return OK


@njit(cache=True)
def hand_wrench_kernel(u, R_b_e, R_e_s, p_e_s, com_s, mg, out):
    """Eqs. 4.1-4.3, 4.5-4.9 in scalar code: out rows f^e, f^b, m^e, m_xy (base), m_z (base), (5, 3).

    ``u`` (6,) is the wrench on the sensor, ``mg`` the tool weight [N] (w = (0, 0, -mg) in the base frame).
    """
    # w in the sensor frame: R_s_b w = R_s_e R_e_b w = R_e_s^T R_b_e^T (0, 0, -mg)
    we = np.empty(3)
    ws = np.empty(3)
    for i in range(3):
        we[i] = -mg * R_b_e[2, i]
    for i in range(3):
        ws[i] = R_e_s[0, i] * we[0] + R_e_s[1, i] * we[1] + R_e_s[2, i] * we[2]
    d = np.empty(3)
    for i in range(3):
        d[i] = u[i] - ws[i]
    for i in range(3):  # eq. 4.1
        out[0, i] = R_e_s[i, 0] * d[0] + R_e_s[i, 1] * d[1] + R_e_s[i, 2] * d[2]
    for i in range(3):  # eq. 4.3
        out[1, i] = R_b_e[i, 0] * out[0, 0] + R_b_e[i, 1] * out[0, 1] + R_b_e[i, 2] * out[0, 2]
    fs = np.empty(3)  # R_s_e f^e
    for i in range(3):
        fs[i] = R_e_s[0, i] * out[0, 0] + R_e_s[1, i] * out[0, 1] + R_e_s[2, i] * out[0, 2]
    px, py, pz = p_e_s[0], p_e_s[1], p_e_s[2]
    cx, cy, cz = com_s[0], com_s[1], com_s[2]
    t0 = u[3] - (py * fs[2] - pz * fs[1]) - (cy * ws[2] - cz * ws[1])
    t1 = u[4] - (pz * fs[0] - px * fs[2]) - (cz * ws[0] - cx * ws[2])
    t2 = u[5] - (px * fs[1] - py * fs[0]) - (cx * ws[1] - cy * ws[0])
    for i in range(3):  # eq. 4.5
        out[2, i] = R_e_s[i, 0] * t0 + R_e_s[i, 1] * t1 + R_e_s[i, 2] * t2
    mx, my, mz = out[2, 0], out[2, 1], out[2, 2]
    for i in range(3):  # eqs. 4.6-4.9
        out[3, i] = R_b_e[i, 0] * mx + R_b_e[i, 1] * my
        out[4, i] = R_b_e[i, 2] * mz


@njit(cache=True)
def _point_of_frame_n(R, p, pt, out):
    k = R.shape[0] - 1
    for r in range(3):
        out[r] = p[k, r] + R[k, r, 0] * pt[0] + R[k, r, 1] * pt[1] + R[k, r, 2] * pt[2]


@njit(cache=True)
def contact_kernel(
    P,
    tcp,
    q,
    seed,
    reading,
    R_n_s,
    p_n_s,
    tau_ex,
    sensor_mg,
    sensor_com_n,
    payload_mg,
    payload_com_n,
    K,
    deadband,
    qd_n_max,
    lo,
    hi,
    zone,
    rcond,
    smoothing,
    tau_f,
    tau_c,
    tau_fs,
    qd_n,
):
    """Eqs. 4.26-4.29 in one call; returns True when |tau_f| exceeds the dead zone (qd_n then set), else False.

    tau_c = tau_ex - tau_fs - tau_ws + tau_payload at the measured q; tau_f (state) follows it through a
    first-order filter, ``tau_f += smoothing (tau_c - tau_f)``; qd_n = N(seed) K tau_f scaled by
    (|tau_f| - deadband) / |tau_f|, capped at qd_n_max and multiplied by the factors of eq. 4.22.
    """
    n = q.shape[0]
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    J = np.empty((6, n))
    x = np.empty(3)
    frames_into(P, q, R, p)
    k = n - 1
    # eq. 4.27: J_s^T [R_b_s u_f; R_b_s u_m]
    _point_of_frame_n(R, p, p_n_s, x)
    jacobian_from_frames(R, p, k, x[0], x[1], x[2], J)
    f = np.empty(3)
    mo = np.empty(3)
    for r in range(3):
        a = 0.0
        b = 0.0
        for c in range(3):
            rbs = R[k, r, 0] * R_n_s[0, c] + R[k, r, 1] * R_n_s[1, c] + R[k, r, 2] * R_n_s[2, c]
            a += rbs * reading[c]
            b += rbs * reading[3 + c]
        f[r] = a
        mo[r] = b
    for j in range(n):
        tau_fs[j] = (
            J[0, j] * f[0] + J[1, j] * f[1] + J[2, j] * f[2] + J[3, j] * mo[0] + J[4, j] * mo[1] + J[5, j] * mo[2]
        )
        tau_c[j] = tau_ex[j] - tau_fs[j]
    # eq. 4.26 (sensor weight, subtracted) and the modelled payload's weight (added back)
    if sensor_mg != 0.0:
        _point_of_frame_n(R, p, sensor_com_n, x)
        jacobian_from_frames(R, p, k, x[0], x[1], x[2], J)
        for j in range(n):
            tau_c[j] -= -sensor_mg * J[2, j]
    if payload_mg != 0.0:
        _point_of_frame_n(R, p, payload_com_n, x)
        jacobian_from_frames(R, p, k, x[0], x[1], x[2], J)
        for j in range(n):
            tau_c[j] += -payload_mg * J[2, j]
    norm = 0.0
    for j in range(n):
        tau_f[j] += smoothing * (tau_c[j] - tau_f[j])
        norm += tau_f[j] * tau_f[j]
        qd_n[j] = 0.0
    norm = math.sqrt(norm)
    if not norm > deadband:
        return False
    # eq. 4.29 at the seed: qd_n = (I - J^+ J) K tau_eff
    frames_into(P, seed, R, p)
    T = np.empty((4, 4))
    tcp_from_frames(R, p, tcp, T)
    jacobian_from_frames(R, p, k, T[0, 3], T[1, 3], T[2, 3], J)
    Jp = np.empty((n, 6))
    pinv_svd_kernel(J, rcond, Jp)
    s = (norm - deadband) / norm
    v = np.empty(n)
    for j in range(n):
        v[j] = K[j] * tau_f[j] * s
    w = np.empty(6)
    for r in range(6):
        a = 0.0
        for j in range(n):
            a += J[r, j] * v[j]
        w[r] = a
    sp = 0.0
    for i in range(n):
        a = v[i]
        for r in range(6):
            a -= Jp[i, r] * w[r]
        qd_n[i] = a
        sp += a * a
    sp = math.sqrt(sp)
    if sp > qd_n_max:
        for i in range(n):
            qd_n[i] *= qd_n_max / sp
    fac = np.empty(n)
    limit_factors_kernel(seed, qd_n, lo, hi, zone, fac)
    for i in range(n):
        qd_n[i] *= fac[i]
    return True
