"""Independent oracles for the tests: Pinocchio models built from the same DH data, finite differences."""

from __future__ import annotations

import numpy as np

# One implementation of the Pinocchio models, shared with the benchmarks (safecobot bench dynamics).
from safecobot.apps.bench._metrics import rel_err  # noqa: F401
from safecobot.apps.bench._pinocchio import pin_christoffel, pin_mass_matrix, pinocchio_model  # noqa: F401


def fd_christoffel(mass_matrix, q, h=1e-6) -> np.ndarray:
    """Christoffel symbols from central differences of M (eq. 5.36)."""
    n = q.shape[0]
    dM = np.empty((n, n, n))  # dM[a] = dM/dq_a
    for a in range(n):
        dq = np.zeros(n)
        dq[a] = h
        dM[a] = (mass_matrix(q + dq) - mass_matrix(q - dq)) / (2 * h)
    G = np.empty((n, n, n))
    for k in range(n):
        for i in range(n):
            for j in range(n):
                G[k, i, j] = 0.5 * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j])
    return G


def expected_counters(arrivals):
    """Reference: (received, lost, reordered, duplicates) of unwrapped sequence numbers in arrival order."""
    seen, first, newest, reordered, dups = set(), None, None, 0, 0
    for u in arrivals:
        if u in seen:
            dups += 1
            continue
        if first is None:
            first = newest = u
        elif u > newest:
            newest = u
        else:
            reordered += 1
        seen.add(u)
    lost = (newest - first) - len({v for v in seen if first < v <= newest})
    return len(seen), lost, reordered, dups
