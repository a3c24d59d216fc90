"""The planar world of thesis sec. 3.4.3 (Fig. 3.23): an arm of n links based at the origin, circles and a goal.

:class:`PlanarWorld` is the data every planar piece works on (:mod:`.joint_space`, :mod:`.solver`);
:func:`~.planar.planar_world` draws the thesis' test scene from a seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..._checks import finite_array, finite_scalar
from ..._kernel_call import FLOAT, OUT2, VEC, Kernel
from ...errors import InputValueError
from ...robots import planar
from . import _kernels as K

_CHAIN = Kernel(K.chain_points, VEC, FLOAT, OUT2)  # q (n,), link length, joint positions (n + 1, 2)


@dataclass(frozen=True)
class PlanarWorld:
    """A planar arm of ``n`` links of ``link_length`` [m] based at the origin, circles and a goal.

    obstacles : (m, 3) circles (cx, cy, radius) [m]; goal : (2,) [m]; q0 : (n,) start [rad]
    (vertically straight: q0 = (pi/2, 0, ..., 0), as in the thesis). Link i is the segment from
    joint i to joint i+1 with ``link_radius`` [m], the same arm as :func:`safecobot.robots.planar`.

    Raises InputShapeError, NonFiniteError or InputValueError (n < 2, a length or radius out of range).
    """

    n: int
    link_length: float
    link_radius: float
    obstacles: np.ndarray
    goal: np.ndarray
    q0: np.ndarray
    seed: int | None = None
    packed: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 2:
            raise InputValueError(f"PlanarWorld: n must be an integer >= 2 (links), got {self.n!r}")
        obs = finite_array(self.obstacles, (None, 3), "obstacles")
        goal = finite_array(self.goal, (2,), "goal")
        q0 = finite_array(self.q0, (int(self.n),), "q0")
        length = finite_scalar(self.link_length, "link_length")
        radius = finite_scalar(self.link_radius, "link_radius")
        if not length > 0.0 or not radius >= 0.0:
            raise InputValueError(
                f"PlanarWorld: need link_length > 0 and link_radius >= 0 [m], got {length} and {radius}"
            )
        if np.any(obs[:, 2] <= 0.0):
            i = int(np.flatnonzero(obs[:, 2] <= 0.0)[0])
            raise InputValueError(
                f"PlanarWorld: circle radii (obstacles column 2) must be > 0 m, got {obs[i, 2]} at row {i}"
            )
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "link_length", length)
        object.__setattr__(self, "link_radius", radius)
        object.__setattr__(self, "obstacles", obs)
        object.__setattr__(self, "goal", goal)
        object.__setattr__(self, "q0", q0)
        w = np.concatenate([[self.n, length, radius, obs.shape[0]], goal, obs.ravel()])
        w.flags.writeable = False
        object.__setattr__(self, "packed", w)

    @property
    def m(self) -> int:
        return self.obstacles.shape[0]

    def model(self):
        """The same arm as a :class:`~safecobot.robots.RobotModel` (``robots.planar``)."""
        return planar(self.n, link_length=self.link_length, radius=max(self.link_radius, 1e-3))

    def points(self, q) -> np.ndarray:
        """(n+1, 2) joint positions, the last one the tip (EEF)."""
        q = finite_array(q, (self.n,), "q")
        o = np.empty((self.n + 1, 2))
        _CHAIN.entry(q, self.link_length, o)
        return o


__all__ = ["PlanarWorld"]
