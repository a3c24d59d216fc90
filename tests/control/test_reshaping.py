"""Alg. 3.2 (repulsion-vector reshaping) and its two-way generalisation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safecobot.control import AvoidanceConfig, Reshaping, max_step_change, reshaping_gamma
from safecobot.errors import ConfigurationError


def test_gamma_is_alg_3_2_for_a_switch_on():
    tau = AvoidanceConfig().tau
    t = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(reshaping_gamma(t, tau), 1 - np.exp(-t / tau), rtol=0, atol=1e-16)
    assert reshaping_gamma(0.0, tau) == 0.0
    assert reshaping_gamma(tau, tau) == pytest.approx(1 - math.exp(-1))
    assert reshaping_gamma(5 * tau, tau) > 0.993
    assert np.all(np.diff(reshaping_gamma(t, tau)) > 0)  # "increases monotonically from zero"


def test_tau_is_v_max_over_5_a_max():
    cfg = AvoidanceConfig(v_max=0.6, a_max=1.5)
    assert cfg.tau == pytest.approx(0.6 / (5 * 1.5))
    assert AvoidanceConfig().tau == pytest.approx(0.1)


def test_switch_off_fades_out_from_the_current_value():
    t = np.linspace(0, 0.5, 11)
    np.testing.assert_allclose(reshaping_gamma(t, 0.1, gamma0=0.8, target=0.0), 0.8 * np.exp(-t / 0.1))


def test_max_step_change_bounds_every_cycle():
    dt, tau = 0.001, 0.1
    g = reshaping_gamma(np.arange(0, 2000) * dt, tau)
    assert np.max(np.diff(g)) == pytest.approx(max_step_change(dt, tau), rel=1e-12)
    assert max_step_change(dt, tau) == pytest.approx(1 - math.exp(-dt / tau))


def test_reshaping_state_follows_the_algorithm_cycle_by_cycle():
    dt, tau = 0.001, 0.05
    r = Reshaping(tau=tau, active=True)  # a fresh activation
    gs = [r.step(True, dt) for _ in range(100)]
    np.testing.assert_allclose(gs, 1 - np.exp(-np.arange(100) * dt / tau), atol=1e-15)  # t = now - t0 from 0
    g_before = gs[-1]
    off = [r.step(False, dt) for _ in range(100)]  # switch: t0 = now, fade from the current gamma
    assert off[0] == g_before
    np.testing.assert_allclose(off, g_before * np.exp(-np.arange(100) * dt / tau), atol=1e-15)
    on = r.step(True, dt)  # switching back on continues from the faded value, no jump
    assert on == off[-1]
    steps = np.abs(np.diff(gs + off + [on]))
    assert steps.max() <= max_step_change(dt, tau) + 1e-15


def test_reshaping_rejects_bad_tau():
    with pytest.raises(ConfigurationError, match="tau must be finite and > 0"):
        Reshaping(tau=0.0)
    with pytest.raises(ConfigurationError, match="tau must be finite and > 0"):
        Reshaping(tau=float("nan"))
