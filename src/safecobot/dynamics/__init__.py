"""Rigid-body dynamics of serial chains: ``tau = M(q) qdd + C(q, qd) qd + g(q)`` (eq. 5.1).

Units: rad, rad/s, rad/s^2, N m, kg m^2. Gravity is ``model.gravity`` in the base frame.
Hot paths are Numba kernels; each public function accepts ``out=`` to avoid allocation.
"""

from .christoffel import christoffel, coriolis_matrix, mass_matrix_derivative
from .forward_dynamics import forward_dynamics
from .inverse_dynamics import gravity_torques, inverse_dynamics
from .mass_matrix import mass_matrix

__all__ = [
    "mass_matrix",
    "christoffel",
    "coriolis_matrix",
    "mass_matrix_derivative",
    "gravity_torques",
    "inverse_dynamics",
    "forward_dynamics",
]
