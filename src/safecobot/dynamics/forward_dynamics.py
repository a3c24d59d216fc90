"""Forward dynamics: joint accelerations from torques."""

from __future__ import annotations

import numpy as np

from .._checks import F64, check_out, vec
from .._kernel_call import CONST_VEC, OUT1, PACKED, SINGULAR, VEC, Kernel, joint_shapes, raise_for_status
from ..robots.model import RobotModel
from . import _rnea_kernels as K

_FORWARD = Kernel(K.forward_dynamics_kernel, PACKED, VEC, VEC, VEC, CONST_VEC, OUT1)

_ND = np.ndarray


def forward_dynamics(model: RobotModel, q, qd, tau, out: np.ndarray | None = None) -> np.ndarray:
    """``qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))`` (n,) [rad/s^2] (eq. 5.1 solved for qdd).

    M comes from GDAHJ, the bias torques from RNEA with qdd = 0, and the solve from an in-kernel
    Cholesky factorisation; no friction.

    Parameters
    ----------
    q, qd : array_like, shape (n,)
        Joint positions [rad] and velocities [rad/s].
    tau : array_like, shape (n,)
        Applied joint torques [N m].
    out : ndarray, shape (n,), optional
        Output buffer (writeable, C-contiguous float64).

    Raises
    ------
    SingularityError
        M(q) is not numerically positive definite (not for a valid model).
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    if type(qd) is not _ND or qd.dtype is not F64 or qd.ndim != 1:
        qd = vec(qd, "qd")
    if type(tau) is not _ND or tau.dtype is not F64 or tau.ndim != 1:
        tau = vec(tau, "tau")
    n = model.n
    if out is None:
        out = np.empty(n)
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 1 or not out.flags.carray:
        out = check_out(out, (n,))
    status = _FORWARD.entry(model.packed, q, qd, tau, model.gravity, out)
    if status:
        raise_for_status(
            status,
            {"q": q, "qd": qd, "tau": tau, "out": out},
            shapes={**joint_shapes(n, "q", "qd", "tau"), "out": (n,)},
            detail="the mass matrix is not numerically positive definite at this configuration"
            if status == SINGULAR
            else "",
        )
    return out
