"""KST's general-purpose functions: safecobot's kinematics and dynamics under KST's names, checked against
the algorithms they name and against the identities between them."""

from __future__ import annotations

import numpy as np
import pytest

import safecobot as sc
from safecobot import robots
from safecobot.interfaces.kst import general

Q = robots.HOME


@pytest.mark.parametrize(
    "model", [robots.iiwa14(), robots.iiwa7(), robots.planar(3)], ids=["iiwa14", "iiwa7", "planar3"]
)
def test_general_purpose_functions_are_safecobots_algorithms_on_the_model(model):
    n = model.n
    q = (Q[:n] if n == 7 else np.zeros(n)) + 0.1
    qd = np.full(n, 0.2)
    T, J = general.gen_DirectKinematics(model, q)
    np.testing.assert_allclose(T, sc.kinematics.tcp_pose(model, q))
    np.testing.assert_allclose(J, sc.kinematics.jacobian(model, q))
    link = min(4, n)
    np.testing.assert_allclose(
        general.gen_partialJacobian(model, q, link, [0, 0, 0.1]),
        sc.kinematics.jacobian(model, q, link=link, point=[0, 0, 0.1]),
    )
    M = general.gen_MassMatrix(model, q)
    np.testing.assert_allclose(M, sc.dynamics.mass_matrix(model, q))
    C = general.gen_CoriolisMatrix(model, q, qd)
    Cc = general.gen_CentrifugalMatrix(model, q)
    G = sc.dynamics.christoffel(model, q)
    np.testing.assert_allclose(Cc @ qd**2, np.einsum("kii,i->k", G, qd**2), atol=1e-12)  # the centrifugal part
    g = general.gen_GravityVector(model, q)
    tau = general.gen_InverseDynamics(model, q, qd, np.zeros(n))
    np.testing.assert_allclose(tau, C @ qd + g, atol=1e-9)  # tau = M qdd + C qd + g with qdd = 0
    qdd = np.linspace(-1.0, 1.0, n)
    tau = general.gen_InverseDynamics(model, q, qd, qdd)
    np.testing.assert_allclose(tau, M @ qdd + C @ qd + g, atol=1e-9)
    np.testing.assert_allclose(general.gen_DirectDynamics(model, q, qd, tau), qdd, atol=1e-8)  # its inverse
    N = general.gen_NullSpaceMatrix(model, q)
    np.testing.assert_allclose(J @ N, 0, atol=1e-9)
    np.testing.assert_allclose(N @ N, N, atol=1e-9)  # a projector


def test_inverse_kinematics_reaches_the_pose_and_the_kst_spellings_are_the_same_functions():
    m = robots.iiwa14()
    T, _ = general.gen_DirectKinematics(m, Q + 0.1)
    r = general.gen_InverseKinematics(m, Q, T)
    assert r.success
    np.testing.assert_allclose(sc.kinematics.tcp_pose(m, r.q), T, atol=1e-6)
    assert general.directKinematics is general.gen_DirectKinematics
    assert general.gen_partialJacobeian is general.gen_partialJacobean is general.gen_partialJacobian
