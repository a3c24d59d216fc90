"""Joint-space inertia matrix: GDAHJ (thesis sec. 5.1) or CRBA (Featherstone)."""

from __future__ import annotations

import numpy as np

from .._checks import F64, check_out, vec
from .._kernel_call import OUT2, PACKED, VEC, Kernel, joint_shapes, raise_for_status
from ..errors import InputValueError
from ..robots.model import RobotModel
from . import _mass_kernels as K

_METHODS = {
    "gdahj": Kernel(K.mass_matrix_gdahj_kernel, PACKED, VEC, OUT2),
    "crba": Kernel(K.mass_matrix_crba_kernel, PACKED, VEC, OUT2),
}

_ND = np.ndarray


def mass_matrix(model: RobotModel, q, method: str = "gdahj", out: np.ndarray | None = None) -> np.ndarray:
    """Joint-space inertia matrix M(q) in ``tau = M qdd + C qd + g`` (eq. 5.1).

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
        Output buffer (writeable, C-contiguous float64); saves the allocation on hot paths.

    Returns
    -------
    ndarray, shape (n, n)
        Symmetric positive-definite M [kg m^2].

    Raises
    ------
    InputValueError
        ``method`` is not one of the names above.
    """
    if type(q) is not _ND or q.dtype is not F64 or q.ndim != 1:
        q = vec(q)
    kernel = _METHODS.get(method)
    if kernel is None:
        raise InputValueError(f"method must be one of {sorted(_METHODS)}, got {method!r}")
    n = model.n
    if out is None:
        out = np.empty((n, n))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 2 or not out.flags.carray:
        out = check_out(out, (n, n))
    status = kernel.entry(model.packed, q, out)
    if status:
        raise_for_status(status, {"q": q, "out": out}, shapes={**joint_shapes(n, "q"), "out": (n, n)})
    return out
