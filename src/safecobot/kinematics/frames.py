"""Forward kinematics: link frames, TCP pose and world-frame body capsules."""

from __future__ import annotations

import numpy as np

from .._checks import F64, check_out, vec
from .._kernel_call import OUT2, OUT3, PACKED, VEC, Kernel, joint_shapes, raise_for_status
from ..robots.model import RobotModel
from . import _kernels as K

_FRAMES = Kernel(K.link_frames_kernel, PACKED, VEC, OUT3)
_TCP = Kernel(K.tcp_pose_kernel, PACKED, VEC, PACKED, OUT2)
_CAPSULES = Kernel(K.capsule_table_kernel, PACKED, VEC, PACKED, OUT2)

_ND = np.ndarray


def link_frames(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """Base -> frame i transforms for i = 1..n (modified DH, eq. 2.2).

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad]; any finite value (limits are not enforced here).
    out : ndarray, shape (n, 4, 4), optional
        Output buffer (writeable, C-contiguous float64).

    Returns
    -------
    ndarray, shape (n, 4, 4)
        ``out[i-1]`` is the pose of frame i in the base frame [m].
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    n = model.n
    if out is None:
        out = np.empty((n, 4, 4))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 3 or not out.flags.carray:
        out = check_out(out, (n, 4, 4))
    status = _FRAMES.entry(model.packed, q, out)
    if status:
        raise_for_status(status, {"q": q, "out": out}, shapes={**joint_shapes(n, "q"), "out": (n, 4, 4)})
    return out


def tcp_pose(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """Base -> TCP transform (4, 4): ``T_n @ model.flange @ model.tool``.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad].
    out : ndarray, shape (4, 4), optional
        Output buffer (writeable, C-contiguous float64).
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    if out is None:
        out = np.empty((4, 4))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 2 or not out.flags.carray:
        out = check_out(out, (4, 4))
    status = _TCP.entry(model.packed, q, model.tcp_offset, out)
    if status:
        raise_for_status(status, {"q": q, "out": out}, shapes={**joint_shapes(model.n, "q"), "out": (4, 4)})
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
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    caps = model.capsule_pack
    if out is None:
        out = np.empty((caps.shape[0], 7))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 2 or not out.flags.carray:
        out = check_out(out, (caps.shape[0], 7))
    status = _CAPSULES.entry(model.packed, q, caps, out)
    if status:
        raise_for_status(status, {"q": q, "out": out}, shapes={**joint_shapes(model.n, "q"), "out": (caps.shape[0], 7)})
    return out
