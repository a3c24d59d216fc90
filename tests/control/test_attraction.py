"""Eqs. 3.29-3.32 and the anti-windup quasi-integral of Alg. 3.3."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from safecobot.control import attraction as A
from safecobot.errors import ConfigurationError


def thesis_beta(d_min, d0, d_cr):  # eq. 3.32 (0 inside d_cr: our fix of the even expression)
    if d_min <= d_cr:
        return 0.0
    return 2.0 / (1.0 + math.exp(-(((d_min - d_cr) / d0) ** 2))) - 1.0


def test_beta_eq_3_32():
    d0, d_cr = 0.15, 0.05
    grid = np.concatenate([np.linspace(-0.1, 1.5, 1601), [d_cr, d_cr + 1e-12, d_cr + d0]])
    # the thesis form 2/(1+e)-1 loses digits by cancellation where beta is small: compare absolutely
    np.testing.assert_allclose(
        A.attraction_scale(grid, d0, d_cr), [thesis_beta(d, d0, d_cr) for d in grid], rtol=1e-14, atol=1e-15
    )
    # where it matters, relative accuracy against the thesis form in 50-digit arithmetic (mpmath, with sympy)
    mp.mp.dps = 50
    small = np.linspace(d_cr + 1e-6, d_cr + 1e-2, 50)
    exact = [float(2 / (1 + mp.exp(-(((mp.mpf(d) - mp.mpf(d_cr)) / mp.mpf(d0)) ** 2))) - 1) for d in small]
    np.testing.assert_allclose(A.attraction_scale(small, d0, d_cr), exact, rtol=1e-14, atol=0)
    assert A.attraction_scale(d_cr + d0, d0, d_cr) == pytest.approx(2 / (1 + math.exp(-1)) - 1)
    assert A.attraction_scale(np.inf, d0, d_cr) == 1.0
    assert A.attraction_scale(d_cr - 0.01, d0, d_cr) == 0.0  # the thesis formula would give 0.0044 here
    b = A.attraction_scale(np.linspace(d_cr, 2.0, 500), d0, d_cr)
    assert np.all(np.diff(b) >= 0) and b[0] == 0.0 and b[-1] <= 1.0 and b[50] < 1.0


def test_proportional_and_attraction_velocity_eqs_3_29_to_3_31():
    p_e, p_g = np.array([0.5, 0.1, 0.6]), np.array([0.45, 0.2, 0.6])
    e = p_e - p_g  # (3.29)
    np.testing.assert_allclose(A.proportional_term(e, 4.0), -4.0 * e)  # (3.31)
    psi_i = np.array([0.01, -0.02, 0.0])
    np.testing.assert_allclose(A.attraction_velocity(e, psi_i, 0.3, 4.0), 0.3 * (-4.0 * e + psi_i))  # (3.30)


def test_integral_gate_is_alg_3_3_condition():
    assert A.integral_gate(0.5, 0.2, 0.05)  # d_min - d_cr > d0: accumulate
    assert not A.integral_gate(0.25, 0.2, 0.05)  # on the boundary: hold
    assert not A.integral_gate(0.1, 0.2, 0.05)


def test_quasi_integral_euler_hold_and_bound():
    I = A.QuasiIntegral(ki=4.0, limit=0.3)
    e = np.array([0.01, -0.02, 0.005])
    for _ in range(10):
        I.step(e, 0.001, accumulate=True)
    np.testing.assert_allclose(I.value, -4.0 * 0.001 * 10 * e, rtol=1e-13)
    held = I.value.copy()
    for _ in range(1000):  # human in the zone: no accumulation at all (anti-windup)
        I.step(e * 100, 0.001, accumulate=False)
    np.testing.assert_array_equal(I.value, held)
    for _ in range(100000):  # a large persistent error saturates at the bound, in the error's direction
        I.step(e, 0.001, accumulate=True)
    assert np.linalg.norm(I.value) == pytest.approx(0.3)
    np.testing.assert_allclose(I.value / 0.3, -e / np.linalg.norm(e), atol=1e-6)


def test_quasi_integral_rejects_bad_gains():
    with pytest.raises(ConfigurationError, match="ki >= 0"):
        A.QuasiIntegral(ki=-1.0)
    with pytest.raises(ConfigurationError, match=r"limit=-0\.1"):
        A.QuasiIntegral(ki=1.0, limit=-0.1)
