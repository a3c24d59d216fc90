"""Path-projected dynamics (eqs. 5.37, 5.50) against direct RNEA along the path."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputShapeError, InputTypeError, NonFiniteError
from safecobot.planning import path_dynamics


def _payload(model):
    return model.with_payload(4.5, [0.01, -0.02, 0.07], np.diag([0.03, 0.025, 0.02]))


@pytest.mark.parametrize("name", ["iiwa14", "iiwa7-media-flange-tool", "planar6", "random5", "random13"])
def test_matches_inverse_dynamics(name, rng):
    from models import MODELS

    model = _payload(MODELS[name])
    n, N = model.n, 6
    q = rng.uniform(-1.5, 1.5, (N, n))
    qs = rng.uniform(-1, 1, (N, n))
    qss = rng.uniform(-1, 1, (N, n))
    m, c, d = path_dynamics(model, q, qs, qss)
    for i in range(N):
        for sd, sdd in ((0.0, 0.0), (0.8, -0.4), (1.7, 2.1)):
            tau = sc.dynamics.inverse_dynamics(model, q[i], qs[i] * sd, qs[i] * sdd + qss[i] * sd * sd)
            np.testing.assert_allclose(m[i] * sdd + c[i] * sd * sd + d[i], tau, rtol=1e-10, atol=1e-10)


def test_terms_from_mass_matrix_and_christoffel(rng):
    model = _payload(sc.robots.iiwa14())
    q, qs, qss = (rng.uniform(-1, 1, (3, 7)) for _ in range(3))
    m, c, d = path_dynamics(model, q, qs, qss)
    for i in range(3):
        M = sc.dynamics.mass_matrix(model, q[i])
        G = sc.dynamics.christoffel(model, q[i])
        np.testing.assert_allclose(m[i], M @ qs[i], atol=1e-12)
        np.testing.assert_allclose(c[i], M @ qss[i] + np.einsum("kij,i,j->k", G, qs[i], qs[i]), atol=1e-10)
        np.testing.assert_allclose(d[i], sc.dynamics.gravity_torques(model, q[i]), atol=1e-12)


def test_payload_changes_coefficients(rng):
    base = sc.robots.iiwa14()
    q, qs, qss = (rng.uniform(-1, 1, (4, 7)) for _ in range(3))
    a = path_dynamics(base, q, qs, qss)
    b = path_dynamics(_payload(base), q, qs, qss)
    assert np.abs(b.d - a.d).max() > 1.0  # 4.5 kg at the flange is felt by gravity
    assert np.abs(b.m - a.m).max() > 1e-2


def test_out_buffers():
    model = sc.robots.iiwa7()
    q = np.zeros((5, 7))
    out = (np.empty((5, 7)), np.empty((5, 7)), np.empty((5, 7)))
    res = path_dynamics(model, q, q + 0.1, q, out=out)
    assert res.m is out[0] and res.d is out[2]


def test_bad_input():
    model = sc.robots.iiwa7()
    q = np.zeros((5, 7))
    with pytest.raises(InputShapeError):
        path_dynamics(model, np.zeros((5, 6)), q, q)
    with pytest.raises(InputShapeError):
        path_dynamics(model, q, np.zeros((4, 7)), q)
    with pytest.raises(InputTypeError):
        path_dynamics(model, "abc", q, q)
    bad = q.copy()
    bad[2, 3] = np.nan
    with pytest.raises(NonFiniteError):
        path_dynamics(model, q, bad, q)
