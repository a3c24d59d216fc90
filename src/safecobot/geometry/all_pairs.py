"""Distances between every two segments or capsules of one set (thesis sec. 3.1.2, Figs. 3.5-3.7)."""

from __future__ import annotations

import numpy as np

from .._checks import check_out
from ..errors import InputShapeError
from . import _ericson_kernels as E
from . import _qr_kernels as Q
from ._calls import points, radii, raise_for_status
from ._segment_kernels import COORD_LIMIT, NEGATIVE_RADIUS, NONFINITE

#: Kernels behind ``method``; each fills the strict upper triangle and zeros the rest.
METHODS = {
    "qr": Q.all_pairs_qr_kernel,
    "ericson": E.all_pairs_ericson_kernel,
    "ericson-modified": E.all_pairs_ericson_modified_kernel,
    "ericson-branchless": E.all_pairs_ericson_branchless_kernel,
}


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
        C-contiguous float64 buffer to fill (every entry is written).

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
        P or U is not (k, 3), shapes differ, ``out`` does not fit, or ``method`` is unknown.
    NonFiniteError
        A coordinate is NaN, infinite or beyond ±1e50 m.
    """
    kernel = METHODS.get(method)
    if kernel is None:
        raise InputShapeError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    P = points(P, "P")
    U = points(U, "U")
    if U.shape != P.shape:
        raise InputShapeError(f"P and U must have the same shape, got {P.shape} and {U.shape}")
    k = P.shape[0]
    out = np.empty((k, k)) if out is None else check_out(out, (k, k))
    status = kernel(P, U, out)
    if status:
        raise_for_status(status, {"P": P, "U": U})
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
        ``sqrt(D2[i, j]) - R[i] - R[j]`` for i < j [m], negative where capsules overlap;
        0 on and below the diagonal.
    """
    D = all_pairs_squared(P, U, method, out)
    R = radii(R, D.shape[0], "R")
    if not (np.abs(R) <= COORD_LIMIT).all():
        raise_for_status(NONFINITE, {"R": R})
    if np.any(R < 0.0):
        raise_for_status(NEGATIVE_RADIUS, {"R": R})
    np.sqrt(D, out=D)
    D -= R[:, None]
    D -= R[None, :]
    D[np.tril_indices(D.shape[0])] = 0.0
    return D
