"""Independent oracles for the tests: Pinocchio models built from the same DH data, finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from safecobot.robots import RobotModel


def pinocchio_model(m: RobotModel) -> tuple[pin.Model, pin.Data]:
    """Pinocchio model of ``m``: joint i placed at RotX(alpha_i) TransX(a_i) TransZ(d_i), a RevoluteZ.

    ``RotZ(q) TransZ(d) = TransZ(d) RotZ(q)``, so the joint frame equals DH frame i; link inertias
    (COM and inertia about the COM, frame i) attach unchanged. A fixed frame "tcp" carries the tool.
    """
    model = pin.Model()
    model.gravity.linear = np.asarray(m.gravity, dtype=float)
    parent = 0
    for i in range(m.n):
        placement = pin.SE3(pin.utils.rotate("x", float(m.alpha[i])), np.array([m.a[i], 0.0, 0.0])) * pin.SE3(
            np.eye(3), np.array([0.0, 0.0, m.d[i]]))
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        model.appendBodyToJoint(jid, pin.Inertia(float(m.mass[i]), m.com[i].copy(), m.inertia[i].copy()),
                                pin.SE3.Identity())
        parent = jid
    T = m.tcp_offset
    model.addFrame(pin.Frame("tcp", parent, 0, pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()), pin.FrameType.OP_FRAME))
    return model, model.createData()


def pin_mass_matrix(model, data, q) -> np.ndarray:
    M = pin.crba(model, data, q).copy()
    return np.triu(M) + np.triu(M, 1).T


def pin_christoffel(model, data, q) -> np.ndarray:
    """G[k, i, j] from n calls of computeCoriolisMatrix with unit velocities, symmetrised in (i, j).

    Pinocchio's C(q, e_i)[k, j] = X[k, i, j] satisfies sum X qd_i qd_j = the Coriolis torque, so its
    part symmetric in (i, j) is the unique symmetric G.
    """
    n = model.nv
    X = np.empty((n, n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        X[:, i, :] = pin.computeCoriolisMatrix(model, data, q, e)
    return 0.5 * (X + X.transpose(0, 2, 1))


def fd_christoffel(mass_matrix, q, h=1e-6) -> np.ndarray:
    """Christoffel symbols from central differences of M (eq. 5.36)."""
    n = q.shape[0]
    dM = np.empty((n, n, n))  # dM[a] = dM/dq_a
    for a in range(n):
        dq = np.zeros(n)
        dq[a] = h
        dM[a] = (mass_matrix(q + dq) - mass_matrix(q - dq)) / (2 * h)
    G = np.empty((n, n, n))
    for k in range(n):
        for i in range(n):
            for j in range(n):
                G[k, i, j] = 0.5 * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j])
    return G


def rel_err(a, b) -> float:
    """Norm-wise relative error ||a - b|| / max(||b||, tiny)."""
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))
