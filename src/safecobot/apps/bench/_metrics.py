"""Error metrics and the crossover rule used by the dynamics benchmark (thesis eqs. 5.32, 5.49)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def rel_err(a, b) -> float:
    """Norm-wise relative error ``||a - b|| / ||b||`` (b is the reference)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b)) / max(float(np.linalg.norm(b)), 1e-300)


def mass_matrix_error(A_crba, A_gdahj) -> float:
    """Eq. 5.32: ``e = 1/n^2 sum_ij |A_ij^CRBA - A_ij^GDAHJ|`` (absolute, in kg m^2)."""
    A_crba, A_gdahj = np.asarray(A_crba, dtype=float), np.asarray(A_gdahj, dtype=float)
    return float(np.abs(A_crba - A_gdahj).sum() / A_crba.shape[0] ** 2)


def christoffel_error(c, c_hat, threshold: float = 1e-14) -> float:
    """Eq. 5.49: ``e = 2/n^3 sum_ijk |(c - c_hat) / (c + c_hat)|`` over the non-zero symbols.

    As in the reference comparison script, "non-zero" means ``|c| >= threshold``; ``c`` is the
    recursive result and ``c_hat`` the symbolic one, both full (n, n, n) arrays.
    """
    c, c_hat = np.asarray(c, dtype=float), np.asarray(c_hat, dtype=float)
    mask = np.abs(c) >= threshold
    terms = np.abs((c[mask] - c_hat[mask]) / (c[mask] + c_hat[mask]))
    return float(2.0 * terms.sum() / c.shape[0] ** 3)


def crossover(sizes: Sequence[int], t_candidate: Sequence[float], t_baseline: Sequence[float]) -> int | None:
    """Smallest size from which the candidate is faster than the baseline at every larger size.

    A single noisy win below the real crossover does not count: the candidate must stay ahead up
    to the largest size measured. Returns None if it is not ahead at the largest size.
    """
    ahead = np.asarray(t_candidate) < np.asarray(t_baseline)
    first = None
    for n, ok in zip(sizes, ahead):
        if not ok:
            first = None
        elif first is None:
            first = int(n)
    return first
