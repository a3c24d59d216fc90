"""safecobot: safe human-robot collaboration with redundant manipulators.

Subpackages (layers point downwards only, see docs/design-notes.md):

- :mod:`safecobot.robots`: immutable robot models (iiwa7, iiwa14, planar, random chains)
- :mod:`safecobot.kinematics`: frames, Jacobians, pseudo-inverses, null space, inverse kinematics
- :mod:`safecobot.dynamics`: GDAHJ/CRBA mass matrix, RNEA, gravity, Christoffel symbols, Coriolis
- :mod:`safecobot.geometry`: capsule distances (QR method)
- :mod:`safecobot.perception`: anthropometry, the coworker's capsules, laser and IMU processing, fusion
- :mod:`safecobot.planning`: time-optimal path parametrisation with path-projected dynamics (payload on the fly)
- :mod:`safecobot.control`: on-line collision avoidance and the task state machine
- :mod:`safecobot.errors`: the exception taxonomy (docs/errors.md)
- :mod:`safecobot.interfaces` (import explicitly): the SICK TiM driver, IMU stream, KST client
- :mod:`safecobot.sim` (import explicitly; needs MuJoCo): the digital twin of the cell
- :mod:`safecobot.cell`: the runtime, the closed loop on the twin or on real devices, cell files

The subpackages load on first use (``sc.robots`` imports :mod:`safecobot.robots`), so that
``import safecobot`` and the command line start in a fraction of a second.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_LAZY = ("robots", "kinematics", "dynamics", "geometry", "perception", "planning", "control", "errors", "cell")

__all__ = [
    "robots",
    "kinematics",
    "dynamics",
    "geometry",
    "perception",
    "planning",
    "control",
    "errors",
    "cell",
    "__version__",
]

if TYPE_CHECKING:
    from . import cell, control, dynamics, errors, geometry, kinematics, perception, planning, robots


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module = importlib.import_module(f".{name}", __name__)
        globals()[name] = module
        return module
    raise AttributeError(f"module 'safecobot' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
