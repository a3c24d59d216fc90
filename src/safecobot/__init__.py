"""safecobot: safe human-robot collaboration with redundant manipulators.

Subpackages (layers point downwards only, see DESIGN.md):

- :mod:`safecobot.robots`: immutable robot models (iiwa7, iiwa14, planar, random chains)
- :mod:`safecobot.kinematics`: frames, Jacobians, pseudo-inverses, null space, inverse kinematics
- :mod:`safecobot.dynamics`: GDAHJ/CRBA mass matrix, RNEA, gravity, Christoffel symbols, Coriolis
"""

from . import dynamics, errors, geometry, kinematics, robots

__version__ = "0.1.0"

__all__ = ["robots", "kinematics", "dynamics", "geometry", "errors", "__version__"]
