"""Update steps: damped Newton (3.37, 3.43), fixed-step gradient (3.44) and momentum baselines."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputShapeError, NonFiniteError
from . import _kernels as K
from .joint_space import PlanarPotential


def damping_factor(sigma_min: float, eps: float, lambda_max: float) -> float:
    """lambda = lambda_max (1 - (sigma_min/eps)^2) below eps, 0 above (the damping of [105], on H)."""
    if sigma_min < 0 or eps <= 0 or lambda_max < 0:
        raise InputShapeError("damping_factor: need sigma_min >= 0, eps > 0, lambda_max >= 0")
    return float(K.damping(float(sigma_min), float(eps), float(lambda_max)))


def newton_direction(H, g, eps: float = 2.0, lambda_max: float = 2.0):
    """(H + lambda I)^-1 g with lambda from the smallest singular value of H; returns (s, lambda).

    H symmetric (n, n): the solve uses |eigenvalues| + lambda (equal to H + lambda I when H is
    positive semi-definite; a descent direction also where repulsion makes H indefinite).
    """
    H = np.ascontiguousarray(H, dtype=float)
    g = np.ascontiguousarray(g, dtype=float)
    n = g.shape[0]
    if g.ndim != 1 or H.shape != (n, n):
        raise InputShapeError(f"newton_direction: need H (n, n) and g (n,), got {H.shape}, {g.shape}")
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(g))):
        raise NonFiniteError("newton_direction: H and g must be finite")
    s = np.empty(n)
    lam, _ = K.newton_direction(H, g, float(eps), float(lambda_max), s)
    return s, float(lam)


class NewtonStepper:
    """One Newton iteration (3.37) -- evaluate, damp, solve, step -- in one Numba call.

    ``step(q, alpha, normalize=False, out=None)`` returns q_next (``out`` reused if given);
    with ``normalize`` the direction is scaled to unit length, eq. (3.43).
    """

    def __init__(self, potential: PlanarPotential) -> None:
        self.potential = potential
        n = potential.world.n
        self._o = np.empty((n + 1, 2))
        self._jac = np.empty((2, n))  # Jacobian columns (x, y) of one Cartesian term
        self._g = np.empty(n)
        self._H = np.empty((n, n))
        self._s = np.empty(n)
        self._w = potential.world.packed
        self._p = potential.p
        self._fn = K.newton_iteration
        self.last_u = 0.0
        self.last_clearance = 0.0
        self.last_lambda = 0.0

    def step(self, q: np.ndarray, alpha: float = 1.0, normalize: bool = False, out: np.ndarray | None = None):
        if out is None:
            out = np.empty(self._g.shape[0])
        u, c, lam = self._fn(q, self._w, self._p, alpha, normalize, self._o, self._jac, self._g, self._H, self._s, out)
        if u == K.INSIDE:
            raise NonFiniteError("NewtonStepper.step: q is inside the forbidden zone of an obstacle or limit")
        self.last_u, self.last_clearance, self.last_lambda = u, c, lam
        return out


@dataclass
class MomentumState:
    """Velocity of the momentum method (v = beta v - alpha g; q += v)."""

    v: np.ndarray


def gradient_step(q, g, alpha: float, normalize: bool = False) -> np.ndarray:
    """Fixed-step gradient descent q - alpha g, or q - alpha g/|g| (eq. 3.44) with ``normalize``."""
    g = np.asarray(g, dtype=float)
    if normalize:
        ng = float(np.linalg.norm(g))
        return np.asarray(q, dtype=float) - (alpha / ng * g if ng > 0 else 0.0)
    return np.asarray(q, dtype=float) - alpha * g


def momentum_step(state: MomentumState, q, g, alpha: float, beta: float = 0.9):
    """Gradient descent with momentum [109]: returns (new state, q + v)."""
    v = beta * state.v - alpha * np.asarray(g, dtype=float)
    return MomentumState(v), np.asarray(q, dtype=float) + v
