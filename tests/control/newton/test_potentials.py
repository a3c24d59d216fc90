import numpy as np
import pytest

from safecobot.control.newton import PotentialParams, attraction, repulsion, repulsion_scalar
from safecobot.errors import ConfigurationError, InputShapeError, NonFiniteError


def _fd_grad(f, x, h=1e-6):
    return np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(len(x))])


@pytest.mark.parametrize("dim", [2, 3])
def test_attraction_derivatives_match_finite_differences(dim):
    rng = np.random.default_rng(dim)
    x, goal = rng.normal(size=dim), rng.normal(size=dim)
    u, g, H = attraction(x, goal, 1.7)
    assert u == pytest.approx(0.5 * 1.7 * np.sum((x - goal) ** 2))
    np.testing.assert_allclose(g, _fd_grad(lambda y: attraction(y, goal, 1.7)[0], x), atol=1e-7)
    Hfd = np.stack([_fd_grad(lambda y, k=k: attraction(y, goal, 1.7)[1][k], x) for k in range(dim)])
    np.testing.assert_allclose(H, Hfd, atol=1e-6)


@pytest.mark.parametrize("dim", [2, 3])
def test_repulsion_derivatives_match_finite_differences(dim):
    rng = np.random.default_rng(10 + dim)
    c = rng.normal(size=dim)
    x = c + 0.15 * rng.normal(size=dim) / np.sqrt(dim)
    radius = 0.5 * np.linalg.norm(x - c)
    args = (c, radius, 1e-3, 0.005, np.linalg.norm(x - c))  # rho1 > rho: inside the influence zone
    u, g, H = repulsion(x, *args)
    assert u > 0
    np.testing.assert_allclose(g, _fd_grad(lambda y: repulsion(y, *args)[0], x, 1e-7), rtol=1e-5)
    Hfd = np.stack([_fd_grad(lambda y, k=k: repulsion(y, *args)[1][k], x, 1e-7) for k in range(dim)])
    np.testing.assert_allclose(H, Hfd, rtol=1e-4, atol=1e-6 * np.abs(H).max())


def test_repulsion_zero_outside_and_error_inside():
    assert repulsion_scalar(0.2, 1.0, 0.01, 0.1) == (0.0, 0.0, 0.0)
    u, d1, d2 = repulsion_scalar(0.1, 1.0, 0.01, 0.1)
    assert u == pytest.approx(0.0) and d1 < 0 < d2
    with pytest.raises(NonFiniteError):
        repulsion_scalar(0.005, 1.0, 0.01, 0.1)
    with pytest.raises(InputShapeError):
        attraction(np.zeros(4), np.zeros(4), 1.0)


def test_bad_params_are_configuration_errors():
    with pytest.raises(ConfigurationError, match="rho0 < rho1"):
        PotentialParams(rho0=0.2, rho1=0.1)
    with pytest.raises(ConfigurationError, match="k_att must be finite"):
        PotentialParams(k_att=np.nan)
    with pytest.raises(ConfigurationError, match="k_rep must be a number, got str"):
        PotentialParams(k_rep="0.01")
    with pytest.raises(ConfigurationError, match="must be >= 0"):
        PotentialParams(lambda_max=-1.0)
