"""Numba kernel of the scripted coworker: timeline lookup, pose, capsules and mocap poses.

The script is compiled into a table (one row per straight walk leg, stand or arm motion; columns
``C_*``); evaluating it at time t is a binary search plus closed-form interpolation, so
``Coworker.apply`` costs about a microsecond and allocates nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..perception._human_kernels import GEOMETRY_LEN, pose_from_angles
from ._sensor_math import _mat2quat, _store

(C_T0, C_T1, C_X0, C_Y0, C_X1, C_Y1, C_YAW0, C_DYAW, C_TURN, C_S0, C_SPEED, C_LEG_AMP, C_STEP, C_MOVE) = range(14)
C_A0, C_A1 = 14, 22
NCOL = 30
#: Sway parameters: per axis (x, y) three (amplitude, angular frequency, phase) triples.
SWAY_LEN = 18
#: Parameter vector: capsule geometry (GEOMETRY_LEN), then the sway (SWAY_LEN), then the leading leg (+-1).
P_SWAY = GEOMETRY_LEN
P_LEAD = GEOMETRY_LEN + SWAY_LEN
PARAM_LEN = P_LEAD + 1
#: Flat work buffer: start (7, 3), end (7, 3), frames (7, 3, 3), dirs (2, 2, 3), angles (2, 4), legs (2,).
W_START, W_END, W_FRAMES, W_DIRS, W_ANGLES, W_LEGS = 0, 21, 42, 105, 117, 125
WORK_LEN = 127


@njit(cache=True, inline="always")
def work_views(work):
    """Views (start, end, frames, dirs, angles, legs) into the flat work buffer."""
    return (
        work[W_START:W_END].reshape((7, 3)),
        work[W_END:W_FRAMES].reshape((7, 3)),
        work[W_FRAMES:W_DIRS].reshape((7, 3, 3)),
        work[W_DIRS:W_ANGLES].reshape((2, 2, 3)),
        work[W_ANGLES:W_LEGS].reshape((2, 4)),
        work[W_LEGS:WORK_LEN],
    )


@njit(cache=True)
def evaluate(t, table, t0s, params, work):
    """Fill the work buffer (``W_*`` layout) with the pose at time t [s] (held after the script's end)."""
    start, end, frames, dirs, angles, legs = work_views(work)
    geom = params[:GEOMETRY_LEN]
    sway = params[P_SWAY:P_LEAD]
    lead = params[P_LEAD]
    i = np.searchsorted(t0s, t, side="right") - 1
    if i < 0:
        i = 0
    r = table[i]
    tau = min(max(t - r[C_T0], 0.0), r[C_T1] - r[C_T0])
    dur = r[C_T1] - r[C_T0]
    b = tau / dur if dur > 0.0 else 1.0
    x = r[C_X0] + (r[C_X1] - r[C_X0]) * b
    y = r[C_Y0] + (r[C_Y1] - r[C_Y0]) * b
    bt = min(tau / r[C_TURN], 1.0) if r[C_TURN] > 0.0 else 1.0
    yaw = r[C_YAW0] + r[C_DYAW] * bt
    if r[C_STEP] > 0.0:
        th = lead * r[C_LEG_AMP] * math.sin(math.pi * (r[C_S0] + r[C_SPEED] * tau) / r[C_STEP])
    else:
        th = 0.0
    legs[0] = th
    legs[1] = -th
    bm = min(tau / r[C_MOVE], 1.0) if r[C_MOVE] > 0.0 else 1.0
    sm = bm * bm * bm * (10.0 - 15.0 * bm + 6.0 * bm * bm)  # minimum-jerk blend
    for k in range(2):
        for j in range(4):
            a0 = r[C_A0 + 4 * k + j]
            angles[k, j] = a0 + (r[C_A1 + 4 * k + j] - a0) * sm
    pose_from_angles(geom, x, y, yaw, angles, legs, start, end, frames, dirs)
    # postural sway of the upper body (torso and arms, rows 0..4); the feet stay put
    sx = 0.0
    sy = 0.0
    for k in range(3):
        sx += sway[3 * k] * math.sin(sway[3 * k + 1] * t + sway[3 * k + 2])
        sy += sway[9 + 3 * k] * math.sin(sway[9 + 3 * k + 1] * t + sway[9 + 3 * k + 2])
    for c in range(5):
        start[c, 0] += sx
        end[c, 0] += sx
        start[c, 1] += sy
        end[c, 1] += sy


@njit(cache=True)
def capsule_rows(t, table, t0s, params, work, radius, out):
    """Evaluate the pose at t and write the capsule table out (7, 7): start (3), end (3), radius."""
    evaluate(t, table, t0s, params, work)
    start, end = work_views(work)[:2]
    for c in range(start.shape[0]):
        for j in range(3):
            out[c, j] = start[c, j]
            out[c, 3 + j] = end[c, j]
        out[c, 6] = radius[c]


@njit(cache=True)
def apply_mocap(t, table, t0s, params, ids, work, mocap_pos, mocap_quat):
    """Evaluate the pose and write body origins (axis midpoints) and orientations into mocap arrays."""
    evaluate(t, table, t0s, params, work)
    start, end = work_views(work)[:2]
    frames = work[W_FRAMES:W_DIRS].reshape((7, 9))  # row-major 3x3 per capsule
    for c in range(start.shape[0]):
        m = ids[c]
        for j in range(3):
            mocap_pos[m, j] = 0.5 * (start[c, j] + end[c, j])
        w, x, y, z = _mat2quat(frames, c)
        _store(mocap_quat, m, w, x, y, z)  # unit, w >= 0, no allocation (a 1 kHz path)
