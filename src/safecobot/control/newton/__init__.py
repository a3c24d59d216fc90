"""Collision avoidance by Newton's method on the potential field (thesis sec. 3.4, Appendix A).

- :mod:`.potentials`: the Cartesian attraction (3.40) and repulsion (3.41) with analytic
  gradients and Hessians; :class:`PotentialParams`.
- :mod:`.world`: :class:`PlanarWorld`, a planar arm among circles with a goal.
- :mod:`.planar`: the hyper-redundant planar test (15 DoF, 10 circles, a goal) drawn from a seed.
- :mod:`.joint_space`: joint gradient (3.39) and Hessian (3.38) of the total potential (3.36),
  with joint-limit and self-collision repulsion.
- :mod:`.steps`: damped Newton step (3.37, 3.43), fixed-step gradient (3.44), momentum.
- :mod:`.solver`: whole runs of a method and the search for its largest safe step.
- :mod:`.spatial`: the same potential, gradient and Hessian for a 3-D arm with capsules (the iiwa).
- :mod:`.controller`: the damped Newton step as a 1 kHz joint-velocity controller.
"""

from .controller import NewtonAvoidanceController, NewtonInfo
from .joint_space import PlanarPotential, PotentialEval
from .planar import planar_world
from .potentials import PotentialParams, attraction, repulsion, repulsion_scalar
from .solver import METHODS, RunResult, largest_safe_step, run
from .spatial import SpatialEval, SpatialParams, SpatialPotential
from .steps import MomentumState, NewtonStepper, damping_factor, gradient_step, momentum_step, newton_direction
from .world import PlanarWorld

__all__ = [
    "PotentialParams",
    "attraction",
    "repulsion",
    "repulsion_scalar",
    "PlanarWorld",
    "planar_world",
    "PlanarPotential",
    "PotentialEval",
    "NewtonStepper",
    "MomentumState",
    "damping_factor",
    "newton_direction",
    "gradient_step",
    "momentum_step",
    "METHODS",
    "RunResult",
    "run",
    "largest_safe_step",
    "SpatialParams",
    "SpatialPotential",
    "SpatialEval",
    "NewtonAvoidanceController",
    "NewtonInfo",
]
