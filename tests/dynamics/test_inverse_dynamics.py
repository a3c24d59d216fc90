"""RNEA and gravity torques against Pinocchio, numpy and the M/C/g decomposition."""

import numpy as np
import pinocchio as pin
import pytest

import safecobot as sc
from models import random_state
from oracles import pinocchio_model, rel_err
from oracles_numpy import rnea
from safecobot.errors import InputShapeError, NonFiniteError


def test_inverse_dynamics_matches_pinocchio_and_numpy(model, rng):
    pm, pd = pinocchio_model(model)
    q, qd, qdd, _ = random_state(model, rng)
    tau = sc.dynamics.inverse_dynamics(model, q, qd, qdd)
    assert rel_err(tau, pin.rnea(pm, pd, q, qd, qdd)) < 1e-10
    assert rel_err(tau, rnea(model, q, qd, qdd)) < 1e-12


def test_decomposition_tau_equals_M_qdd_plus_C_qd_plus_g(model, rng):
    q, qd, qdd, _ = random_state(model, rng)
    tau = sc.dynamics.inverse_dynamics(model, q, qd, qdd)
    rhs = (
        sc.dynamics.mass_matrix(model, q) @ qdd
        + sc.dynamics.coriolis_matrix(model, q, qd) @ qd
        + sc.dynamics.gravity_torques(model, q)
    )
    assert rel_err(tau, rhs) < 1e-10


def test_gravity_matches_pinocchio_and_rnea_at_rest(model, rng):
    pm, pd = pinocchio_model(model)
    q = random_state(model, rng)[0]
    g = sc.dynamics.gravity_torques(model, q)
    assert rel_err(g, pin.computeGeneralizedGravity(pm, pd, q)) < 1e-10
    z = np.zeros(model.n)
    assert rel_err(g, sc.dynamics.inverse_dynamics(model, q, z, z)) < 1e-12


def test_gravity_is_the_gradient_of_potential_energy(rng):
    m = sc.robots.iiwa14()
    q = random_state(m, rng)[0]

    def potential(qq):
        T = sc.kinematics.link_frames(m, qq)
        pc = T[:, :3, 3] + np.einsum("nij,nj->ni", T[:, :3, :3], m.com)
        return -(m.mass * (pc @ m.gravity)).sum()

    h = 1e-6
    grad = np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(7)])
    np.testing.assert_allclose(sc.dynamics.gravity_torques(m, q), grad, atol=1e-7)


def test_planar_arm_in_the_horizontal_plane_feels_no_gravity():
    m = sc.robots.planar(4)
    np.testing.assert_allclose(sc.dynamics.gravity_torques(m, np.array([0.1, 0.2, -0.3, 0.4])), 0.0, atol=1e-15)


def test_bad_input():
    m = sc.robots.iiwa14()
    z = np.zeros(7)
    with pytest.raises(InputShapeError, match="qdd"):
        sc.dynamics.inverse_dynamics(m, z, z, np.zeros(3))
    with pytest.raises(NonFiniteError, match="qd"):
        sc.dynamics.inverse_dynamics(m, z, np.full(7, np.nan), z)
    with pytest.raises(NonFiniteError):
        sc.dynamics.gravity_torques(m, np.full(7, -np.inf))
