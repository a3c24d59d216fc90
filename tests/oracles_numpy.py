"""Plain-numpy reference implementations of every Numba kernel (slow, obvious, independent)."""

from __future__ import annotations

import numpy as np


def dh_transform(alpha, a, d, q):
    """A_i = RotX(alpha) TransX(a) RotZ(q) TransZ(d) as a 4x4 product of elementary transforms."""
    rx = np.eye(4)
    rx[1:3, 1:3] = [[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]]
    tx = np.eye(4)
    tx[0, 3] = a
    rz = np.eye(4)
    rz[0:2, 0:2] = [[np.cos(q), -np.sin(q)], [np.sin(q), np.cos(q)]]
    tz = np.eye(4)
    tz[2, 3] = d
    return rx @ tx @ rz @ tz


def frames(m, q):
    T = np.eye(4)
    out = []
    for i in range(m.n):
        T = T @ dh_transform(m.alpha[i], m.a[i], m.d[i], q[i])
        out.append(T)
    return np.array(out)


def point_jacobian(m, q, link, point):
    T = frames(m, q)
    x = T[link - 1, :3, :3] @ point + T[link - 1, :3, 3]
    J = np.zeros((6, m.n))
    for j in range(link):
        k = T[j, :3, 2]
        J[:3, j] = np.cross(k, x - T[j, :3, 3])
        J[3:, j] = k
    return J


def com_jacobians(m, q):
    """Per link: COM linear Jacobian (3, n) and angular Jacobian (3, n), base frame."""
    T = frames(m, q)
    out = []
    for l in range(m.n):
        Jv = point_jacobian(m, q, l + 1, m.com[l])
        out.append((Jv[:3], Jv[3:], T[l, :3, :3]))
    return out


def mass_matrix_lagrangian(m, q):
    """M = sum_l m_l Jv_l^T Jv_l + Jw_l^T R_l I_l R_l^T Jw_l (the symbolic baseline's definition)."""
    M = np.zeros((m.n, m.n))
    for l, (Jv, Jw, R) in enumerate(com_jacobians(m, q)):
        M += m.mass[l] * Jv.T @ Jv + Jw.T @ (R @ m.inertia[l] @ R.T) @ Jw
    return M


def mass_matrix_gdahj(m, q):
    """GDAHJ with numpy 3-vectors: E_k, C_k, D_k recursions and M_ij = k_j.f_i + h_j.g_i (eq. 5.31)."""
    T = frames(m, q)
    n = m.n
    R, p = T[:, :3, :3], T[:, :3, 3]
    k = R[:, :, 2]
    r = np.einsum("nij,nj->ni", R, m.com)
    pc = p + r

    def skew(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    E = np.zeros((3, 3))
    C = np.zeros((3, 3))
    D = np.zeros(3)
    s = np.zeros(3)
    f = np.zeros((n, 3))
    g = np.zeros((n, 3))
    for i in range(n - 1, -1, -1):
        l = p[i + 1] - p[i] if i < n - 1 else np.zeros(3)
        sigma = m.mass[i + 1 :].sum()
        E = E + R[i] @ m.inertia[i] @ R[i].T
        C = C - m.mass[i] * skew(r[i]) @ skew(pc[i]) - skew(l) @ skew(s)
        D = D - m.mass[i] * r[i] - sigma * l
        f[i] = (C + E).T @ k[i]
        g[i] = np.cross(k[i], D)
        s = s + m.mass[i] * pc[i]
    h = np.cross(k, p)
    M = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            M[i, j] = M[j, i] = k[j] @ f[i] + h[j] @ g[i]
    return M


def christoffel_closed_form(m, q):
    """c_jm^i = k_i . sum_{l>=max(i,m)} [ (L_l k_j / 2) x k_m + (p_cl - p_i) x m_l k_j x (k_m x (p_cl - p_m)) ]."""
    T = frames(m, q)
    n = m.n
    R, p = T[:, :3, :3], T[:, :3, 3]
    k = R[:, :, 2]
    pc = p + np.einsum("nij,nj->ni", R, m.com)
    L = [R[l] @ (np.trace(m.inertia[l]) * np.eye(3) - 2 * m.inertia[l]) @ R[l].T for l in range(n)]
    G = np.zeros((n, n, n))
    for i in range(n):
        for j in range(n):
            for mm in range(j, n):
                tot = np.zeros(3)
                for l in range(max(i, mm), n):
                    tot += np.cross(0.5 * L[l] @ k[j], k[mm])
                    tot += np.cross(pc[l] - p[i], m.mass[l] * np.cross(k[j], np.cross(k[mm], pc[l] - p[mm])))
                G[i, j, mm] = G[i, mm, j] = k[i] @ tot
    return G


def rnea(m, q, qd, qdd):
    """Textbook base-frame Newton-Euler recursion."""
    T = frames(m, q)
    n = m.n
    R, p = T[:, :3, :3], T[:, :3, 3]
    w = np.zeros(3)
    wd = np.zeros(3)
    a = -np.asarray(m.gravity)
    prev = np.zeros(3)
    F, N, r = [], [], []
    for i in range(n):
        dp = p[i] - prev
        a = a + np.cross(wd, dp) + np.cross(w, np.cross(w, dp))
        k = R[i, :, 2]
        wd = wd + qdd[i] * k + np.cross(w, qd[i] * k)
        w = w + qd[i] * k
        ri = R[i] @ m.com[i]
        ac = a + np.cross(wd, ri) + np.cross(w, np.cross(w, ri))
        Iw = R[i] @ m.inertia[i] @ R[i].T
        F.append(m.mass[i] * ac)
        N.append(Iw @ wd + np.cross(w, Iw @ w))
        r.append(ri)
        prev = p[i]
    tau = np.zeros(n)
    f = np.zeros(3)
    nm = np.zeros(3)
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            nm = nm + np.cross(p[i + 1] - p[i], f)
        nm = nm + N[i] + np.cross(r[i], F[i])
        f = f + F[i]
        tau[i] = R[i, :, 2] @ nm
    return tau
