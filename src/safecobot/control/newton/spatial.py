"""Joint gradient (3.39) and Hessian (3.38) of the total potential (3.36) for a 3-D arm with capsules.

The same method as the planar test (:mod:`.joint_space`) for any :class:`~safecobot.robots.RobotModel`
with body capsules (the iiwa): attraction of the TCP to a goal (3.40), repulsion (3.41) of every
robot capsule from every obstacle capsule -- static fixtures and the coworker's limbs alike --
and joint-limit repulsion. All in the robot base frame, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..._checks import finite_array
from ..._kernel_call import BOOL, MAT, OUT1, OUT2, OUT3, PACKED, VEC, Kernel
from ...errors import ConfigurationError, InputTypeError, InputValueError, ModelError, NonFiniteError
from ...robots.model import RobotModel
from . import _spatial_kernels as K

# P, caps, tcp, q, q_min, q_max, goal, obstacles (m, 7), planes (kp, 4), params, hessian,
# frames R (n, 3, 3) and p (n, 3), capsules (k, 7), TCP (4, 4), J (3, n), Jt (3, n), g, H, closest (7,)
_EVALUATE = Kernel(
    K.evaluate,
    PACKED,
    PACKED,
    PACKED,
    VEC,
    OUT1,
    OUT1,
    VEC,
    MAT,
    MAT,
    OUT1,
    BOOL,
    OUT3,
    OUT2,
    OUT2,
    OUT2,
    OUT2,
    OUT2,
    OUT1,
    OUT2,
    OUT1,
)


@dataclass(frozen=True)
class SpatialParams:
    """Gains and distances of the 3-D total potential and of its damped Newton step [SI].

    k_att : attraction gain of eq. (3.40).
    k_rep, rho0, rho1 : repulsion gain, forbidden distance and influence distance of eq. (3.41)
        [m], on the signed capsule-capsule distance rho (surface to surface).
    e_min : smallest rho - rho0 evaluated [m]: inside rho0 the repulsion saturates there instead
        of becoming infinite (a person may step closer than rho0; the arm must still be pushed).
    k_lim, lim_rho1 : joint-limit repulsion, rho = distance to the limit [rad].
    eps, lambda_max : damping threshold on the smallest singular value of H and the largest damping
        (eq. 3.37; ``lambda_max`` is in the units of H, k_att m^2).

    The defaults balance at a human distance of about 15 cm: the repulsion gradient
    k_rep / (rho - rho0)^2 equals the pull k_att |e| of a 0.3 m TCP error at rho - rho0 = 0.1 m.
    The repulsion is eq. (3.41) minus its tangent at rho1 (C1 there; see ``_spatial_kernels._phi``).
    lambda_max = 0.3 is about a tenth of the iiwa's largest J^T J eigenvalue at the TCP: the step
    is Newton's in the well-conditioned directions and a short gradient step in the rest.
    """

    k_att: float = 1.0
    k_rep: float = 3.0e-3
    rho0: float = 0.05
    rho1: float = 0.20
    e_min: float = 0.005
    k_lim: float = 1.0e-3
    lim_rho1: float = 0.2
    eps: float = 0.3
    lambda_max: float = 0.3

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ConfigurationError(f"SpatialParams.{f.name} must be a number, got {type(v).__name__}")
            if not np.isfinite(v):
                raise ConfigurationError(f"SpatialParams.{f.name} must be finite, got {v}")
        if not (0.0 <= self.rho0 < self.rho1):
            raise ConfigurationError(f"SpatialParams: need 0 <= rho0 < rho1, got {self.rho0}, {self.rho1}")
        if min(self.k_att, self.k_rep, self.k_lim) < 0 or self.e_min <= 0 or self.lim_rho1 <= 0:
            raise ConfigurationError(
                f"SpatialParams: gains k_att, k_rep, k_lim must be >= 0 and e_min, lim_rho1 > 0, got {self.k_att},"
                f" {self.k_rep}, {self.k_lim}, {self.e_min}, {self.lim_rho1}"
            )
        if self.eps <= 0 or self.lambda_max <= 0:
            raise ConfigurationError(
                "SpatialParams: eps and lambda_max must be > 0 (H is rank-deficient "
                f"for a redundant arm; the damping keeps the step bounded), got {self.eps}, {self.lambda_max}"
            )

    def packed(self) -> np.ndarray:
        """The kernel layout (see control.newton._spatial_kernels)."""
        return np.array([self.k_att, self.k_rep, self.rho0, self.rho1, self.k_lim, self.lim_rho1, self.e_min])


@dataclass(frozen=True)
class SpatialEval:
    """One evaluation (copies): u, g (n,), H (n, n), clearance min(rho - rho0) [m], TCP error [m],
    the closest robot-obstacle pair (distance [m], point on the robot (3,), on the obstacle (3,)),
    the TCP position Jacobian (3, n) and the number of active repulsion pairs."""

    u: float
    g: np.ndarray
    H: np.ndarray
    clearance: float
    tcp_error: float
    d_min: float
    point_robot: np.ndarray
    point_obstacle: np.ndarray
    tcp_jacobian: np.ndarray
    active_pairs: int


class SpatialPotential:
    """Preallocated evaluator of the 3-D total potential of one robot (one Numba call per evaluation).

    ``evaluate(q, goal, obstacles, planes)`` with q (n,) [rad], goal (3,) [m], obstacles (m, 7)
    capsule rows (start (3), end (3), radius) and planes (kp, 4) half-spaces (unit normal, offset
    c: the free side is n.x > c), all in the robot base frame; m and kp may be 0. Capsules on
    links 0 and 1 are not checked against planes (they stand on the table the robot is bolted to).
    """

    def __init__(self, model: RobotModel, params: SpatialParams | None = None) -> None:
        if not isinstance(model, RobotModel):
            raise InputTypeError(f"model must be a RobotModel, got {type(model).__name__}")
        if len(model.capsules) == 0:
            raise ModelError(f"model {model.name!r} has no body capsules; the repulsion needs them")
        params = SpatialParams() if params is None else params
        if not isinstance(params, SpatialParams):
            raise InputTypeError(f"params must be SpatialParams, got {type(params).__name__}")
        self.model = model
        self.params = params
        self.p = params.packed()
        n, k = model.n, model.capsule_pack.shape[0]
        self._q_min = np.ascontiguousarray(model.q_min, dtype=float)
        self._q_max = np.ascontiguousarray(model.q_max, dtype=float)
        self._R = np.empty((n, 3, 3))
        self._pf = np.empty((n, 3))
        self._capt = np.empty((k, 7))
        self._T = np.empty((4, 4))
        self._J = np.zeros((3, n))
        self.tcp_jacobian = np.zeros((3, n))
        self.g = np.empty(n)
        self.H = np.empty((n, n))
        self.closest = np.empty(7)

    def check(self, q, goal, obstacles, planes=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Validated float64 copies of the inputs (typed errors for bad shapes and NaN)."""
        q = finite_array(q, (self.model.n,), "q")
        goal = finite_array(goal, (3,), "goal")
        obstacles = finite_array(obstacles, (None, 7), "obstacles")
        if np.any(obstacles[:, 6] < 0.0):
            raise InputValueError(f"obstacles: capsule radii (column 6) must be >= 0, got {obstacles[:, 6].tolist()}")
        return q, goal, obstacles, check_planes(planes)

    def evaluate_into(self, q, goal, obstacles, planes, hessian: bool = True) -> tuple[float, float, float, int]:
        """Fill ``g``, ``H``, ``tcp_jacobian`` and ``closest`` in place (inputs already checked).

        Returns (u, clearance, tcp_error, active_pairs).
        """
        u, c, e, na = _EVALUATE.entry(
            self.model.packed,
            self.model.capsule_pack,
            self.model.tcp_offset,
            q,
            self._q_min,
            self._q_max,
            goal,
            obstacles,
            planes,
            self.p,
            bool(hessian),
            self._R,
            self._pf,
            self._capt,
            self._T,
            self._J,
            self.tcp_jacobian,
            self.g,
            self.H,
            self.closest,
        )
        return float(u), float(c), float(e), int(na)

    def evaluate(self, q, goal, obstacles, planes=None, hessian: bool = True) -> SpatialEval:
        q, goal, obstacles, planes = self.check(q, goal, obstacles, planes)
        u, c, e, na = self.evaluate_into(q, goal, obstacles, planes, hessian)
        if not np.isfinite(u):
            raise NonFiniteError("the potential is not finite at this configuration (a joint beyond its limit?)")
        return SpatialEval(
            u,
            self.g.copy(),
            self.H.copy() if hessian else np.zeros((0, 0)),
            c,
            e,
            float(self.closest[0]),
            self.closest[1:4].copy(),
            self.closest[4:7].copy(),
            self.tcp_jacobian.copy(),
            na,
        )


def check_planes(planes) -> np.ndarray:
    """(kp, 4) half-spaces (unit normal n, offset c; free side n.x > c) as float64; None = none."""
    if planes is None:
        return np.zeros((0, 4))
    planes = finite_array(planes, (None, 4), "planes")
    if planes.shape[0] and not np.allclose(np.linalg.norm(planes[:, :3], axis=1), 1.0, atol=1e-9):
        raise InputValueError("planes: the normals (columns 0-2) must be unit vectors")
    return planes
