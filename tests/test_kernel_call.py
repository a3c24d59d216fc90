"""The one calling convention: Kernel entry points, the status table and its mapping to typed errors."""

import numpy as np
import pytest
from numba import njit

from safecobot import errors
from safecobot._kernel_call import (
    ERROR_OF_STATUS,
    OUT1,
    OUTCOMES,
    VEC,
    Kernel,
    Status,
    error_for_status,
    joint_shapes,
    raise_for_status,
)


@njit(cache=False)
def _scaled(x, factor, out):
    for i in range(x.shape[0]):
        v = x[i] * factor
        if not np.isfinite(v):
            return 1
        out[i] = v
    return 0


def test_kernel_compiles_once_and_then_calls_the_bare_entry_point():
    from numba import types

    k = Kernel(_scaled, VEC, types.float64, OUT1)
    assert "not compiled" in repr(k)
    out = np.empty(3)
    assert k.entry(np.arange(3.0), 2.0, out) == 0
    np.testing.assert_array_equal(out, [0.0, 2.0, 4.0])
    first = k.entry
    assert "not compiled" not in repr(k)
    assert k.entry(np.arange(6.0)[::2], 0.5, out) == 0  # any stride for a VEC argument
    np.testing.assert_array_equal(out, [0.0, 1.0, 2.0])
    assert k.entry is first  # no recompilation, no wrapper in between
    assert type(first).__name__ != "method"


def test_every_status_maps_to_one_typed_error_that_is_also_a_builtin():
    assert set(ERROR_OF_STATUS) == set(Status) - OUTCOMES
    for status, cls in ERROR_OF_STATUS.items():
        err = error_for_status(status)
        assert isinstance(err, cls) and isinstance(err, errors.SafecobotError)
        assert isinstance(err, (ValueError, TypeError, RuntimeError)), status
        assert str(err), status


def test_status_values_are_fixed():
    # compiled kernels carry these numbers: renumbering would silently change their meaning
    assert [int(s) for s in Status] == list(range(13))
    assert Status.NONFINITE == 1 and Status.SHAPE == 3 and Status.NEGATIVE == 4


def test_shape_error_names_the_argument_and_the_model():
    q, qd = np.zeros(7), np.zeros(6)
    with pytest.raises(errors.InputShapeError, match=r"qd must have shape \(7,\) for this 7-joint model, got \(6,\)"):
        raise_for_status(Status.SHAPE, {"q": q, "qd": qd}, shapes=joint_shapes(7, "q", "qd"))
    with pytest.raises(errors.InputShapeError, match=r"inconsistent or empty shapes: P \(2, 3\), R \(3,\)"):
        raise_for_status(Status.SHAPE, {"P": np.zeros((2, 3)), "R": np.zeros(3)})
    with pytest.raises(errors.InputShapeError, match=r"P must have shape \(any, 3\)"):
        raise_for_status(Status.SHAPE, {"P": np.zeros((2, 4))}, shapes={"P": (None, 3)})


def test_nonfinite_error_names_the_argument_and_its_indices():
    with pytest.raises(errors.NonFiniteError, match=r"qd holds NaN or infinity at flat indices \[2\]"):
        raise_for_status(Status.NONFINITE, {"q": np.zeros(3), "qd": np.array([0.0, 1.0, np.inf])})
    with pytest.raises(errors.NonFiniteError, match=r"P holds values beyond ±1e\+50"):
        raise_for_status(Status.NONFINITE, {"P": np.array([1e60, 0.0])}, coord_limit=1e50)
    with pytest.raises(errors.NonFiniteError, match="overflow"):
        raise_for_status(Status.NONFINITE, {"q": np.zeros(3)})


def test_negative_error_names_the_argument_and_is_an_input_value_error():
    with pytest.raises(errors.InputValueError, match=r"RB must be >= 0, got \[0.1, -0.2\]"):
        raise_for_status(Status.NEGATIVE, {"PA": -np.ones(3), "RB": np.array([0.1, -0.2])}, nonnegative=("RA", "RB"))


def test_detail_explains_what_the_arguments_cannot():
    with pytest.raises(errors.SingularityError, match="not numerically positive definite"):
        raise_for_status(
            Status.SINGULAR, {"q": np.zeros(7)}, detail="the mass matrix is not numerically positive definite"
        )
    err = error_for_status(Status.EMPTY_SET, detail="empty at grid point 4")
    assert isinstance(err, errors.InfeasiblePathError) and "grid point 4" in str(err)


def test_outcomes_raise_nothing_and_cannot_be_turned_into_errors():
    for outcome in OUTCOMES:
        raise_for_status(outcome, {"q": np.full(3, np.nan)})
        with pytest.raises(ValueError, match="outcome, not an error"):
            error_for_status(outcome)
    with pytest.raises(ValueError):
        error_for_status(99)


def test_a_domain_may_raise_a_subclass_of_the_status_error_but_not_another_class():
    err = error_for_status(Status.NEGATIVE, detail="ranges_m holds a negative range", cls=errors.ScanValueError)
    assert type(err) is errors.ScanValueError and isinstance(err, errors.InputValueError)
    with pytest.raises(TypeError, match="ConfigurationError is not a InputValueError"):
        error_for_status(Status.NEGATIVE, cls=errors.ConfigurationError)
