"""Pinocchio counterparts of safecobot models, for benchmarks and as the tests' oracle.

Pinocchio (PyPI ``pin``) is a development dependency: it is imported inside the functions, so
importing this module never requires it, and library code outside ``apps.bench`` never imports it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ...robots import RobotModel

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

#: Name of the fixed Pinocchio frame that carries the model's TCP.
TCP_FRAME = "tcp"


def pinocchio_model(m: RobotModel) -> tuple[pin.Model, pin.Data]:
    """Pinocchio model and data of ``m``, built from the same modified DH and inertial data.

    Joint i is a RevoluteZ placed at ``RotX(alpha_i) TransX(a_i) TransZ(d_i)`` in its parent.
    Because ``RotZ(q) TransZ(d) = TransZ(d) RotZ(q)``, the joint frame is DH frame i, so the link
    inertias (COM and inertia about the COM, in frame i) attach unchanged. A fixed operational
    frame named :data:`TCP_FRAME` carries ``m.tcp_offset`` (flange and tool).

    Parameters
    ----------
    m : RobotModel

    Returns
    -------
    model : pinocchio.Model
    data : pinocchio.Data
    """
    import pinocchio as pin

    model = pin.Model()
    model.gravity.linear = np.asarray(m.gravity, dtype=float)
    parent = 0
    for i in range(m.n):
        placement = pin.SE3(pin.utils.rotate("x", float(m.alpha[i])), np.array([m.a[i], 0.0, 0.0])) * pin.SE3(
            np.eye(3), np.array([0.0, 0.0, m.d[i]])
        )
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        model.appendBodyToJoint(
            jid, pin.Inertia(float(m.mass[i]), m.com[i].copy(), m.inertia[i].copy()), pin.SE3.Identity()
        )
        parent = jid
    T = m.tcp_offset
    model.addFrame(pin.Frame(TCP_FRAME, parent, 0, pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()), pin.FrameType.OP_FRAME))
    return model, model.createData()


def pin_mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Full symmetric M(q) from ``pin.crba`` (which fills only the upper triangle)."""
    import pinocchio as pin

    M = pin.crba(model, data, q).copy()
    return np.triu(M) + np.triu(M, 1).T


def christoffel_route(model: pin.Model, data: pin.Data) -> Callable[[np.ndarray], np.ndarray]:
    """The "Pinocchio route" to Christoffel symbols, as a function of q returning G (n, n, n).

    n calls of ``computeCoriolisMatrix`` with the unit velocities e_i give
    ``C(q, e_i)[k, j] = X[k, i, j]`` with ``sum_ij X[k, i, j] qd_i qd_j`` the Coriolis torque; the
    part of X symmetric in (i, j) is the unique symmetric ``G[k, i, j] = c_ij^k``. The unit vectors
    and the work array are allocated once here, so timing the returned function measures
    Pinocchio's calls and the symmetrisation, not set-up.
    """
    import pinocchio as pin

    n = model.nv
    units = [np.ascontiguousarray(e) for e in np.eye(n)]
    X = np.empty((n, n, n))
    coriolis = pin.computeCoriolisMatrix

    def route(q: np.ndarray) -> np.ndarray:
        for i, e in enumerate(units):
            X[:, i, :] = coriolis(model, data, q, e)
        return 0.5 * (X + X.transpose(0, 2, 1))

    return route


def pin_christoffel(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """G[k, i, j] = c_ij^k by the Pinocchio route (see :func:`christoffel_route`)."""
    return christoffel_route(model, data)(q)
