"""Distances between every two segments or capsules of one set (thesis sec. 3.1.2, Figs. 3.5-3.7)."""

from __future__ import annotations

import numpy as np

from .._checks import F64, check_out
from .._kernel_call import MAT, OUT2, SHAPE, VEC, Kernel, raise_for_status
from ..errors import InputValueError
from . import _capsule_kernels as C
from . import _ericson_kernels as E
from . import _qr_kernels as Q
from ._inputs import points, radii
from ._segment_kernels import COORD_LIMIT

#: Kernels behind ``method``; each fills the strict upper triangle and zeros the rest.
METHODS = {
    "qr": Q.all_pairs_qr_kernel,
    "ericson": E.all_pairs_ericson_kernel,
    "ericson-modified": E.all_pairs_ericson_modified_kernel,
    "ericson-branchless": E.all_pairs_ericson_branchless_kernel,
}
_KERNELS = {name: Kernel(kernel, MAT, MAT, OUT2) for name, kernel in METHODS.items()}
_SIGNED = Kernel(C.signed_distances_kernel, OUT2, VEC)

_ND = np.ndarray


def all_pairs_squared(P, U, method: str = "qr", out: np.ndarray | None = None) -> np.ndarray:
    """Squared minimum distance between every two axis segments of a set.

    Segment i runs from ``P[i]`` to ``U[i]``. Entry (i, j), i < j, is the squared distance of
    segments i and j; the diagonal and the lower triangle are 0 (the layout of the thesis' code).

    Parameters
    ----------
    P, U : array_like, shape (k, 3)
        Start and end points of the k segments [m], in one frame.
    method : {"qr", "ericson", "ericson-modified", "ericson-branchless"}
        ``"qr"``: the QR method (Alg. 3.1) with the per-segment work hoisted out of the O(k^2)
        loop, evaluated branch-free; near-parallel and zero-length pairs go through an exhaustive
        five-candidate evaluation. ``"ericson"``: Ericson's clamped closest-point method as
        published (the thesis baseline). ``"ericson-modified"``: the same with S and |S|^2 hoisted
        per segment (Table 3.1). ``"ericson-branchless"``: our branch-free evaluation of Ericson's
        method, the like-for-like baseline of the QR kernel.
    out : ndarray, shape (k, k), optional
        Writeable C-contiguous float64 buffer to fill (every entry is written).

    Returns
    -------
    ndarray, shape (k, k)
        Squared distances [m^2], >= 0. The QR method forms them as differences of squares
        (eq. 3.9) and recomputes, by the exhaustive closest-point route, every pair whose result
        falls below 1e-6 of its squared size, so the relative error stays near 1e-9 even for
        nearly touching pairs.

    Raises
    ------
    InputShapeError
        P or U is not (k, 3), shapes differ, or ``out`` does not fit.
    InputValueError
        ``method`` is unknown.
    NonFiniteError
        A coordinate is NaN, infinite or beyond ±1e50 m.
    """
    kernel = _KERNELS.get(method)
    if kernel is None:
        raise InputValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    if type(P) is not _ND or P.dtype is not F64 or P.ndim != 2:
        P = points(P, "P")
    if type(U) is not _ND or U.dtype is not F64 or U.ndim != 2:
        U = points(U, "U")
    k = P.shape[0]
    if out is None:
        out = np.empty((k, k))
    elif type(out) is not _ND or out.dtype is not F64 or out.ndim != 2 or not out.flags.carray:
        out = check_out(out, (k, k))
    status = kernel.entry(P, U, out)
    if status:
        args = {"P": P, "U": U, "out": out} if status == SHAPE else {"P": P, "U": U}
        raise_for_status(status, args, shapes={"P": (None, 3), "U": (k, 3), "out": (k, k)}, coord_limit=COORD_LIMIT)
    return out


def all_pairs(P, U, R, method: str = "qr", out: np.ndarray | None = None) -> np.ndarray:
    """Signed distance between every two capsules of a set (the thesis' ``Mini_distance_capsules``).

    Parameters
    ----------
    P, U : array_like, shape (k, 3)
        Axis start and end points [m].
    R : array_like, shape (k,)
        Radii [m], >= 0.
    method : str
        As in :func:`all_pairs_squared`.
    out : ndarray, shape (k, k), optional
        Output buffer.

    Returns
    -------
    ndarray, shape (k, k)
        ``sqrt(D2[i, j]) - R[i] - R[j]`` for i < j [m] (eq. 3.3), negative where capsules overlap;
        0 on and below the diagonal.

    Raises
    ------
    InputShapeError, InputValueError, NonFiniteError
        As :func:`all_pairs_squared`; also for R of another length (shape), a negative radius
        (value) or a radius that is NaN, infinite or beyond ±1e50 m.
    """
    D = all_pairs_squared(P, U, method, out)
    if type(R) is not _ND or R.dtype is not F64 or R.ndim != 1:
        R = radii(R, D.shape[0], "R")
    status = _SIGNED.entry(D, R)
    if status:
        k = D.shape[0]
        raise_for_status(
            status, {"R": R}, shapes={"R": ((k,), "(one radius in m per capsule)")}, coord_limit=COORD_LIMIT
        )
    return D


__all__ = ["METHODS", "all_pairs", "all_pairs_squared"]
