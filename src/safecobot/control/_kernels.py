"""The compiled control step of the collision-avoidance controller (thesis sec. 3.3.5), one Numba kernel.

``avoidance_step_kernel`` does a whole cycle on preallocated buffers (no allocation): forward
kinematics, the robot's capsules, every robot capsule against every human capsule, the relative
velocity at the closest points, repulsion (eqs. 3.23-3.28) with reshaping (Alg. 3.2), attraction
(eqs. 3.29-3.32, Alg. 3.3), both damped-least-squares solves (eqs. 3.33-3.35) and the limits.
Its plain-numpy twin is :class:`safecobot.control.reference.ReferenceAvoidanceController`.

All numbers live in one float64 ``block`` owned by the controller:
``[config (CFG_LEN) | state (STATE_LEN) | info (INFO_LEN) | q_min, q_max, qd_max (3n) | work]``, the work
area holding the link frames R (n, 3, 3) and p (n, 3), the robot's capsule table (kr, 7), the two
(6, n) Jacobians and the pairwise result buffer.
Status codes (:class:`safecobot._kernel_call.Status`): OK; NONFINITE (an input holds NaN or
infinity, or coordinates beyond ±COORD_LIMIT); SHAPE; NEGATIVE (a human capsule radius < 0);
CAPACITY (more human capsules than the controller was built for); NONFINITE_RESULT.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import CAPACITY, NONFINITE, NONFINITE_RESULT, OK, SHAPE
from ..geometry._capsule_kernels import M_DIST, M_I, M_J, M_N, M_PA, M_PB, buffer_length, pairwise_core, table_status
from ..geometry._segment_kernels import COORD_LIMIT
from ..kinematics._kernels import capsules_from_frames, frames_into, jacobian_from_frames

# ----------------------------------------------------------------------------------- block layout
#: Config section (copied from AvoidanceConfig and the model when the controller is built).
(
    C_DT,
    C_D1,
    C_CV,
    C_DCR,
    C_K1,
    C_K2,
    C_L1,
    C_L2,
    C_VREPMAX,
    C_VMAX,
    C_TAU,
    C_KP,
    C_KI,
    C_IMAX,
    C_LAMBDA,
    C_ZONE,
    C_KMAX,
    C_FILTER,
) = range(18)
CFG_LEN = 18
#: State section: last gamma, gamma at the last switch, time since it [s], mode (1 = avoidance
#: active), quasi-integral psi_i (3) [m/s], number of steps since reset, filtered v_rel [m/s].
S_GAMMA, S_GAMMA0, S_T, S_ACTIVE, S_PSI, S_STEPS, S_VREL = 0, 1, 2, 3, 4, 7, 8
STATE_LEN = 9
#: Info section (what AvoidanceInfo reads).
I_DMIN = 0  # minimum signed capsule distance [m] (inf without human capsules)
I_R1 = 1  # closest point on the robot (capsule axis), base frame (3) [m]
I_R2 = 4  # closest point on the human (capsule axis) (3) [m]
I_S = 7  # repulsion direction s (3)
I_VREL = 10  # relative velocity along s (eq. 3.24 context) [m/s]
I_D0 = 11  # influence distance d0 [m]
I_VREP1 = 12  # eq. 3.25, capped [m/s]
I_VREP2 = 13  # eq. 3.27 [m/s]
I_C = 14  # eq. 3.28
I_VREP = 15  # v_rep = min(v_rep1 + v_rep2, v_rep_max) [m/s]
I_VREPMOD = 16  # gamma v_rep [m/s]
I_GAMMA = 17  # reshaping coefficient
I_BETA = 18  # eq. 3.32
I_BETA_EFF = 19  # attraction scale applied: 1 - gamma (1 - beta)
I_ROBOT_CAP = 20  # index of the closest robot capsule (-1 without human capsules)
I_LINK = 21  # its link number (0 = base)
I_HUMAN_CAP = 22  # index of the closest human capsule (-1 without)
I_HUMAN_T = 23  # fraction along that human capsule's axis of r2
I_LIMITED = 24  # bits of control.limits: 1 velocity scaled, 2 position clipped, 4 EEF capped
I_IN_ZONE = 25  # 1 when d_min - d_cr < d0
I_EEF = 26  # EEF (TCP) position (3) [m]
I_ERR = 29  # e = p_e - p_g (3) [m]
I_VATT = 32  # v_e.att applied, beta_eff (psi_p + psi_i) (3) [m/s]
I_VCP = 35  # v_cp.rep = gamma v_rep s (3) [m/s]
I_VROBOT = 38  # robot velocity at r1, J(r1) qd (3) [m/s]
I_VHUMAN = 41  # human velocity at r2 (3) [m/s]
I_PSI = 44  # quasi-integral psi_i after this step (3) [m/s]
I_ACTIVE = 47  # mode of this step
I_SCALE = 48  # product of the velocity and EEF scale factors
I_VREL_F = 49  # low-passed v_rel used in eqs. 3.26, 3.27 [m/s]
INFO_LEN = 50
STATE0 = CFG_LEN
INFO0 = CFG_LEN + STATE_LEN
LIM0 = CFG_LEN + STATE_LEN + INFO_LEN


def block_length(n: int, kr: int, kmax: int) -> int:
    """Length of the block for an n-joint robot with kr capsules and up to kmax human capsules."""
    return LIM0 + 3 * n + 12 * n + 7 * kr + 12 * n + buffer_length.py_func(kr, kmax)


# ------------------------------------------------------------------------------------- equations
@njit(cache=True, inline="always")
def influence_distance(v_rel, d1, cv):
    """d0 of eq. 3.26 [m]."""
    return d1 - cv * v_rel if v_rel < 0.0 else d1


@njit(cache=True, inline="always")
def distance_repulsion(d_min, d0, dcr, k1, cap):
    """v_rep1 of eq. 3.25 [m/s], capped at ``cap`` (and equal to it for d_min <= d_cr)."""
    gap = d_min - dcr
    if gap >= d0:
        return 0.0
    if gap <= 0.0:
        return cap
    return min(k1 * (d0 / gap - 1.0), cap)


@njit(cache=True, inline="always")
def proximity_blend(d_min, l1, l2):
    """c of eq. 3.28."""
    if d_min <= l1:
        return 1.0
    if d_min >= l2:
        return 0.0
    return 0.5 * (1.0 + np.cos(np.pi * (d_min - l1) / (l2 - l1)))


@njit(cache=True, inline="always")
def velocity_repulsion(v_rel, c, k2):
    """v_rep2 of eq. 3.27 [m/s]."""
    return -c * k2 * v_rel if v_rel < 0.0 else 0.0


@njit(cache=True, inline="always")
def attraction_scale(d_min, d0, dcr):
    """beta of eq. 3.32; 0 at and below d_cr, 1 without anyone (d_min = inf)."""
    gap = d_min - dcr
    if gap <= 0.0:
        return 0.0
    if gap == np.inf:
        return 1.0
    x = gap / d0
    return np.tanh(0.5 * x * x)  # = 2 / (1 + exp(-x^2)) - 1, without its cancellation at small x


@njit(cache=True)
def dls3_into(J, lam2, vx, vy, vz, out, add):
    """out (n,) (+)= J^T (J J^T + lam2 I)^-1 v with J the first 3 rows of the (6, n) J (eqs. 3.33, 3.34).

    The 3x3 system is symmetric positive definite (lam2 > 0); it is solved by Cholesky in scalar
    arithmetic. ``add`` = False overwrites out.
    """
    n = J.shape[1]
    a00 = lam2
    a01 = 0.0
    a02 = 0.0
    a11 = lam2
    a12 = 0.0
    a22 = lam2
    for j in range(n):
        x = J[0, j]
        y = J[1, j]
        z = J[2, j]
        a00 += x * x
        a01 += x * y
        a02 += x * z
        a11 += y * y
        a12 += y * z
        a22 += z * z
    l00 = np.sqrt(a00)
    l10 = a01 / l00
    l20 = a02 / l00
    l11 = np.sqrt(a11 - l10 * l10)
    l21 = (a12 - l20 * l10) / l11
    l22 = np.sqrt(a22 - l20 * l20 - l21 * l21)
    # forward then back substitution: L L^T y = v
    w0 = vx / l00
    w1 = (vy - l10 * w0) / l11
    w2 = (vz - l20 * w0 - l21 * w1) / l22
    y2 = w2 / l22
    y1 = (w1 - l21 * y2) / l11
    y0 = (w0 - l10 * y1 - l20 * y2) / l00
    for j in range(n):
        v = J[0, j] * y0 + J[1, j] * y1 + J[2, j] * y2
        out[j] = out[j] + v if add else v


@njit(cache=True, inline="always")
def _finite3(x):
    """Every entry of the 3-D x finite and within ±COORD_LIMIT."""
    acc = 0.0
    m = 0.0
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            for k in range(x.shape[2]):
                v = x[i, j, k]
                acc += v - v
                m = max(m, abs(v))
    return acc == 0.0 and m <= COORD_LIMIT


@njit(cache=True, inline="always")
def _finite1(x):
    """Every entry of the 1-D x finite and within ±COORD_LIMIT."""
    acc = 0.0
    m = 0.0
    for i in range(x.shape[0]):
        acc += x[i] - x[i]
        m = max(m, abs(x[i]))
    return acc == 0.0 and m <= COORD_LIMIT


# ----------------------------------------------------------------------------------------- kernel
@njit(cache=True)
def limit_command(out, q, qmin, qmax, qdmax, zone, Je, vmax):
    """Steps 1-3 of ``control.limits.apply_limits`` on the command ``out`` (n,) [rad/s], in place.

    Uniform scaling into ``qdmax``, clipping into the velocity interval the position limits allow
    within ``zone`` [rad] of a limit, then a uniform cap of the EEF speed |Je out| at ``vmax``.
    Returns (bits: 1 velocity scaled, 2 position clipped, 4 EEF capped; scale of steps 1 and 3).
    """
    n = out.shape[0]
    limited = 0
    scale = 1.0
    for j in range(n):
        a = abs(out[j])
        if a > qdmax[j]:
            scale = min(scale, qdmax[j] / a)
    if scale < 1.0:
        limited |= 1
        for j in range(n):
            out[j] *= scale
    clipped = False
    for j in range(n):
        up = max(qmax[j] - q[j], 0.0)
        down = max(q[j] - qmin[j], 0.0)
        hi = qdmax[j] * min(1.0, up / zone)
        lo = -qdmax[j] * min(1.0, down / zone)
        v = out[j]
        if v > hi:
            out[j] = hi
            clipped = True
        elif v < lo:
            out[j] = lo
            clipped = True
    if clipped:
        limited |= 2
    wx = wy = wz = 0.0
    for j in range(n):
        wx += Je[0, j] * out[j]
        wy += Je[1, j] * out[j]
        wz += Je[2, j] * out[j]
    speed = np.sqrt(wx * wx + wy * wy + wz * wz)
    if speed > vmax:
        f = vmax / speed
        scale *= f
        limited |= 4
        for j in range(n):
            out[j] *= f
    return limited, scale


@njit(cache=True, error_model="numpy")
def avoidance_step_kernel(P, tcp, caps, block, q, qd, goal, human, hvel, active, out):
    """One control cycle; writes the joint velocity command into out (n,) and the info section.

    Parameters
    ----------
    P : (n, COLS) packed model; tcp : (4, 4) frame n -> TCP; caps : (kr, 8) robot capsules.
    block : the controller's buffer (layout above).
    q, qd : (n,) joint positions [rad] and velocities [rad/s] (qd gives the robot's velocity at r1).
    goal : (3,) goal point p_g, base frame [m].
    human : (k, 7) human capsules [start, end, radius], base frame [m]; k may be 0.
    hvel : (k, 2, 3) velocities of their start and end points [m/s].
    active : 1 = collision avoidance on (repulsion and beta), 0 = off (path tracking only).
    """
    n = P.shape[0]
    kr = caps.shape[0]
    k = human.shape[0]
    if q.shape[0] != n or qd.shape[0] != n or goal.shape[0] != 3 or out.shape[0] != n:
        return SHAPE
    if human.shape[1] != 7:
        return SHAPE
    if k > int(block[C_KMAX]):
        return CAPACITY
    if hvel.shape[0] != k or hvel.shape[1] != 2 or hvel.shape[2] != 3:
        return SHAPE
    if not (_finite1(q) and _finite1(qd) and _finite1(goal) and _finite3(hvel)):
        return NONFINITE
    status = table_status(human)
    if status != OK:
        return status

    dt = block[C_DT]
    dcr = block[C_DCR]
    vrep_max = block[C_VREPMAX]
    st = block[STATE0 : STATE0 + STATE_LEN]
    info = block[INFO0 : INFO0 + INFO_LEN]
    qmin = block[LIM0 : LIM0 + n]
    qmax = block[LIM0 + n : LIM0 + 2 * n]
    qdmax = block[LIM0 + 2 * n : LIM0 + 3 * n]
    o = LIM0 + 3 * n
    R = block[o : o + 9 * n].reshape((n, 3, 3))
    o += 9 * n
    p = block[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    A = block[o : o + 7 * kr].reshape((kr, 7))
    o += 7 * kr
    Jc = block[o : o + 6 * n].reshape((6, n))
    o += 6 * n
    Je = block[o : o + 6 * n].reshape((6, n))
    o += 6 * n

    # forward kinematics and the robot's capsules in the base frame
    frames_into(P, q, R, p)
    capsules_from_frames(R, p, caps, A)

    # closest pair, relative velocity along s (eq. 3.24)
    d_min = np.inf
    r1x = r1y = r1z = r2x = r2y = r2z = 0.0
    sx = sy = sz = 0.0
    bi = -1
    bj = -1
    link = 0
    th = 0.0
    vrx = vry = vrz = vhx = vhy = vhz = 0.0
    v_rel = 0.0
    if k > 0:
        buf = block[o : o + buffer_length(kr, k)]
        pairwise_core(A[:, 0:3], A[:, 3:6], A[:, 6], human[:, 0:3], human[:, 3:6], human[:, 6], buf)
        m0 = kr * k
        d_min = buf[m0 + M_DIST]
        bi = int(buf[m0 + M_I])
        bj = int(buf[m0 + M_J])
        r1x, r1y, r1z = buf[m0 + M_PA], buf[m0 + M_PA + 1], buf[m0 + M_PA + 2]
        r2x, r2y, r2z = buf[m0 + M_PB], buf[m0 + M_PB + 1], buf[m0 + M_PB + 2]
        # the geometry normal points from the robot (A) towards the human (B); s is its opposite
        sx, sy, sz = -buf[m0 + M_N], -buf[m0 + M_N + 1], -buf[m0 + M_N + 2]
        link = int(caps[bi, 0])
        if link >= 1:
            jacobian_from_frames(R, p, link - 1, r1x, r1y, r1z, Jc)
        else:
            for r in range(6):
                for j in range(n):
                    Jc[r, j] = 0.0
        for j in range(n):
            vrx += Jc[0, j] * qd[j]
            vry += Jc[1, j] * qd[j]
            vrz += Jc[2, j] * qd[j]
        hx = human[bj, 3] - human[bj, 0]
        hy = human[bj, 4] - human[bj, 1]
        hz = human[bj, 5] - human[bj, 2]
        hh = hx * hx + hy * hy + hz * hz
        if hh > 1e-200:
            th = ((r2x - human[bj, 0]) * hx + (r2y - human[bj, 1]) * hy + (r2z - human[bj, 2]) * hz) / hh
            th = min(max(th, 0.0), 1.0)
        vhx = (1.0 - th) * hvel[bj, 0, 0] + th * hvel[bj, 1, 0]
        vhy = (1.0 - th) * hvel[bj, 0, 1] + th * hvel[bj, 1, 1]
        vhz = (1.0 - th) * hvel[bj, 0, 2] + th * hvel[bj, 1, 2]
        v_rel = (vrx - vhx) * sx + (vry - vhy) * sy + (vrz - vhz) * sz
    else:
        for r in range(6):
            for j in range(n):
                Jc[r, j] = 0.0

    # low-pass of v_rel (first-order, exact discretisation; the first step starts from v_rel)
    if st[S_STEPS] == 0.0 or block[C_FILTER] <= 0.0:
        vf = v_rel
    else:
        w = -np.expm1(-dt / block[C_FILTER])
        vf = st[S_VREL] + w * (v_rel - st[S_VREL])
    st[S_VREL] = vf

    # repulsion amplitude (eqs. 3.25-3.28)
    d0 = influence_distance(vf, block[C_D1], block[C_CV])
    v1 = distance_repulsion(d_min, d0, dcr, block[C_K1], vrep_max)
    cc = proximity_blend(d_min, block[C_L1], block[C_L2])
    v2 = velocity_repulsion(vf, cc, block[C_K2])
    vrep = min(v1 + v2, vrep_max)

    # reshaping (Alg. 3.2, generalised to both switch directions)
    act = 1.0 if active != 0 else 0.0
    if act != st[S_ACTIVE]:
        st[S_ACTIVE] = act
        st[S_GAMMA0] = st[S_GAMMA]
        st[S_T] = 0.0
    gamma = act + (st[S_GAMMA0] - act) * np.exp(-st[S_T] / block[C_TAU])
    st[S_GAMMA] = gamma
    st[S_T] += dt
    st[S_STEPS] += 1.0
    vmod = gamma * vrep
    vcx = vmod * sx
    vcy = vmod * sy
    vcz = vmod * sz

    # attraction at the EEF (eqs. 3.29-3.32, Alg. 3.3)
    kn = n - 1
    tpx, tpy, tpz = tcp[0, 3], tcp[1, 3], tcp[2, 3]
    pex = p[kn, 0] + R[kn, 0, 0] * tpx + R[kn, 0, 1] * tpy + R[kn, 0, 2] * tpz
    pey = p[kn, 1] + R[kn, 1, 0] * tpx + R[kn, 1, 1] * tpy + R[kn, 1, 2] * tpz
    pez = p[kn, 2] + R[kn, 2, 0] * tpx + R[kn, 2, 1] * tpy + R[kn, 2, 2] * tpz
    jacobian_from_frames(R, p, kn, pex, pey, pez, Je)
    ex = pex - goal[0]
    ey = pey - goal[1]
    ez = pez - goal[2]
    in_zone = d_min - dcr < d0
    if act == 0.0 or not in_zone:
        ki_dt = block[C_KI] * dt
        st[S_PSI] -= ki_dt * ex
        st[S_PSI + 1] -= ki_dt * ey
        st[S_PSI + 2] -= ki_dt * ez
        nrm = np.sqrt(st[S_PSI] ** 2 + st[S_PSI + 1] ** 2 + st[S_PSI + 2] ** 2)
        if nrm > block[C_IMAX]:
            f = block[C_IMAX] / nrm
            st[S_PSI] *= f
            st[S_PSI + 1] *= f
            st[S_PSI + 2] *= f
    beta = attraction_scale(d_min, d0, dcr)
    beta_eff = 1.0 - gamma * (1.0 - beta)
    kp = block[C_KP]
    vax = beta_eff * (st[S_PSI] - kp * ex)
    vay = beta_eff * (st[S_PSI + 1] - kp * ey)
    vaz = beta_eff * (st[S_PSI + 2] - kp * ez)

    # joint velocities: DLS at the EEF (3.34) plus DLS at the closest point (3.33), summed (3.35)
    lam2 = block[C_LAMBDA] * block[C_LAMBDA]
    dls3_into(Je, lam2, vax, vay, vaz, out, False)
    dls3_into(Jc, lam2, vcx, vcy, vcz, out, True)

    # limits: velocity scaling, position clipping, EEF speed cap (control.limits)
    limited, scale = limit_command(out, q, qmin, qmax, qdmax, block[C_ZONE], Je, block[C_VMAX])
    acc = 0.0
    for j in range(n):
        acc += out[j] - out[j]
    if acc != 0.0:
        for j in range(n):
            out[j] = 0.0
        return NONFINITE_RESULT

    # info
    info[I_DMIN] = d_min
    info[I_R1], info[I_R1 + 1], info[I_R1 + 2] = r1x, r1y, r1z
    info[I_R2], info[I_R2 + 1], info[I_R2 + 2] = r2x, r2y, r2z
    info[I_S], info[I_S + 1], info[I_S + 2] = sx, sy, sz
    info[I_VREL] = v_rel
    info[I_D0] = d0
    info[I_VREP1] = v1
    info[I_VREP2] = v2
    info[I_C] = cc
    info[I_VREP] = vrep
    info[I_VREPMOD] = vmod
    info[I_GAMMA] = gamma
    info[I_BETA] = beta
    info[I_BETA_EFF] = beta_eff
    info[I_ROBOT_CAP] = bi
    info[I_LINK] = link if bi >= 0 else -1
    info[I_HUMAN_CAP] = bj
    info[I_HUMAN_T] = th
    info[I_LIMITED] = limited
    info[I_IN_ZONE] = 1.0 if in_zone else 0.0
    info[I_EEF], info[I_EEF + 1], info[I_EEF + 2] = pex, pey, pez
    info[I_ERR], info[I_ERR + 1], info[I_ERR + 2] = ex, ey, ez
    info[I_VATT], info[I_VATT + 1], info[I_VATT + 2] = vax, vay, vaz
    info[I_VCP], info[I_VCP + 1], info[I_VCP + 2] = vcx, vcy, vcz
    info[I_VROBOT], info[I_VROBOT + 1], info[I_VROBOT + 2] = vrx, vry, vrz
    info[I_VHUMAN], info[I_VHUMAN + 1], info[I_VHUMAN + 2] = vhx, vhy, vhz
    info[I_PSI], info[I_PSI + 1], info[I_PSI + 2] = st[S_PSI], st[S_PSI + 1], st[S_PSI + 2]
    info[I_ACTIVE] = act
    info[I_SCALE] = scale
    info[I_VREL_F] = vf
    return OK


# internal API for other packages' kernels (control.newton's controller applies the same limits)
__all__ = ["limit_command"]
