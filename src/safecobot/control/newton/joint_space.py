"""Joint-space gradient (3.39) and Hessian (3.38) of the total potential (3.36) of a planar world."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._checks import finite_array
from ..._kernel_call import BOOL, CONST_VEC, OUT1, OUT2, VEC, Kernel
from ...errors import InputTypeError, NonFiniteError
from . import _kernels as K
from .potentials import PotentialParams
from .world import PlanarWorld

# q, world, params, joint positions (n + 1, 2), Jacobian columns (2, n), g, H, hessian
_EVALUATE = Kernel(K.evaluate, VEC, CONST_VEC, VEC, OUT2, OUT2, OUT1, OUT2, BOOL)
_CLEARANCE = Kernel(K.clearance, VEC, CONST_VEC, VEC, OUT2)


@dataclass(frozen=True)
class PotentialEval:
    """u (3.36), g (n,) (3.39), H (n, n) (3.38) and the smallest clearance rho - rho0 [m]."""

    u: float
    g: np.ndarray
    H: np.ndarray
    clearance: float


class PlanarPotential:
    """Preallocated evaluator of the total potential of one :class:`PlanarWorld`.

    ``H = sum_k J_k^T (nabla^2 u_k) J_k`` over the attraction at the tip, the repulsion of the
    point of each link closest to each circle, the self-collision repulsion of non-adjacent
    links and the joint-limit repulsion (eq. 3.38; the Gauss-Newton form of the thesis, which
    leaves out the sum_k nabla u_k . d^2 x_k / dq^2 curvature terms).
    """

    def __init__(self, world: PlanarWorld, params: PotentialParams | None = None) -> None:
        if not isinstance(world, PlanarWorld):
            raise InputTypeError(f"world must be a PlanarWorld, got {type(world).__name__}")
        params = PotentialParams() if params is None else params
        if not isinstance(params, PotentialParams):
            raise InputTypeError(f"params must be PotentialParams, got {type(params).__name__}")
        self.world = world
        self.params = params
        self.p = self.params.packed()
        n = world.n
        self._o = np.empty((n + 1, 2))
        self._jac = np.empty((2, n))  # Jacobian columns (x, y) of one Cartesian term
        self.g = np.empty(n)
        self.H = np.empty((n, n))
        self._s = np.empty(n)

    def _q(self, q) -> np.ndarray:
        return finite_array(q, (self.world.n,), "q")

    def evaluate(self, q, hessian: bool = True) -> PotentialEval:
        """u, g, H (copies) at q; raises NonFiniteError inside the forbidden zone of an obstacle."""
        q = self._q(q)
        u, c = _EVALUATE.entry(q, self.world.packed, self.p, self._o, self._jac, self.g, self.H, bool(hessian))
        if u == K.INSIDE:
            raise NonFiniteError(
                "the arm is inside the forbidden zone (rho <= rho0) of an obstacle, "
                "of itself or of a joint limit: the potential is infinite there"
            )
        return PotentialEval(float(u), self.g.copy(), self.H.copy() if hessian else np.zeros((0, 0)), float(c))

    def clearance(self, q) -> float:
        """Smallest rho - rho0 over every link and circle [m]."""
        return float(_CLEARANCE.entry(self._q(q), self.world.packed, self.p, self._o))
