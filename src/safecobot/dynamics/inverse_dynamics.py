"""Inverse dynamics (recursive Newton-Euler) and gravity torques."""

from __future__ import annotations

import numpy as np

from .._checks import F64, check_out, vec
from .._kernel_call import CONST_VEC, OUT1, PACKED, VEC, Kernel, joint_shapes, raise_for_status
from ..robots.model import RobotModel
from . import _rnea_kernels as K

_RNEA = Kernel(K.inverse_dynamics_kernel, PACKED, VEC, VEC, VEC, CONST_VEC, OUT1)
_GRAVITY = Kernel(K.gravity_kernel, PACKED, VEC, CONST_VEC, OUT1)

_ND = np.ndarray


def inverse_dynamics(model: RobotModel, q, qd, qdd, out: np.ndarray | None = None) -> np.ndarray:
    """Joint torques ``tau = M(q) qdd + C(q, qd) qd + g(q)`` by RNEA, in O(n) (eq. 5.1).

    Parameters
    ----------
    q, qd, qdd : array_like, shape (n,)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].
    out : ndarray, shape (n,), optional
        Output buffer (writeable, C-contiguous float64).

    Returns
    -------
    ndarray, shape (n,)
        Torques [N m], with gravity ``model.gravity`` (base frame) and no friction.
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    if type(qd) is not _ND or qd.dtype is not F64 or qd.ndim != 1:
        qd = vec(qd, "qd")
    if type(qdd) is not _ND or qdd.dtype is not F64 or qdd.ndim != 1:
        qdd = vec(qdd, "qdd")
    n = model.n
    if out is None:
        out = np.empty(n)
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 1 or not out.flags.carray:
        out = check_out(out, (n,))
    status = _RNEA.entry(model.packed, q, qd, qdd, model.gravity, out)
    if status:
        raise_for_status(
            status,
            {"q": q, "qd": qd, "qdd": qdd, "out": out},
            shapes={**joint_shapes(n, "q", "qd", "qdd"), "out": (n,)},
        )
    return out


def gravity_torques(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """Gravity torques g(q) (n,) [N m]: the torques that hold the robot still at q.

    Parameters
    ----------
    q : array_like, shape (n,)
        Joint positions [rad].
    out : ndarray, shape (n,), optional
        Output buffer (writeable, C-contiguous float64).
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    n = model.n
    if out is None:
        out = np.empty(n)
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 1 or not out.flags.carray:
        out = check_out(out, (n,))
    status = _GRAVITY.entry(model.packed, q, model.gravity, out)
    if status:
        raise_for_status(status, {"q": q, "out": out}, shapes={**joint_shapes(n, "q"), "out": (n,)})
    return out
