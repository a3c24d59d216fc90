"""Forward kinematics: link frames, TCP pose and world-frame body capsules."""

from __future__ import annotations

import numpy as np

from .._checks import check_out, raise_for_status, vec
from ..robots.model import RobotModel
from .._fastcall import FastKernel, OUT2, OUT3, PACKED, VEC
from . import _kernels as K

_FRAMES = FastKernel(K.link_frames_kernel, PACKED, VEC, OUT3, slot=(globals(), "_FRAMES"))
_TCP = FastKernel(K.tcp_pose_kernel, PACKED, VEC, PACKED, OUT2, slot=(globals(), "_TCP"))


def link_frames(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """Base -> frame i transforms for i = 1..n (modified DH, eq. 2.2).

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad]; any finite value (limits are not enforced here).
    out : ndarray, shape (n, 4, 4), optional
        Output buffer.

    Returns
    -------
    ndarray, shape (n, 4, 4)
        ``out[i-1]`` is the pose of frame i in the base frame [m].
    """
    q = vec(q)
    out = np.empty((model.n, 4, 4)) if out is None else check_out(out, (model.n, 4, 4))
    status = _FRAMES(model.packed, q, out)
    if status:
        raise_for_status(status, model.n, ("q",), (q,))
    return out


def tcp_pose(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """Base -> TCP transform (4, 4): ``T_n @ model.flange @ model.tool``."""
    q = vec(q)
    out = np.empty((4, 4)) if out is None else check_out(out, (4, 4))
    status = _TCP(model.packed, q, model.tcp_offset, out)
    if status:
        raise_for_status(status, model.n, ("q",), (q,))
    return out


def capsule_endpoints(model: RobotModel, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-frame axis end points and radii of ``model.capsules`` at configuration q.

    Returns
    -------
    start, end : ndarray, shape (k, 3)
        Capsule axis end points in the base frame [m].
    radius : ndarray, shape (k,)
        Radii [m].
    """
    T = link_frames(model, q)
    k = len(model.capsules)
    start, end, radius = np.empty((k, 3)), np.empty((k, 3)), np.empty(k)
    for i, c in enumerate(model.capsules):
        if c.link == 0:
            R, p = np.eye(3), np.zeros(3)
        else:
            R, p = T[c.link - 1, :3, :3], T[c.link - 1, :3, 3]
        start[i] = R @ c.start + p
        end[i] = R @ c.end + p
        radius[i] = c.radius
    return start, end, radius


def capsule_table(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """``model.capsules`` at q as a table (k, 7): base-frame start (3), end (3), radius [m].

    The layout of :func:`safecobot.geometry.pairwise_packed` and ``PairwiseQuery.a``; pass
    ``out=query.a`` to fill a query in place every control cycle.
    """
    start, end, radius = capsule_endpoints(model, q)
    k = radius.shape[0]
    out = np.empty((k, 7)) if out is None else out
    if not (isinstance(out, np.ndarray) and out.shape == (k, 7) and out.dtype == np.float64):
        from ..errors import InputShapeError

        raise InputShapeError(f"out must be a float64 array of shape ({k}, 7), got {getattr(out, 'shape', out)}")
    out[:, 0:3] = start
    out[:, 3:6] = end
    out[:, 6] = radius
    return out
