"""Geometric Jacobians at the TCP and at any point of any link (thesis eqs. 2.3-2.4)."""

from __future__ import annotations

import numpy as np

from .._checks import F64, check_out, vec
from .._kernel_call import INT, OUT2, PACKED, VEC, Kernel, joint_shapes, raise_for_status
from ..errors import InputTypeError, InputValueError
from ..robots.model import RobotModel
from . import _kernels as K

_JACOBIAN = Kernel(K.jacobian_kernel, PACKED, VEC, INT, VEC, OUT2)
_POSE_JACOBIAN = Kernel(K.tcp_pose_jacobian_kernel, PACKED, VEC, PACKED, OUT2, OUT2)

_ORIGIN = np.zeros(3)
_ND = np.ndarray


def check_link(model: RobotModel, link) -> int:
    """Validate a public link number (1..n) and return it as int.

    Raises
    ------
    InputTypeError
        ``link`` is not an integer (booleans are not link numbers).
    InputValueError
        ``link`` is outside 1..n.
    """
    if isinstance(link, bool) or not isinstance(link, (int, np.integer)):
        raise InputTypeError(f"link must be an integer in 1..{model.n}, got {type(link).__name__} {link!r}")
    if not 1 <= link <= model.n:
        raise InputValueError(f"link must be an integer in 1..{model.n}, got {link!r}")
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
        Output buffer (writeable, C-contiguous float64).

    Returns
    -------
    ndarray, shape (6, n)
        Rows 0-2: linear velocity of the point [m/s per rad/s]; rows 3-5: angular velocity.
        Columns of joints beyond ``link`` are zero (the partial Jacobian, KST gen_partialJacobean).

    Raises
    ------
    InputTypeError, InputValueError
        ``link`` is not an integer, or not in 1..n.
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    n = model.n
    if out is None:
        out = np.empty((6, n))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 2 or not out.flags.carray:
        out = check_out(out, (6, n))
    if link is None:
        k = n
        pt = model.tcp_point if point is None else vec(point, "point")
    else:
        k = check_link(model, link)
        pt = _ORIGIN if point is None else vec(point, "point")
    status = _JACOBIAN.entry(model.packed, q, k, pt, out)
    if status:
        raise_for_status(
            status, {"q": q, "point": pt, "out": out}, shapes={**joint_shapes(n, "q"), "point": (3,), "out": (6, n)}
        )
    return out


def tcp_pose_and_jacobian(model: RobotModel, q) -> tuple[np.ndarray, np.ndarray]:
    """TCP pose (4, 4) and TCP Jacobian (6, n) from one forward-kinematics pass.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad].

    Returns
    -------
    T : ndarray, shape (4, 4)
        Base -> TCP transform, as :func:`~safecobot.kinematics.tcp_pose`.
    J : ndarray, shape (6, n)
        TCP Jacobian ``[v; w]`` in the base frame, as :func:`jacobian`.
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    T, J = np.empty((4, 4)), np.empty((6, model.n))
    status = _POSE_JACOBIAN.entry(model.packed, q, model.tcp_offset, T, J)
    if status:
        raise_for_status(status, {"q": q}, shapes=joint_shapes(model.n, "q"))
    return T, J
