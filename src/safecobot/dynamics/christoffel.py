"""Christoffel symbols of the first kind (thesis sec. 5.2), Coriolis matrix and dM/dt."""

from __future__ import annotations

import numpy as np

from .._checks import check_out, raise_for_status, vec
from .._fastcall import OUT2, OUT3, PACKED, VEC, FastKernel
from ..robots.model import RobotModel
from . import _christoffel_kernels as K

_CHRISTOFFEL = FastKernel(K.christoffel_kernel, PACKED, VEC, OUT3, slot=(globals(), "_CHRISTOFFEL"))
_CORIOLIS = FastKernel(K.coriolis_kernel, PACKED, VEC, VEC, OUT2, slot=(globals(), "_CORIOLIS"))
_MDOT = FastKernel(K.mass_matrix_derivative_kernel, PACKED, VEC, VEC, OUT2, slot=(globals(), "_MDOT"))


def christoffel(model: RobotModel, q, out: np.ndarray | None = None) -> np.ndarray:
    """Christoffel symbols of the first kind by the recursive (non-symbolic) algorithm.

    ``G[k, i, j] = c_ij^k = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)`` (eq. 5.36), so the
    Coriolis and centrifugal torque is ``tau_k = sum_ij G[k, i, j] qd_i qd_j`` (eq. 5.35).

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad].
    out : ndarray, shape (n, n, n), optional

    Returns
    -------
    ndarray, shape (n, n, n)
        Symmetric in its last two indices [kg m^2].
    """
    q = vec(q)
    n = model.n
    out = np.empty((n, n, n)) if out is None else check_out(out, (n, n, n))
    status = _CHRISTOFFEL(model.packed, q, out)
    if status:
        raise_for_status(status, model.n, ("q",), (q,))
    return out


def coriolis_matrix(model: RobotModel, q, qd, out: np.ndarray | None = None) -> np.ndarray:
    """Christoffel-consistent Coriolis matrix ``C[k, j] = sum_i G[k, i, j] qd_i``, in O(n^2).

    ``C qd`` is the Coriolis and centrifugal torque and ``dM/dt - 2C`` is skew-symmetric (the
    passivity property controllers and momentum observers rely on). The GDA/KST Coriolis matrix
    gives the same ``C qd`` but lacks the skew property.

    Parameters
    ----------
    q, qd : array_like, shape (n,)
        Joint positions [rad] and velocities [rad/s].

    Returns
    -------
    ndarray, shape (n, n) [kg m^2/s]
    """
    n = model.n
    q = vec(q)
    qd = vec(qd, "qd")
    out = np.empty((n, n)) if out is None else check_out(out, (n, n))
    status = _CORIOLIS(model.packed, q, qd, out)
    if status:
        raise_for_status(status, model.n, ("q", "qd"), (q, qd))
    return out


def mass_matrix_derivative(model: RobotModel, q, qd, out: np.ndarray | None = None) -> np.ndarray:
    """Time derivative of the mass matrix, ``dM/dt = C + C^T`` (n, n) [kg m^2/s], in O(n^2)."""
    n = model.n
    q = vec(q)
    qd = vec(qd, "qd")
    out = np.empty((n, n)) if out is None else check_out(out, (n, n))
    status = _MDOT(model.packed, q, qd, out)
    if status:
        raise_for_status(status, model.n, ("q", "qd"), (q, qd))
    return out
