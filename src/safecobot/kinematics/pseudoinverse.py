"""Pseudo-inverse and damped least squares (thesis eqs. 2.6-2.8)."""

from __future__ import annotations

import numpy as np

from .._checks import finite_array
from ..errors import InputValueError

_ABS_CUTOFF = 1e-150  # below this a singular value is zero for any physical Jacobian


def pinv(J, rcond: float = 1e-10) -> np.ndarray:
    """Moore-Penrose pseudo-inverse (eq. 2.7) through the SVD, robust where J J^T is singular.

    Singular values below ``max(rcond * s_max, 1e-150)`` are treated as zero, so near a
    singularity the result stays bounded (the minimum-norm least-squares inverse of the
    rank-reduced J) and never overflows to infinity.

    Parameters
    ----------
    J : array_like, shape (m, n)
    rcond : float
        Relative cut-off, >= 0.

    Returns
    -------
    ndarray, shape (n, m)
    """
    J = finite_array(J, (None, None), "J")
    if not rcond >= 0.0:
        raise InputValueError(f"rcond must be >= 0, got {rcond}")
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    keep = s > max(rcond * (s[0] if s.size else 0.0), _ABS_CUTOFF)
    inv = np.zeros_like(s)
    inv[keep] = 1.0 / s[keep]
    return (Vt.T * inv) @ U.T


def dls(J, damping: float) -> np.ndarray:
    """Damped least-squares inverse ``J^T (J J^T + lambda^2 I)^-1`` (eq. 2.8).

    Parameters
    ----------
    J : array_like, shape (m, n)
    damping : float
        lambda > 0, in the units of J's singular values (m per rad for a positional Jacobian).

    Returns
    -------
    ndarray, shape (n, m)
    """
    J = finite_array(J, (None, None), "J")
    if not (np.isfinite(damping) and damping > 0.0):
        raise InputValueError(f"damping must be finite and > 0, got {damping}")
    A = J @ J.T
    A[np.diag_indices_from(A)] += damping * damping
    return np.linalg.solve(A, J).T


def singular_values(J) -> np.ndarray:
    """Singular values of J (descending), e.g. to judge the distance to a singularity."""
    return np.linalg.svd(finite_array(J, (None, None), "J"), compute_uv=False)


def manipulability(J) -> float:
    """Yoshikawa manipulability ``sqrt(det(J J^T))`` = product of the singular values."""
    return float(np.prod(singular_values(J)))
