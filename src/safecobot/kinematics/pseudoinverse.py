"""Pseudo-inverse and damped least squares (thesis eqs. 2.6-2.8)."""

from __future__ import annotations

import numpy as np

from .._checks import finite_array
from ..errors import InputShapeError


def pinv(J, rcond: float = 1e-10) -> np.ndarray:
    """Moore-Penrose pseudo-inverse (eq. 2.7) through the SVD, robust where J J^T is singular.

    Singular values below ``rcond * s_max`` are treated as zero, so near a singularity the
    result stays bounded (it is the minimum-norm least-squares inverse of the rank-reduced J).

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
        raise InputShapeError(f"rcond must be >= 0, got {rcond}")
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return np.zeros((J.shape[1], J.shape[0]))
    inv = np.where(s > rcond * s[0], 1.0 / np.where(s > 0.0, s, 1.0), 0.0)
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
        raise InputShapeError(f"damping must be finite and > 0, got {damping}")
    A = J @ J.T
    A[np.diag_indices_from(A)] += damping * damping
    return np.linalg.solve(A, J).T


def singular_values(J) -> np.ndarray:
    """Singular values of J (descending), e.g. to judge the distance to a singularity."""
    return np.linalg.svd(finite_array(J, (None, None), "J"), compute_uv=False)


def manipulability(J) -> float:
    """Yoshikawa manipulability ``sqrt(det(J J^T))`` = product of the singular values."""
    return float(np.prod(singular_values(J)))
