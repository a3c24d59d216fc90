"""Forward dynamics against Pinocchio's ABA and as the inverse of RNEA."""

import numpy as np
import pinocchio as pin
import pytest

import safecobot as sc
from models import random_state
from oracles import pinocchio_model, rel_err
from safecobot.errors import InputShapeError, NonFiniteError


def test_matches_aba_and_inverts_rnea(model, rng):
    pm, pd = pinocchio_model(model)
    q, qd, _, tau = random_state(model, rng)
    qdd = sc.dynamics.forward_dynamics(model, q, qd, tau)
    assert rel_err(qdd, pin.aba(pm, pd, q, qd, tau)) < 1e-9
    assert rel_err(sc.dynamics.inverse_dynamics(model, q, qd, qdd), tau) < 1e-9


def test_gravity_compensation_holds_still():
    m = sc.robots.iiwa14()
    q = sc.robots.HOME
    qdd = sc.dynamics.forward_dynamics(m, q, np.zeros(7), sc.dynamics.gravity_torques(m, q))
    np.testing.assert_allclose(qdd, 0.0, atol=1e-12)


def test_bad_input():
    m = sc.robots.iiwa14()
    z = np.zeros(7)
    with pytest.raises(NonFiniteError, match="tau"):
        sc.dynamics.forward_dynamics(m, z, z, np.full(7, np.nan))
    with pytest.raises(InputShapeError, match="tau"):
        sc.dynamics.forward_dynamics(m, z, z, np.zeros(8))


def test_matches_a_numpy_solve_of_the_equation_of_motion(model, rng):
    from oracles_numpy import mass_matrix_lagrangian, rnea

    q, qd, _, tau = random_state(model, rng)
    expected = np.linalg.solve(mass_matrix_lagrangian(model, q), tau - rnea(model, q, qd, np.zeros(model.n)))
    assert rel_err(sc.dynamics.forward_dynamics(model, q, qd, tau), expected) < 1e-8
