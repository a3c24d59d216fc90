"""Forward dynamics: joint accelerations from torques."""

from __future__ import annotations

import numpy as np

from .._checks import check_out, raise_for_status, vec
from .._fastcall import CONST_VEC, OUT1, PACKED, VEC, FastKernel
from ..robots.model import RobotModel
from . import _rnea_kernels as K

_FORWARD = FastKernel(K.forward_dynamics_kernel, PACKED, VEC, VEC, VEC, CONST_VEC, OUT1, slot=(globals(), "_FORWARD"))


def forward_dynamics(model: RobotModel, q, qd, tau, out: np.ndarray | None = None) -> np.ndarray:
    """``qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))`` (n,) [rad/s^2].

    M comes from GDAHJ, the bias torques from RNEA with qdd = 0, and the solve from an in-kernel
    Cholesky factorisation; no friction.

    Parameters
    ----------
    q, qd : array_like, shape (n,)
        Joint positions [rad] and velocities [rad/s].
    tau : array_like, shape (n,)
        Applied joint torques [N m].
    """
    n = model.n
    q = vec(q)
    qd = vec(qd, "qd")
    tau = vec(tau, "tau")
    out = np.empty(n) if out is None else check_out(out, (n,))
    status = _FORWARD(model.packed, q, qd, tau, model.gravity, out)
    if status:
        raise_for_status(status, n, ("q", "qd", "tau"), (q, qd, tau))
    return out
