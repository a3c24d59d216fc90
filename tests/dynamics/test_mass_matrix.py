"""Mass matrix: GDAHJ and CRBA against Pinocchio, the Lagrangian definition and a numpy GDAHJ."""

from typing import ClassVar

import numpy as np
import pytest

import safecobot as sc
from models import random_state
from oracles import pin_mass_matrix, pinocchio_model, rel_err
from oracles_numpy import mass_matrix_gdahj, mass_matrix_lagrangian
from safecobot.errors import InputShapeError, InputValueError, NonFiniteError


@pytest.mark.parametrize("method", ["gdahj", "crba"])
def test_agrees_with_pinocchio_to_1e_10(model, rng, method):
    pm, pd = pinocchio_model(model)
    for _ in range(3):
        q = random_state(model, rng)[0]
        M = sc.dynamics.mass_matrix(model, q, method=method)
        assert rel_err(M, pin_mass_matrix(pm, pd, q)) < 1e-10


def test_gdahj_kernel_matches_its_numpy_reference(model, rng):
    q = random_state(model, rng)[0]
    M = sc.dynamics.mass_matrix(model, q)
    assert rel_err(M, mass_matrix_gdahj(model, q)) < 1e-12
    assert rel_err(M, mass_matrix_lagrangian(model, q)) < 1e-10


def test_symmetric_positive_definite(model, rng):
    q = random_state(model, rng)[0]
    M = sc.dynamics.mass_matrix(model, q)
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M)[0] > 0


def test_kinetic_energy_matches_link_sum(rng):
    m = sc.robots.iiwa14()
    q, qd, _, _ = random_state(m, rng)
    from oracles_numpy import com_jacobians

    ke = 0.0
    for l, (Jv, Jw, R) in enumerate(com_jacobians(m, q)):
        v, w = Jv @ qd, Jw @ qd
        ke += 0.5 * m.mass[l] * v @ v + 0.5 * w @ (R @ m.inertia[l] @ R.T) @ w
    assert 0.5 * qd @ sc.dynamics.mass_matrix(m, q) @ qd == pytest.approx(ke, rel=1e-12)


def test_out_buffer_is_filled_and_returned():
    m = sc.robots.iiwa7()
    out = np.full((7, 7), np.nan)
    assert sc.dynamics.mass_matrix(m, np.zeros(7), out=out) is out
    assert np.isfinite(out).all()


def test_bad_input():
    m = sc.robots.iiwa14()
    with pytest.raises(InputShapeError, match=r"shape \(7,\)"):
        sc.dynamics.mass_matrix(m, np.zeros(5))
    with pytest.raises(NonFiniteError):
        sc.dynamics.mass_matrix(m, [0, 0, np.nan, 0, 0, 0, 0], method="crba")
    with pytest.raises(InputValueError, match=r"method must be one of \['crba', 'gdahj'\], got 'aba'"):
        sc.dynamics.mass_matrix(m, np.zeros(7), method="aba")
    with pytest.raises(InputShapeError, match="out"):
        sc.dynamics.mass_matrix(m, np.zeros(7), out=np.empty((7, 6)))


class _Counted:
    """A number that counts the multiplications and additions done with it."""

    ops: ClassVar[dict[str, int]] = {"mul": 0, "add": 0}

    def __init__(self, v=1.0):
        self.v = v

    def __mul__(self, other):
        _Counted.ops["mul"] += 1
        return _Counted(self.v * other.v)

    def __add__(self, other):
        _Counted.ops["add"] += 1
        return _Counted(self.v + other.v)


@pytest.mark.parametrize("n", [1, 7, 30])
def test_gdahj_quadratic_part_costs_exactly_3n2_mul_and_2_5n2_add(n):
    from safecobot.dynamics._mass_kernels import gdahj_fill

    W = np.empty((12, n), dtype=object)
    for idx in np.ndindex(W.shape):
        W[idx] = _Counted()
    M = np.empty((n, n), dtype=object)
    _Counted.ops.update(mul=0, add=0)
    gdahj_fill.py_func(W, M)
    assert _Counted.ops == {"mul": 3 * n * n + 3 * n, "add": int(2.5 * n * n + 2.5 * n)}


def test_crba_kernel_matches_the_lagrangian_definition(model, rng):
    q = random_state(model, rng)[0]
    assert rel_err(sc.dynamics.mass_matrix(model, q, method="crba"), mass_matrix_lagrangian(model, q)) < 1e-10
