import numpy as np
import pytest

from safecobot.control.newton import (
    MomentumState,
    NewtonStepper,
    PlanarPotential,
    damping_factor,
    gradient_step,
    momentum_step,
    newton_direction,
    planar_world,
)
from safecobot.errors import InputShapeError, InputValueError, NonFiniteError


def _ref_direction(H, g, eps, lam_max):
    w, V = np.linalg.eigh(H)
    smin = np.min(np.abs(w))
    lam = lam_max * (1 - (smin / eps) ** 2) if smin < eps else 0.0
    return V @ ((V.T @ g) / (np.abs(w) + lam)), lam


def test_damping_from_smallest_singular_value():
    assert damping_factor(0.0, 0.1, 0.5) == pytest.approx(0.5)
    assert damping_factor(0.05, 0.1, 0.5) == pytest.approx(0.5 * 0.75)
    assert damping_factor(0.2, 0.1, 0.5) == 0.0
    with pytest.raises(InputValueError, match="sigma_min >= 0"):
        damping_factor(-1.0, 0.1, 0.5)


def test_newton_direction_matches_reference_and_solve_for_psd_h():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(15, 15))
    H = A @ A.T + 0.01 * np.eye(15)
    g = rng.normal(size=15)
    s, lam = newton_direction(H, g, 2.0, 1.0)
    np.testing.assert_allclose(s, np.linalg.solve(H + lam * np.eye(15), g), rtol=1e-8)
    Hi = A + A.T  # indefinite: still matches the reference and is a descent direction
    s, lam = newton_direction(Hi, g, 2.0, 1.0)
    s_ref, lam_ref = _ref_direction(Hi, g, 2.0, 1.0)
    np.testing.assert_allclose(s, s_ref, rtol=1e-8)
    assert lam == pytest.approx(lam_ref) and s @ g > 0


def test_newton_stepper_matches_composed_step():
    w = planar_world(2)
    pot = PlanarPotential(w)
    ev = pot.evaluate(w.q0)
    s, _ = newton_direction(ev.H, ev.g, pot.params.eps, pot.params.lambda_max)
    st = NewtonStepper(pot)
    np.testing.assert_allclose(st.step(w.q0, 0.3), w.q0 - 0.3 * s, rtol=1e-10, atol=1e-12)
    q1 = st.step(w.q0, 0.05, normalize=True)
    assert np.linalg.norm(q1 - w.q0) == pytest.approx(0.05)
    out = np.empty(w.n)
    assert st.step(list(w.q0), 0.3, out=out) is out  # a list is converted, out is filled
    np.testing.assert_allclose(out, w.q0 - 0.3 * s, rtol=1e-10, atol=1e-12)


def test_newton_stepper_rejects_bad_input():
    w = planar_world(2)
    st = NewtonStepper(PlanarPotential(w))
    with pytest.raises(InputShapeError, match=r"q must have shape \(15,\)"):
        st.step(w.q0[:3], 0.1)
    with pytest.raises(InputShapeError, match="out must be"):
        st.step(w.q0, 0.1, out=np.empty(3))
    q = w.q0.copy()
    q[4] = np.nan
    with pytest.raises(NonFiniteError, match=r"q holds NaN or infinity at flat indices \[4\]"):
        st.step(q, 0.1)
    with pytest.raises(NonFiniteError, match="alpha holds NaN"):
        st.step(w.q0, np.inf)
    with pytest.raises(InputValueError, match="eps > 0"):
        newton_direction(np.eye(2), np.ones(2), 0.0, 1.0)


def test_gradient_and_momentum_steps():
    q, g = np.ones(3), np.array([3.0, 0.0, 4.0])
    np.testing.assert_allclose(gradient_step(q, g, 0.1), q - 0.1 * g)
    np.testing.assert_allclose(gradient_step(q, g, 0.5, normalize=True), q - 0.1 * g)
    st, q1 = momentum_step(MomentumState(np.zeros(3)), q, g, 0.1, 0.9)
    st, q2 = momentum_step(st, q1, g, 0.1, 0.9)
    np.testing.assert_allclose(q2 - q1, -0.1 * g * 1.9)
