"""Numba kernels of the human capsule model (thesis sec. 3.2.2.3, eqs. 3.17-3.22).

Plain scalar arithmetic on float64 arrays, no allocation; the public functions in
``human_capsules.py`` validate inputs and call these. Capsule order (rows of start/end/frames):
0 torso, 1 upper arm left, 2 forearm left, 3 upper arm right, 4 forearm right, 5 leg left,
6 leg right. ``frames[i][:, c]`` is axis c of segment i's frame in the world (z along the axis).
"""

from __future__ import annotations

import math

from numba import njit

#: Layout of the packed geometry vector (see ``pack_geometry`` in human_capsules.py).
G_TORSO_BOTTOM, G_TORSO_TOP, G_CHEST, G_D1, G_D2, G_D3, G_D4, G_HIP_Z, G_LEG_OFFSET, G_KNEE, G_ANKLE, G_TORSO_R = range(
    12
)
GEOMETRY_LEN = 12


@njit(cache=True)
def arm_frames(yaw, angles, side, U, F):
    """Upper-arm frame U and forearm frame F (3, 3) in the world of one arm.

    angles = (flexion, abduction, elbow, humeral rotation) [rad]; side 0 = left, 1 = right.
    Body frame: x heading, y left, z up. Upper arm direction
    ``u = (sin fl cos ab, s sin ab, -cos fl cos ab)`` (s = +1 left, -1 right; abduction is outwards),
    flexion direction ``n0 = (cos fl, 0, sin fl)`` (always perpendicular to u); the elbow bends
    the forearm from u towards ``w = cos(rot) n0 + sin(rot) (u x n0)``:
    ``f = cos(el) u + sin(el) w``. U = [n0, u x n0, u], F = [-sin(el) u + cos(el) w, u x w, f].
    """
    fl, ab, el, ro = angles[0], angles[1], angles[2], angles[3]
    s = 1.0 - 2.0 * side
    cy, sy = math.cos(yaw), math.sin(yaw)
    ca = math.cos(ab)
    ux, uy, uz = math.sin(fl) * ca, s * math.sin(ab), -math.cos(fl) * ca
    nx, ny, nz = math.cos(fl), 0.0, math.sin(fl)
    bx, by, bz = uy * nz - uz * ny, uz * nx - ux * nz, ux * ny - uy * nx  # u x n0
    cr, sr = math.cos(ro), math.sin(ro)
    wx, wy, wz = cr * nx + sr * bx, cr * ny + sr * by, cr * nz + sr * bz
    ce, se = math.cos(el), math.sin(el)
    fx, fy, fz = ce * ux + se * wx, ce * uy + se * wy, ce * uz + se * wz
    xx, xy, xz = -se * ux + ce * wx, -se * uy + ce * wy, -se * uz + ce * wz
    ex, ey, ez = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx  # u x w, the elbow axis
    # columns, rotated by the heading Rz(yaw)
    _set_col(U, 0, cy, sy, nx, ny, nz)
    _set_col(U, 1, cy, sy, bx, by, bz)
    _set_col(U, 2, cy, sy, ux, uy, uz)
    _set_col(F, 0, cy, sy, xx, xy, xz)
    _set_col(F, 1, cy, sy, ex, ey, ez)
    _set_col(F, 2, cy, sy, fx, fy, fz)


@njit(cache=True, inline="always")
def _set_col(R, c, cy, sy, x, y, z):
    R[0, c] = cy * x - sy * y
    R[1, c] = sy * x + cy * y
    R[2, c] = z


@njit(cache=True)
def place_capsules(geom, x, y, yaw, dirs, legs, start, end):
    """Capsule axes (7, 3) from torso position, heading, unit arm directions (2, 2, 3), leg swings (2,).

    Eqs. 3.18-3.22: chest point ``p0 = (x, y, l)``, shoulder ``p1 = p0 + v1`` with
    ``v1 = R_chest (-d1, +-d2, 0)`` (chest IMU x down, y left, z forward), elbow ``p2 = p1 + d3 u``,
    wrist ``p3 = p2 + d4 f``. Legs hang from hips at ``(x, y) +- leg_offset * left`` and swing by
    ``legs[k]`` [rad] about the lateral axis (forward positive); their capsules run ankle -> knee.
    """
    hx, hy = math.cos(yaw), math.sin(yaw)
    lx, ly = -hy, hx
    start[0, 0] = x
    start[0, 1] = y
    start[0, 2] = geom[G_TORSO_BOTTOM]
    end[0, 0] = x
    end[0, 1] = y
    end[0, 2] = geom[G_TORSO_TOP]
    d2, d3, d4 = geom[G_D2], geom[G_D3], geom[G_D4]
    shoulder_z = geom[G_CHEST] + geom[G_D1]
    for k in range(2):
        s = 1.0 - 2.0 * k
        i = 1 + 2 * k
        p1x, p1y = x + s * d2 * lx, y + s * d2 * ly
        p2x, p2y, p2z = p1x + d3 * dirs[k, 0, 0], p1y + d3 * dirs[k, 0, 1], shoulder_z + d3 * dirs[k, 0, 2]
        start[i, 0], start[i, 1], start[i, 2] = p1x, p1y, shoulder_z
        end[i, 0], end[i, 1], end[i, 2] = p2x, p2y, p2z
        start[i + 1, 0], start[i + 1, 1], start[i + 1, 2] = p2x, p2y, p2z
        end[i + 1, 0] = p2x + d4 * dirs[k, 1, 0]
        end[i + 1, 1] = p2y + d4 * dirs[k, 1, 1]
        end[i + 1, 2] = p2z + d4 * dirs[k, 1, 2]
        j = 5 + k
        off = s * geom[G_LEG_OFFSET]
        sth, cth = math.sin(legs[k]), math.cos(legs[k])
        dx, dy, dz = sth * hx, sth * hy, -cth  # hip -> ankle direction
        hipx, hipy, hipz = x + off * lx, y + off * ly, geom[G_HIP_Z]
        a, kn = geom[G_ANKLE], geom[G_KNEE]
        start[j, 0], start[j, 1], start[j, 2] = hipx + a * dx, hipy + a * dy, hipz + a * dz
        end[j, 0], end[j, 1], end[j, 2] = hipx + kn * dx, hipy + kn * dy, hipz + kn * dz


@njit(cache=True)
def pose_from_angles(geom, x, y, yaw, angles, legs, start, end, frames, dirs):
    """Capsules and segment frames (7, 3, 3) from arm angles (2, 4); ``dirs`` (2, 2, 3) is scratch/out."""
    for k in range(2):
        arm_frames(yaw, angles[k], k, frames[1 + 2 * k], frames[2 + 2 * k])
        for c in range(3):
            dirs[k, 0, c] = frames[1 + 2 * k][c, 2]
            dirs[k, 1, c] = frames[2 + 2 * k][c, 2]
    place_capsules(geom, x, y, yaw, dirs, legs, start, end)
    hx, hy = math.cos(yaw), math.sin(yaw)
    T = frames[0]
    T[0, 0], T[1, 0], T[2, 0] = hx, hy, 0.0
    T[0, 1], T[1, 1], T[2, 1] = -hy, hx, 0.0
    T[0, 2], T[1, 2], T[2, 2] = 0.0, 0.0, 1.0
    for k in range(2):
        L = frames[5 + k]
        sth, cth = math.sin(legs[k]), math.cos(legs[k])
        # z: ankle -> knee (= -(hip -> ankle)), x: forward normal in the swing plane, y: left
        L[0, 2], L[1, 2], L[2, 2] = -sth * hx, -sth * hy, cth
        L[0, 0], L[1, 0], L[2, 0] = cth * hx, cth * hy, sth
        L[0, 1], L[1, 1], L[2, 1] = -hy, hx, 0.0


# internal API for other packages' kernels (the twin's coworker poses its capsules with them)
__all__ = ["GEOMETRY_LEN", "pose_from_angles"]
