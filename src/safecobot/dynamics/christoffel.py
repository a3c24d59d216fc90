"""Christoffel symbols of the first kind (thesis sec. 5.2), Coriolis matrix and dM/dt."""

from __future__ import annotations

import numpy as np

from .._checks import F64, check_out, vec
from .._kernel_call import OUT2, OUT3, PACKED, VEC, Kernel, joint_shapes, raise_for_status
from ..robots.model import RobotModel
from . import _christoffel_kernels as K

_CHRISTOFFEL = Kernel(K.christoffel_kernel, PACKED, VEC, OUT3)
_CORIOLIS = Kernel(K.coriolis_kernel, PACKED, VEC, VEC, OUT2)
_MDOT = Kernel(K.mass_matrix_derivative_kernel, PACKED, VEC, VEC, OUT2)

_ND = np.ndarray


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
        Output buffer (writeable, C-contiguous float64); saves the allocation on hot paths.

    Returns
    -------
    ndarray, shape (n, n, n)
        Symmetric in its last two indices [kg m^2].
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    if out is None:
        n = model.n
        out = np.empty((n, n, n))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 3 or not out.flags.carray:
        out = check_out(out, (model.n,) * 3)
    status = _CHRISTOFFEL.entry(model.packed, q, out)
    if status:
        n = model.n
        raise_for_status(status, {"q": q, "out": out}, shapes={**joint_shapes(n, "q"), "out": (n, n, n)})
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
    out : ndarray, shape (n, n), optional
        Output buffer (writeable, C-contiguous float64).

    Returns
    -------
    ndarray, shape (n, n) [kg m^2/s]
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    if type(qd) is not _ND or qd.dtype is not F64 or qd.ndim != 1:
        qd = vec(qd, "qd")
    n = model.n
    if out is None:
        out = np.empty((n, n))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 2 or not out.flags.carray:
        out = check_out(out, (n, n))
    status = _CORIOLIS.entry(model.packed, q, qd, out)
    if status:
        raise_for_status(status, {"q": q, "qd": qd, "out": out}, shapes={**joint_shapes(n, "q", "qd"), "out": (n, n)})
    return out


def mass_matrix_derivative(model: RobotModel, q, qd, out: np.ndarray | None = None) -> np.ndarray:
    """Time derivative of the mass matrix, ``dM/dt = C + C^T`` (n, n) [kg m^2/s], in O(n^2).

    Parameters
    ----------
    q, qd : array_like, shape (n,)
        Joint positions [rad] and velocities [rad/s].
    out : ndarray, shape (n, n), optional
        Output buffer (writeable, C-contiguous float64).
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    if type(qd) is not _ND or qd.dtype is not F64 or qd.ndim != 1:
        qd = vec(qd, "qd")
    n = model.n
    if out is None:
        out = np.empty((n, n))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 2 or not out.flags.carray:
        out = check_out(out, (n, n))
    status = _MDOT.entry(model.packed, q, qd, out)
    if status:
        raise_for_status(status, {"q": q, "qd": qd, "out": out}, shapes={**joint_shapes(n, "q", "qd"), "out": (n, n)})
    return out
