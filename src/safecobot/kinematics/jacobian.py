"""Geometric Jacobians at the TCP and at any point of any link (thesis eqs. 2.3-2.4)."""

from __future__ import annotations

import numpy as np

from .._checks import check_out, raise_for_status, vec
from .._fastcall import INT, OUT2, PACKED, VEC, FastKernel
from ..errors import ModelError
from ..robots.model import RobotModel
from . import _kernels as K

_JACOBIAN = FastKernel(K.jacobian_kernel, PACKED, VEC, INT, VEC, OUT2, slot=(globals(), "_JACOBIAN"))
_POSE_JACOBIAN = FastKernel(
    K.tcp_pose_jacobian_kernel, PACKED, VEC, PACKED, OUT2, OUT2, slot=(globals(), "_POSE_JACOBIAN")
)

_ORIGIN = np.zeros(3)


def check_link(model: RobotModel, link) -> int:
    """Validate a public link number (1..n) and return it as int."""
    if isinstance(link, bool) or not isinstance(link, (int, np.integer)) or not 1 <= link <= model.n:
        raise ModelError(f"link must be an integer in 1..{model.n}, got {link!r}")
    return int(link)


def jacobian(model: RobotModel, q, link: int | None = None, point=None, out: np.ndarray | None = None) -> np.ndarray:
    """Geometric Jacobian ``[v; w]`` (6, n) in the base frame.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad].
    link : int, optional
        Link number 1..n the point moves with. Default: the TCP (``point`` is then in frame n).
    point : array_like, shape (3,), optional
        Point in frame ``link`` [m]; default its origin (or the TCP when ``link`` is None too).
    out : ndarray, shape (6, n), optional

    Returns
    -------
    ndarray, shape (6, n)
        Rows 0-2: linear velocity of the point [m/s per rad/s]; rows 3-5: angular velocity.
        Columns of joints beyond ``link`` are zero (the partial Jacobian, KST gen_partialJacobean).
    """
    q = vec(q)
    out = np.empty((6, model.n)) if out is None else check_out(out, (6, model.n))
    if link is None:
        k = model.n
        pt = model.tcp_point if point is None else vec(point, "point")
    else:
        k = check_link(model, link)
        pt = _ORIGIN if point is None else vec(point, "point")
    status = _JACOBIAN(model.packed, q, k, pt, out)
    if status:
        raise_for_status(status, model.n, ("q", "point"), (q, pt))
    return out


def tcp_pose_and_jacobian(model: RobotModel, q) -> tuple[np.ndarray, np.ndarray]:
    """TCP pose (4, 4) and TCP Jacobian (6, n) from one forward-kinematics pass."""
    q = vec(q)
    T, J = np.empty((4, 4)), np.empty((6, model.n))
    status = _POSE_JACOBIAN(model.packed, q, model.tcp_offset, T, J)
    if status:
        raise_for_status(status, model.n, ("q",), (q,))
    return T, J
