"""Inverse dynamics (recursive Newton-Euler) and gravity torques."""

from __future__ import annotations

import numpy as np

from .._checks import check_out, raise_for_status, vec
from .._fastcall import CONST_VEC, OUT1, PACKED, VEC, FastKernel
from ..robots.model import RobotModel
from . import _rnea_kernels as K

_RNEA = FastKernel(K.inverse_dynamics_kernel, PACKED, VEC, VEC, VEC, CONST_VEC, OUT1, slot=(globals(), "_RNEA"))
_GRAVITY = FastKernel(K.gravity_kernel, PACKED, VEC, CONST_VEC, OUT1, slot=(globals(), "_GRAVITY"))


def inverse_dynamics(model: RobotModel, q, qd, qdd, out: np.ndarray | None = None) -> np.ndarray:
    """Joint torques ``tau = M(q) qdd + C(q, qd) qd + g(q)`` by RNEA, in O(n) (eq. 5.1).

    Parameters
    ----------
    q, qd, qdd : array_like, shape (n,)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].
    out : ndarray, shape (n,), optional

    Returns
    -------
    ndarray, shape (n,)
        Torques [N m], with gravity ``model.gravity`` (base frame) and no friction.
    """
    n = model.n
    q = vec(q)
    qd = vec(qd, "qd")
    qdd = vec(qdd, "qdd")
    out = np.empty(n) if out is None else check_out(out, (n,))
    status = _RNEA(model.packed, q, qd, qdd, model.gravity, out)
    if status:
        raise_for_status(status, model.n, ("q", "qd", "qdd"), (q, qd, qdd))
    return out


def gravity_torques(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """Gravity torques g(q) (n,) [N m]: the torques that hold the robot still at q."""
    q = vec(q)
    out = np.empty(model.n) if out is None else check_out(out, (model.n,))
    status = _GRAVITY(model.packed, q, model.gravity, out)
    if status:
        raise_for_status(status, model.n, ("q",), (q,))
    return out
