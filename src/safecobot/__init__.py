"""safecobot: safe human-robot collaboration with redundant manipulators.

Subpackages (layers point downwards only, see DESIGN.md):

- :mod:`safecobot.robots`: immutable robot models (iiwa7, iiwa14, planar, random chains)
- :mod:`safecobot.kinematics`: frames, Jacobians, pseudo-inverses, null space, inverse kinematics
- :mod:`safecobot.dynamics`: GDAHJ/CRBA mass matrix, RNEA, gravity, Christoffel symbols, Coriolis
- :mod:`safecobot.geometry`: capsule distances (QR method)
- :mod:`safecobot.perception`: anthropometry and the coworker's capsule model
- :mod:`safecobot.sim` (import explicitly; needs MuJoCo): the digital twin of the cell
"""

from . import dynamics, errors, geometry, kinematics, perception, robots

__version__ = "0.1.0"

__all__ = ["robots", "kinematics", "dynamics", "geometry", "perception", "errors", "__version__"]
