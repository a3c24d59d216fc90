"""Path-projected rigid-body dynamics (thesis eqs. 5.37, 5.50-5.52).

Along a geometric path q(s) the joint velocities and accelerations are ``qd = q' sd`` and
``qdd = q' sdd + q'' sd^2`` (q' = dq/ds, eq. 5.51; q'' = d^2q/ds^2, eq. 5.52), so
``tau = M qdd + C(q, qd) qd + g`` becomes

    tau = m(s) sdd + c(s) sd^2 + d(s)                                   (5.37)

with ``m = M q'``, ``c_k = sum_j M_kj q''_j + sum_ij c_ij^k q'_i q'_j`` (5.50) and ``d = g(q)``.
M comes from GDAHJ and the Christoffel symbols c_ij^k from the recursive algorithm of sec. 5.2,
evaluated numerically at every grid point: a new payload (``RobotModel.with_payload``) only
needs a new model, no symbolic regeneration.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._checks import as_float_array, check_out
from .._kernel_call import CONST_VEC, OUT2, PACKED, Kernel, raise_for_status
from ..errors import InputShapeError, InputTypeError
from ..robots.model import RobotModel
from . import _kernels as K

# P, gravity, q, q', q'' (N, n; C-contiguous: the wrapper makes them so), m, c, d (N, n)
_PATH_DYNAMICS = Kernel(K.path_dynamics_kernel, PACKED, CONST_VEC, OUT2, OUT2, OUT2, OUT2, OUT2, OUT2)


class PathDynamics(NamedTuple):
    """Coefficients of eq. 5.37 at N path samples, each (N, n) [N m, N m per unit s^2...]."""

    m: np.ndarray
    c: np.ndarray
    d: np.ndarray


def path_dynamics(model: RobotModel, q, qs, qss, out: PathDynamics | None = None) -> PathDynamics:
    """m(s), c(s), d(s) of ``tau = m sdd + c sd^2 + d`` at sampled path points (eqs. 5.37, 5.50).

    Parameters
    ----------
    model : RobotModel
        The robot, payload included (``model.with_payload(mass, com, inertia)`` merges an object
        into link n).
    q, qs, qss : array_like, shape (N, n)
        Path samples q(s_i) [rad], q'(s_i) = dq/ds [rad per unit s] and q''(s_i) = d^2q/ds^2.
    out : PathDynamics, optional
        Three writeable C-contiguous (N, n) arrays to fill.

    Returns
    -------
    PathDynamics
        ``m = M q'`` [kg m^2 rad per unit s], ``c = M q'' + sum_ij c_ij^k q'_i q'_j`` (same units per
        unit s), ``d = g(q)`` [N m]. With sd in unit s per second, m sdd + c sd^2 + d is in N m.
    """
    if not isinstance(model, RobotModel):
        raise InputTypeError(f"model must be a RobotModel, got {type(model).__name__}")
    n = model.n
    arrays = []
    for name, x in (("q", q), ("qs", qs), ("qss", qss)):
        arr = np.ascontiguousarray(as_float_array(x, name))
        if arr.ndim != 2 or arr.shape[1] != n:
            raise InputShapeError(f"{name} must have shape (N, {n}) for this {n}-joint model, got {arr.shape}")
        arrays.append(arr)
    q, qs, qss = arrays
    N = q.shape[0]
    if qs.shape[0] != N or qss.shape[0] != N:
        raise InputShapeError(
            f"q, qs, qss must have the same number of samples, got {N}, {qs.shape[0]}, {qss.shape[0]}"
        )
    if out is None:
        out = PathDynamics(np.empty((N, n)), np.empty((N, n)), np.empty((N, n)))
    else:
        out = PathDynamics(*(check_out(a, (N, n), f"out.{f}") for a, f in zip(out, PathDynamics._fields)))
    status = _PATH_DYNAMICS.entry(model.packed, model.gravity, q, qs, qss, out.m, out.c, out.d)
    if status:
        raise_for_status(status, {"q": q, "qs": qs, "qss": qss})
    return out
