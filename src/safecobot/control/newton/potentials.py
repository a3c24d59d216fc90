"""Cartesian potentials of the Newton-method avoidance (thesis eqs. 3.40-3.41) with analytic derivatives.

Each function returns ``(u, grad, hess)`` in the Cartesian space of its argument (2-D or 3-D),
the pieces that eqs. (3.38)-(3.39) map into joint space.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import ConfigurationError, InputShapeError, NonFiniteError


@dataclass(frozen=True)
class PotentialParams:
    """Gains and distances of the total potential (3.36) [SI].

    k_att : attraction gain of eq. (3.40) [1/m^2 in potential units].
    k_rep, rho0, rho1 : repulsion gain, forbidden distance and influence distance of eq. (3.41) [m].
    k_lim, lim_rho1 : joint-limit repulsion (same form, rho = distance to the limit [rad], rho0 = 0).
    q_min, q_max : joint limits [rad] (the same for every joint of the planar arm).
    k_self, self_rho1 : self-collision repulsion between non-adjacent links (0 disables).
    eps, lambda_max : damping threshold on the smallest singular value of H and the largest damping.

    The defaults are the planar test's. The thesis publishes neither its gains nor its scene; k_att
    is set against k_rep so that the fixed-step gradient needs iterations of the thesis' order
    (Table 3.3: 18073) on the default scene, and eps = lambda_max is a tenth of the smallest
    attraction curvature k_att sigma^2 of a bent 15-link arm. Newton's iteration count hardly
    depends on k_att, the gradient's is inversely proportional to it (docs/newton.md, "Gains").
    """

    k_att: float = 0.1
    k_rep: float = 1.0e-2
    rho0: float = 0.01
    rho1: float = 0.06
    k_lim: float = 1.0e-3
    lim_rho1: float = 0.3
    q_min: float = float(np.deg2rad(-170.0))
    q_max: float = float(np.deg2rad(170.0))
    k_self: float = 2.0e-5
    self_rho1: float = 0.04
    eps: float = 0.01
    lambda_max: float = 0.01

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ConfigurationError(f"PotentialParams.{name} must be a number, got {type(v).__name__}")
            if not np.isfinite(v):
                raise ConfigurationError(f"PotentialParams.{name} must be finite, got {v}")
        if not (0.0 <= self.rho0 < self.rho1):
            raise ConfigurationError(f"PotentialParams: need 0 <= rho0 < rho1, got {self.rho0}, {self.rho1}")
        if min(self.k_att, self.k_rep, self.k_lim, self.k_self, self.eps, self.lambda_max) < 0:
            raise ConfigurationError(
                "PotentialParams: gains k_att, k_rep, k_lim, k_self, eps and lambda_max must be >= 0, got"
                f" {self.k_att}, {self.k_rep}, {self.k_lim}, {self.k_self}, {self.eps}, {self.lambda_max}"
            )
        if self.q_min >= self.q_max or self.lim_rho1 <= 0 or self.self_rho1 <= 0:
            raise ConfigurationError(
                f"PotentialParams: need q_min < q_max, lim_rho1 > 0, self_rho1 > 0, got {self.q_min}, {self.q_max},"
                f" {self.lim_rho1}, {self.self_rho1}"
            )

    def packed(self) -> np.ndarray:
        """The kernel layout (see control.newton._kernels)."""
        return np.array(
            [
                self.k_att,
                self.k_rep,
                self.rho0,
                self.rho1,
                self.k_lim,
                self.lim_rho1,
                self.q_min,
                self.q_max,
                self.k_self,
                self.self_rho1,
                self.eps,
                self.lambda_max,
            ]
        )


def _vec(x, name: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.shape[0] not in (2, 3):
        raise InputShapeError(f"{name} must be a 2- or 3-vector, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise NonFiniteError(f"{name} must be finite")
    return x


def attraction(x, goal, k_att: float):
    """Eq. (3.40): u = k/2 |x - goal|^2, grad = k (x - goal), Hessian = k I."""
    x = _vec(x, "x")
    goal = _vec(goal, "goal")
    if goal.shape != x.shape:
        raise InputShapeError("attraction: x and goal must have the same length")
    e = x - goal
    return 0.5 * k_att * float(e @ e), k_att * e, k_att * np.eye(x.shape[0])


def repulsion_scalar(rho: float, k_rep: float, rho0: float, rho1: float):
    """Eq. (3.41) as a function of the distance: (u, du/drho, d2u/drho2); zero beyond rho1.

    Raises NonFiniteError inside the forbidden zone rho <= rho0 (the potential is infinite there).
    """
    if rho > rho1:
        return 0.0, 0.0, 0.0
    if rho <= rho0:
        raise NonFiniteError(f"repulsion: rho = {rho:.4g} m is inside the forbidden zone rho0 = {rho0:.4g} m")
    e = rho - rho0
    return k_rep / e - k_rep / (rho1 - rho0), -k_rep / e**2, 2.0 * k_rep / e**3


def repulsion(x, center, radius: float, k_rep: float, rho0: float, rho1: float):
    """Eq. (3.41) of a point x near a sphere/circle (center, radius): rho = |x - center| - radius.

    grad = phi'(rho) n, Hessian = phi''(rho) n n^T + phi'(rho)/|x - c| (I - n n^T), n = (x - c)/|x - c|.
    """
    x = _vec(x, "x")
    c = _vec(center, "center")
    d = x - c
    r = float(np.linalg.norm(d))
    if r == 0.0:
        raise NonFiniteError("repulsion: the point is at the obstacle centre")
    u, d1, d2 = repulsion_scalar(r - radius, k_rep, rho0, rho1)
    nvec = d / r
    P = np.outer(nvec, nvec)
    return u, d1 * nvec, d2 * P + d1 / r * (np.eye(x.shape[0]) - P)
