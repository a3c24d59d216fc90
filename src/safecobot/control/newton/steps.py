"""Update steps: damped Newton (3.37, 3.43), fixed-step gradient (3.44) and momentum baselines."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._checks import as_float_array, check_out, finite_array, finite_scalar
from ..._kernel_call import BOOL, CONST_VEC, FLOAT, MAT, OUT1, OUT2, VEC, Kernel, raise_for_status
from ...errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError
from . import _kernels as K
from .joint_space import PlanarPotential

_DAMPING = Kernel(K.damping, FLOAT, FLOAT, FLOAT)  # sigma_min, eps, lambda_max
_DIRECTION = Kernel(K.newton_direction, MAT, VEC, FLOAT, FLOAT, OUT1)  # H, g, eps, lambda_max, s
# q, world, params, alpha, normalize, joint positions (n + 1, 2), Jacobian columns (2, n), g, H, s, q_out
_ITERATION = Kernel(K.newton_iteration, VEC, CONST_VEC, VEC, FLOAT, BOOL, OUT2, OUT2, OUT1, OUT2, OUT1, OUT1)
_F64 = np.dtype(np.float64)


def damping_factor(sigma_min: float, eps: float, lambda_max: float) -> float:
    """lambda = lambda_max (1 - (sigma_min/eps)^2) below eps, 0 above (the damping of [105], on H)."""
    sigma_min = finite_scalar(sigma_min, "sigma_min")
    eps = finite_scalar(eps, "eps")
    lambda_max = finite_scalar(lambda_max, "lambda_max")
    if sigma_min < 0 or eps <= 0 or lambda_max < 0:
        raise InputValueError(
            f"damping_factor: need sigma_min >= 0, eps > 0, lambda_max >= 0, got {sigma_min}, {eps}, {lambda_max}"
        )
    return float(_DAMPING.entry(sigma_min, eps, lambda_max))


def newton_direction(H, g, eps: float = 2.0, lambda_max: float = 2.0):
    """(H + lambda I)^-1 g with lambda from the smallest singular value of H; returns (s, lambda).

    H symmetric (n, n): the solve uses |eigenvalues| + lambda (equal to H + lambda I when H is
    positive semi-definite; a descent direction also where repulsion makes H indefinite).
    """
    g = finite_array(g, (None,), "g")
    n = g.shape[0]
    H = finite_array(H, (n, n), "H")
    eps = finite_scalar(eps, "eps")
    lambda_max = finite_scalar(lambda_max, "lambda_max")
    if eps <= 0 or lambda_max < 0:
        raise InputValueError(f"newton_direction: need eps > 0 and lambda_max >= 0, got {eps}, {lambda_max}")
    s = np.empty(n)
    lam, _ = _DIRECTION.entry(H, g, eps, lambda_max, s)
    return s, float(lam)


class NewtonStepper:
    """One Newton iteration (3.37) -- evaluate, damp, solve, step -- in one Numba call.

    ``step(q, alpha, normalize=False, out=None)`` returns q_next (``out`` reused if given);
    with ``normalize`` the direction is scaled to unit length, eq. (3.43).
    """

    def __init__(self, potential: PlanarPotential) -> None:
        if not isinstance(potential, PlanarPotential):
            raise InputTypeError(f"potential must be a PlanarPotential, got {type(potential).__name__}")
        self.potential = potential
        n = potential.world.n
        self._o = np.empty((n + 1, 2))
        self._jac = np.empty((2, n))  # Jacobian columns (x, y) of one Cartesian term
        self._g = np.empty(n)
        self._H = np.empty((n, n))
        self._s = np.empty(n)
        self._w = potential.world.packed
        self._p = potential.p
        self.last_u = 0.0
        self.last_clearance = 0.0
        self.last_lambda = 0.0

    def step(self, q, alpha: float = 1.0, normalize: bool = False, out: np.ndarray | None = None) -> np.ndarray:
        """q_next (n,) [rad] = q - alpha s (eq. 3.37; s of unit length with ``normalize``, eq. 3.43).

        Raises InputShapeError for a q or ``out`` of the wrong shape, NonFiniteError for a
        non-finite q or alpha, or a q inside the forbidden zone of an obstacle or a limit.
        """
        n = self._g.shape[0]
        if not (type(q) is np.ndarray and q.dtype is _F64 and q.shape == (n,)):
            q = as_float_array(q, "q")
            if q.shape != (n,):
                raise InputShapeError(f"q must have shape ({n},), got {q.shape}")
        if out is None:
            out = np.empty(n)
        else:
            out = check_out(out, (n,))
        status, u, c, lam = _ITERATION.entry(
            q, self._w, self._p, alpha, normalize, self._o, self._jac, self._g, self._H, self._s, out
        )
        if status:
            raise_for_status(status, {"q": q, "alpha": alpha}, detail="the Newton step is not finite (singular H?)")
        if u == K.INSIDE:
            raise NonFiniteError("NewtonStepper.step: q is inside the forbidden zone of an obstacle or limit")
        self.last_u, self.last_clearance, self.last_lambda = u, c, lam
        return out


@dataclass
class MomentumState:
    """Velocity of the momentum method (v = beta v - alpha g; q += v)."""

    v: np.ndarray


def gradient_step(q, g, alpha: float, normalize: bool = False) -> np.ndarray:
    """Fixed-step gradient descent q - alpha g, or q - alpha g/|g| (eq. 3.44) with ``normalize``; q, g (n,)."""
    q = finite_array(q, (None,), "q")
    g = finite_array(g, q.shape, "g")
    alpha = finite_scalar(alpha, "alpha")
    if normalize:
        ng = float(np.linalg.norm(g))
        return q - (alpha / ng * g if ng > 0 else 0.0)
    return q - alpha * g


def momentum_step(state: MomentumState, q, g, alpha: float, beta: float = 0.9) -> tuple[MomentumState, np.ndarray]:
    """Gradient descent with momentum [109]: returns (new state, q + v); q, g, state.v (n,)."""
    q = finite_array(q, (None,), "q")
    g = finite_array(g, q.shape, "g")
    v = beta * finite_array(state.v, q.shape, "state.v") - finite_scalar(alpha, "alpha") * g
    return MomentumState(v), q + v
