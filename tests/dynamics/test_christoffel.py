"""Christoffel symbols, Coriolis matrix and dM/dt: Pinocchio, finite differences, closed form, properties."""

import numpy as np
import pinocchio as pin
import pytest

import safecobot as sc
from models import random_state
from oracles import fd_christoffel, pin_christoffel, pinocchio_model, rel_err
from oracles_numpy import christoffel_closed_form
from safecobot.errors import InputShapeError, NonFiniteError


def test_christoffel_matches_pinocchio_route(model, rng):
    pm, pd = pinocchio_model(model)
    q = random_state(model, rng)[0]
    G = sc.dynamics.christoffel(model, q)
    assert rel_err(G, pin_christoffel(pm, pd, q)) < 1e-10
    np.testing.assert_array_equal(G, G.transpose(0, 2, 1))  # c_ij^k = c_ji^k


@pytest.mark.parametrize("name", ["iiwa14", "iiwa7-media-flange-tool", "random5", "random13"])
def test_christoffel_matches_finite_differences_and_closed_form(name, rng):
    from models import MODELS

    m = MODELS[name]
    q = random_state(m, rng)[0]
    G = sc.dynamics.christoffel(m, q)
    fd = fd_christoffel(lambda qq: sc.dynamics.mass_matrix(m, qq), q)
    assert rel_err(G, fd) < 1e-7  # central differences: O(h^2) + rounding / h
    assert rel_err(G, christoffel_closed_form(m, q)) < 1e-12


def test_coriolis_is_the_christoffel_contraction(model, rng):
    q, qd, _, _ = random_state(model, rng)
    G = sc.dynamics.christoffel(model, q)
    C = sc.dynamics.coriolis_matrix(model, q, qd)
    assert rel_err(C, np.einsum("kij,i->kj", G, qd)) < 1e-12


def test_coriolis_torque_matches_pinocchio_and_skew_property(model, rng):
    pm, pd = pinocchio_model(model)
    q, qd, _, _ = random_state(model, rng)
    C = sc.dynamics.coriolis_matrix(model, q, qd)
    Md = sc.dynamics.mass_matrix_derivative(model, q, qd)
    bias = pin.rnea(pm, pd, q, qd, np.zeros(model.n)) - pin.computeGeneralizedGravity(pm, pd, q)
    assert rel_err(C @ qd, bias) < 1e-10
    S = Md - 2 * C
    assert np.abs(S + S.T).max() < 1e-10 * max(1.0, np.abs(Md).max())


def test_mass_matrix_derivative_matches_pinocchio_and_finite_differences(model, rng):
    pm, pd = pinocchio_model(model)
    q, qd, _, _ = random_state(model, rng)
    Md = sc.dynamics.mass_matrix_derivative(model, q, qd)
    pin.computeCoriolisMatrix(pm, pd, q, qd)
    assert rel_err(Md, pd.C + pd.C.T) < 1e-10
    h = 1e-6
    fd = (sc.dynamics.mass_matrix(model, q + h * qd) - sc.dynamics.mass_matrix(model, q - h * qd)) / (2 * h)
    assert rel_err(Md, fd) < 1e-6
    np.testing.assert_array_equal(Md, Md.T)


def test_not_the_gda_coriolis_matrix(rng):
    """C differs from the GDA/KST 'B' (column min(j, m) gets the whole pair) yet gives the same C qd."""
    m = sc.robots.iiwa14()
    q, qd, _, _ = random_state(m, rng)
    G = sc.dynamics.christoffel(m, q)
    n = m.n
    B = np.zeros((n, n))
    for j in range(n):
        for mm in range(n):
            if j == mm:
                B[:, j] += G[:, j, j] * qd[j]
            elif j < mm:
                B[:, j] += 2 * G[:, j, mm] * qd[mm]
    C = sc.dynamics.coriolis_matrix(m, q, qd)
    np.testing.assert_allclose(B @ qd, C @ qd, atol=1e-12)
    Md = sc.dynamics.mass_matrix_derivative(m, q, qd)
    assert np.abs((Md - 2 * B) + (Md - 2 * B).T).max() > 1e-3  # B lacks the skew property


def test_bad_input():
    m = sc.robots.iiwa14()
    with pytest.raises(InputShapeError, match="qd"):
        sc.dynamics.coriolis_matrix(m, np.zeros(7), np.zeros(6))
    with pytest.raises(NonFiniteError, match="qd"):
        sc.dynamics.mass_matrix_derivative(m, np.zeros(7), [np.inf] * 7)
    with pytest.raises(NonFiniteError, match="q"):
        sc.dynamics.christoffel(m, [np.nan] * 7)
    with pytest.raises(InputShapeError, match="out"):
        sc.dynamics.christoffel(m, np.zeros(7), out=np.empty((7, 7)))
