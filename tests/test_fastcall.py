"""The fast entry-point calls give the dispatcher's results, for strided and read-only inputs too."""

import numpy as np

import safecobot as sc
from safecobot.dynamics import _mass_kernels as K


def test_fast_path_equals_dispatcher_for_unusual_layouts():
    m = sc.robots.iiwa14()
    base = np.linspace(-1.0, 1.0, 21)
    for q in (base[::3].copy(), base[::3], np.asarray(m.q_max) * 0.5):  # contiguous, strided, read-only
        out = np.empty((7, 7))
        assert K.mass_matrix_gdahj_kernel(m.packed, np.ascontiguousarray(q), out) == 0
        np.testing.assert_array_equal(sc.dynamics.mass_matrix(m, q), out)


def test_integer_and_list_inputs_are_converted():
    m = sc.robots.iiwa14()
    np.testing.assert_array_equal(
        sc.dynamics.gravity_torques(m, [0, 1, 0, -1, 0, 1, 0]),
        sc.dynamics.gravity_torques(m, np.array([0, 1, 0, -1, 0, 1, 0], dtype=float)),
    )
    np.testing.assert_array_equal(
        sc.kinematics.tcp_pose(m, np.zeros(7, dtype=np.int32)), sc.kinematics.tcp_pose(m, np.zeros(7))
    )
