"""Joint-space inertia (mass) matrix: GDAHJ (thesis sec. 5.1) or CRBA (Featherstone)."""

from __future__ import annotations

import numpy as np

from .._checks import check_out, raise_for_status, vec
from .._fastcall import OUT2, PACKED, VEC, FastKernel
from ..errors import InputShapeError
from ..robots.model import RobotModel
from . import _mass_kernels as K

_METHODS: dict = {}
_METHODS["gdahj"] = FastKernel(K.mass_matrix_gdahj_kernel, PACKED, VEC, OUT2, slot=(_METHODS, "gdahj"))
_METHODS["crba"] = FastKernel(K.mass_matrix_crba_kernel, PACKED, VEC, OUT2, slot=(_METHODS, "crba"))


def mass_matrix(model: RobotModel, q, method: str = "gdahj", out: np.ndarray | None = None) -> np.ndarray:
    """Joint-space inertia matrix M(q) in ``tau = M qdd + C qd + g``.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad].
    method : {"gdahj", "crba"}
        ``"gdahj"``: the Geometric Dynamics Algorithm for High number of robot Joints, whose O(n^2)
        part is the minimal 3n^2 mul + 2.5n^2 add (Algorithm 5.1); ``"crba"``: the composite-rigid-body
        algorithm in link-local frames, the classic baseline.
    out : ndarray, shape (n, n), optional
        Output buffer (saves the allocation on hot paths).

    Returns
    -------
    ndarray, shape (n, n)
        Symmetric positive-definite M [kg m^2].
    """
    n = model.n
    q = vec(q)
    kernel = _METHODS.get(method)
    if kernel is None:
        raise InputShapeError(f"method must be one of {sorted(_METHODS)}, got {method!r}")
    out = np.empty((n, n)) if out is None else check_out(out, (n, n))
    status = kernel(model.packed, q, out)
    if status:
        raise_for_status(status, n, ("q",), (q,))
    return out
