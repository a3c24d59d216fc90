"""safecobot: safe human-robot collaboration with redundant manipulators.

Subpackages (layers point downwards only, see DESIGN.md):

- :mod:`safecobot.robots`: immutable robot models (iiwa7, iiwa14, planar, random chains)
- :mod:`safecobot.kinematics`: frames, Jacobians, pseudo-inverses, null space, inverse kinematics
- :mod:`safecobot.dynamics`: GDAHJ/CRBA mass matrix, RNEA, gravity, Christoffel symbols, Coriolis
- :mod:`safecobot.geometry`: capsule distances (QR method)
- :mod:`safecobot.perception`: anthropometry, the coworker's capsules, laser and IMU processing, fusion
- :mod:`safecobot.planning`: time-optimal path parametrisation with path-projected dynamics (payload on the fly)
- :mod:`safecobot.control`: on-line collision avoidance and the task state machine
- :mod:`safecobot.interfaces` (import explicitly): the Robot protocol, SICK TiM driver, IMU stream
- :mod:`safecobot.sim` (import explicitly; needs MuJoCo): the digital twin of the cell
"""

from . import control, dynamics, errors, geometry, kinematics, perception, planning, robots

__version__ = "0.1.0"

__all__ = ["robots", "kinematics", "dynamics", "geometry", "perception", "planning", "control", "errors", "__version__"]
