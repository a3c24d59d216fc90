"""Null-space projection for redundant manipulators (thesis eqs. 2.9-2.11)."""

from __future__ import annotations

import numpy as np

from .pseudoinverse import pinv


def null_space_projector(J, rcond: float = 1e-10) -> np.ndarray:
    """``N = I - J^+ J`` (eq. 2.10), with the SVD pseudo-inverse so it stays valid at singularities.

    N is symmetric, idempotent and ``J @ N = 0``: joint velocities ``N @ qd_c`` move the robot
    without moving the task (eq. 2.11).

    Parameters
    ----------
    J : array_like, shape (m, n)
        Task Jacobian.

    Returns
    -------
    ndarray, shape (n, n)
    """
    Jp = pinv(J, rcond)
    N = -Jp @ np.asarray(J, dtype=float)
    N[np.diag_indices_from(N)] += 1.0
    return 0.5 * (N + N.T)
