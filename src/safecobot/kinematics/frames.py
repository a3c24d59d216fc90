"""Forward kinematics: link frames, TCP pose and world-frame body capsules."""

from __future__ import annotations

import numpy as np

from .._checks import check_out, raise_for_status, vec
from .._fastcall import OUT2, OUT3, PACKED, VEC, FastKernel
from ..robots.model import RobotModel
from . import _kernels as K

_FRAMES = FastKernel(K.link_frames_kernel, PACKED, VEC, OUT3, slot=(globals(), "_FRAMES"))
_TCP = FastKernel(K.tcp_pose_kernel, PACKED, VEC, PACKED, OUT2, slot=(globals(), "_TCP"))
_CAPSULES = FastKernel(K.capsule_table_kernel, PACKED, VEC, PACKED, OUT2, slot=(globals(), "_CAPSULES"))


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
    t = capsule_table(model, q)
    return t[:, 0:3].copy(), t[:, 3:6].copy(), t[:, 6].copy()


def capsule_table(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """``model.capsules`` at q as a table (k, 7): base-frame start (3), end (3), radius [m].

    The layout of :func:`safecobot.geometry.pairwise_packed` and ``PairwiseQuery.a``; pass
    ``out=query.a`` to fill a query in place every control cycle (about a microsecond).
    """
    q = vec(q)
    k = model.capsule_pack.shape[0]
    out = np.empty((k, 7)) if out is None else check_out(out, (k, 7))
    status = _CAPSULES(model.packed, q, model.capsule_pack, out)
    if status:
        raise_for_status(status, model.n, ("q",), (q,))
    return out
