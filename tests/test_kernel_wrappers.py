"""The calling convention as the kinematics and dynamics wrappers apply it (safecobot._kernel_call).

Every wrapper passes float64 arrays of the right ndim straight to its kernel's entry point and
converts anything else first; lengths are the kernel's check. So each public function must give
the same result for any memory layout of its vector arguments (strided, read-only, Fortran order,
lists, integers), fill a valid ``out=`` in place, and refuse an ``out`` it cannot write safely.
"""

import numpy as np
import pytest

import safecobot as sc
from safecobot.dynamics import _mass_kernels as K
from safecobot.errors import InputShapeError, NonFiniteError

M = sc.robots.iiwa14()
N = M.n
_Q = np.array([0.0, 1.0, 0.0, -1.0, 2.0, 1.0, -2.0])  # small integers: the int64 layout is the same input
_QD = np.array([1.0, -1.0, 0.0, 2.0, 0.0, 1.0, 1.0])
_QDD = np.array([0.0, 2.0, -1.0, 1.0, 0.0, 0.0, 3.0])
_TAU = np.array([10.0, -20.0, 5.0, 3.0, 0.0, 1.0, 0.0])

dyn, kin = sc.dynamics, sc.kinematics
WRAPPERS = {
    "link_frames": (kin.link_frames, [_Q], (N, 4, 4)),
    "tcp_pose": (kin.tcp_pose, [_Q], (4, 4)),
    "capsule_table": (kin.capsule_table, [_Q], (len(M.capsules), 7)),
    "jacobian": (kin.jacobian, [_Q], (6, N)),
    "mass_matrix": (dyn.mass_matrix, [_Q], (N, N)),
    "mass_matrix crba": (lambda m, q, out=None: dyn.mass_matrix(m, q, "crba", out=out), [_Q], (N, N)),
    "christoffel": (dyn.christoffel, [_Q], (N, N, N)),
    "coriolis_matrix": (dyn.coriolis_matrix, [_Q, _QD], (N, N)),
    "mass_matrix_derivative": (dyn.mass_matrix_derivative, [_Q, _QD], (N, N)),
    "inverse_dynamics": (dyn.inverse_dynamics, [_Q, _QD, _QDD], (N,)),
    "gravity_torques": (dyn.gravity_torques, [_Q], (N,)),
    "forward_dynamics": (dyn.forward_dynamics, [_Q, _QD, _TAU], (N,)),
}


def _layouts(x: np.ndarray) -> list:
    wide = np.zeros((x.size, 2))
    wide[:, 0] = x
    readonly = x.copy()
    readonly.flags.writeable = False
    return [wide[:, 0], readonly, x[::-1][::-1], x.tolist(), x.astype(np.int64), x.astype(np.float32)]


@pytest.mark.parametrize("name", list(WRAPPERS))
def test_every_layout_of_every_vector_gives_the_same_result(name):
    fn, args, shape = WRAPPERS[name]
    ref = fn(M, *args)
    assert ref.shape == shape and np.isfinite(ref).all()
    for k in range(len(args)):
        for variant in _layouts(args[k]):
            np.testing.assert_array_equal(fn(M, *args[:k], variant, *args[k + 1 :]), ref)


@pytest.mark.parametrize("name", list(WRAPPERS))
def test_out_is_filled_in_place_and_unsafe_buffers_are_refused(name):
    fn, args, shape = WRAPPERS[name]
    out = np.full(shape, np.nan)
    assert fn(M, *args, out=out) is out
    np.testing.assert_array_equal(out, fn(M, *args))
    readonly = np.zeros(shape)
    readonly.flags.writeable = False
    strided = np.zeros((*shape[:-1], 2 * shape[-1]))[..., ::2]
    for bad in (np.zeros(shape, np.float32), strided, readonly, [0.0] * shape[0]):
        with pytest.raises(InputShapeError, match="out must be a writeable C-contiguous float64 array"):
            fn(M, *args, out=bad)
    assert not readonly.any()  # nothing was written
    wrong = np.zeros((*shape[:-1], shape[-1] + 1))
    with pytest.raises(InputShapeError, match=r"out must have shape"):
        fn(M, *args, out=wrong)


@pytest.mark.parametrize("name", list(WRAPPERS))
def test_wrong_lengths_and_non_finite_values_name_the_argument(name):
    fn, args, _ = WRAPPERS[name]
    names = {1: ["q"], 2: ["q", "qd"], 3: ["q", "qd", "qdd" if name == "inverse_dynamics" else "tau"]}[len(args)]
    for k, arg in enumerate(names):
        short = [a[:-1] if i == k else a for i, a in enumerate(args)]
        with pytest.raises(InputShapeError, match=rf"{arg} must have shape \(7,\) for this 7-joint model, got \(6,\)"):
            fn(M, *short)
        bad = [a.copy() for a in args]
        bad[k][3] = np.nan
        with pytest.raises(NonFiniteError, match=rf"^{arg} holds NaN or infinity at flat indices \[3\]"):
            fn(M, *bad)


def test_wrapper_equals_the_kernel_called_through_its_dispatcher():
    q = np.linspace(-1.0, 1.0, 21)[::3]
    out = np.empty((7, 7))
    assert K.mass_matrix_gdahj_kernel(M.packed, np.ascontiguousarray(q), out) == 0
    np.testing.assert_array_equal(sc.dynamics.mass_matrix(M, q), out)


def test_every_kernel_helper_other_packages_use_is_declared_internal_api():
    """Kernels of other packages import robots/kinematics/dynamics/geometry helpers only from ``__all__``."""
    import ast
    import importlib
    from pathlib import Path

    root = Path(sc.__file__).parent
    used: dict[str, set[str]] = {}
    for path in root.rglob("*.py"):
        package = path.relative_to(root).parts[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level and node.module:
                parts = node.module.split(".")
                lowest = parts[0] in ("robots", "kinematics", "dynamics", "geometry")
                if len(parts) == 2 and lowest and parts[0] != package and "kernel" in parts[1]:
                    used.setdefault(".".join(parts), set()).update(a.name for a in node.names)
    assert "kinematics._kernels" in used and "geometry._capsule_kernels" in used
    for module, names in used.items():
        declared = set(importlib.import_module(f"safecobot.{module}").__all__)
        assert names <= declared, (module, sorted(names - declared))
