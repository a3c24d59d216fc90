"""RobotModel: construction, validation of bad input, immutability, packing, payloads, limits."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InertiaError, InputShapeError, InputTypeError, JointLimitError, ModelError, NonFiniteError
from safecobot.robots import _layout as L


def _dh(n=3):
    return dict(
        alpha=np.zeros(n),
        a=np.full(n, 0.2),
        d=np.zeros(n),
        mass=np.ones(n),
        com=np.tile([0.1, 0.0, 0.0], (n, 1)),
        inertia=np.tile(np.diag([0.01, 0.02, 0.02]), (n, 1, 1)),
    )


def test_from_dh_builds_a_valid_model():
    m = sc.robots.RobotModel.from_dh(**_dh(4))
    assert m.n == 4
    assert m.packed.shape == (4, L.COLS)
    assert m.tcp_offset.shape == (4, 4)
    assert all(1 <= c.link <= 4 for c in m.capsules)


def test_arrays_are_read_only():
    m = sc.robots.iiwa14()
    for arr in (m.alpha, m.mass, m.com, m.inertia, m.q_max, m.tool, m.packed, m.gravity):
        with pytest.raises(ValueError):
            arr[...] = 0.0
    with pytest.raises(AttributeError):
        m.name = "x"


def test_packed_columns_match_fields():
    m = sc.robots.random_chain(6, 3)
    P = m.packed
    np.testing.assert_array_equal(P[:, L.MASS], m.mass)
    np.testing.assert_array_equal(P[:, L.CX : L.CZ + 1], m.com)
    np.testing.assert_allclose(P[:, L.SIGMA], [m.mass[i + 1 :].sum() for i in range(6)])
    for i in range(6):
        I = m.inertia[i]
        # the kernels rebuild I (and from it L_i, eq. 5.14) from the split I = lmin E + Q Q^T
        Q = P[i, L.Q00 : L.Q21 + 1].reshape(3, 2)
        np.testing.assert_allclose(P[i, L.LMIN] * np.eye(3) + Q @ Q.T, I, atol=1e-15)
        c = m.com[i]
        about_origin = I + m.mass[i] * (c @ c * np.eye(3) - np.outer(c, c))
        assert P[i, L.OZZ] == pytest.approx(about_origin[2, 2])


@pytest.mark.parametrize(
    "field, value, error",
    [
        ("a", np.zeros(2), InputShapeError),
        ("com", np.zeros((3, 2)), InputShapeError),
        ("mass", np.array([1.0, 0.0, 1.0]), ModelError),
        ("mass", np.array([1.0, np.nan, 1.0]), NonFiniteError),
        ("d", np.array([0.0, np.inf, 0.0]), NonFiniteError),
        ("inertia", np.tile(np.diag([0.01, 0.01, 0.05]), (3, 1, 1)), InertiaError),  # triangle
        ("inertia", np.tile(np.diag([0.01, -0.01, 0.01]), (3, 1, 1)), InertiaError),  # not PD
        ("inertia", np.tile([[0.01, 0.002, 0], [0, 0.01, 0], [0, 0, 0.01]], (3, 1, 1)), InertiaError),  # asymmetric
    ],
)
def test_from_dh_rejects_bad_data(field, value, error):
    kw = _dh(3)
    kw[field] = value
    with pytest.raises(error):
        sc.robots.RobotModel.from_dh(**kw)


def test_from_dh_rejects_bad_limits_and_tools():
    with pytest.raises(ModelError, match="q_min"):
        sc.robots.RobotModel.from_dh(**_dh(2), q_min=[0.0, 1.0], q_max=[0.0, 2.0])
    with pytest.raises(ModelError, match="qd_max"):
        sc.robots.RobotModel.from_dh(**_dh(2), qd_max=[1.0, -1.0])
    bad_tool = np.eye(4)
    bad_tool[0, 0] = 2.0
    with pytest.raises(ModelError, match="tool"):
        sc.robots.RobotModel.from_dh(**_dh(2), tool=bad_tool)
    with pytest.raises(InputShapeError):
        sc.robots.RobotModel.from_dh(alpha=np.zeros((2, 2)), a=0, d=0, mass=1, com=0, inertia=0)


def test_with_payload_matches_a_merged_rigid_body():
    m = sc.robots.iiwa14(tool=np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1.0]]))
    mp = m.with_payload(2.0, [0.0, 0.0, 0.05], np.diag([0.01, 0.01, 0.005]))
    assert mp.mass[-1] == pytest.approx(m.mass[-1] + 2.0)
    # first mass moment about frame 7 adds up
    np.testing.assert_allclose(mp.mass[-1] * mp.com[-1], m.mass[-1] * m.com[-1] + 2.0 * np.array([0, 0, 0.15]))

    # inertia about the frame-7 origin adds up (parallel axis on both sides)
    def about_origin(mass, c, I):
        return I + mass * (c @ c * np.eye(3) - np.outer(c, c))

    expected = about_origin(m.mass[-1], m.com[-1], m.inertia[-1]) + about_origin(
        2.0, np.array([0, 0, 0.15]), np.diag([0.01, 0.01, 0.005])
    )
    np.testing.assert_allclose(about_origin(mp.mass[-1], mp.com[-1], mp.inertia[-1]), expected, atol=1e-14)
    # gravity torque changes by the payload weight's moment
    q = sc.robots.HOME
    dg = sc.dynamics.gravity_torques(mp, q) - sc.dynamics.gravity_torques(m, q)
    J = sc.kinematics.jacobian(m, q, link=7, point=[0, 0, 0.15])
    np.testing.assert_allclose(dg, J[:3].T @ np.array([0, 0, 2.0 * 9.81]), atol=1e-12)
    assert m.with_payload(0.0, [0, 0, 0], np.eye(3)) is m
    with pytest.raises(ModelError):
        m.with_payload(-1.0, [0, 0, 0], np.eye(3))


def test_with_payload_equals_a_model_built_from_scratch():
    """The fast path (only the last link repacked) gives exactly the model a full construction gives."""
    from dataclasses import replace

    m = sc.robots.iiwa7(tool=np.array([[0, -1, 0, 0.01], [1, 0, 0, 0], [0, 0, 1, 0.12], [0, 0, 0, 1.0]]))
    mp = m.with_payload(3.5, [0.02, -0.01, 0.04], np.array([[0.03, 0.001, 0], [0.001, 0.03, 0], [0, 0, 0.02]]))
    full = replace(mp, mass=mp.mass.copy())  # __post_init__ validates and packs every link again
    np.testing.assert_array_equal(mp.packed, full.packed)
    for name in ("mass", "com", "inertia", "packed"):
        assert not getattr(mp, name).flags.writeable
    assert mp.n == m.n and mp.capsules == m.capsules and mp.packed[:, L.SIGMA][0] == pytest.approx(mp.mass[1:].sum())
    np.testing.assert_array_equal(m.packed, sc.robots.iiwa7(tool=m.tool).packed)  # the original is untouched
    with pytest.raises(InertiaError):
        m.with_payload(1.0, [0, 0, 0], np.diag([1.0, 1.0, 3.0]))  # violates the triangle inequality


def test_check_limits():
    m = sc.robots.iiwa14()
    m.check_limits(q=np.zeros(7), qd=np.zeros(7), tau=np.zeros(7))
    q = np.zeros(7)
    q[3] = np.deg2rad(121)
    with pytest.raises(JointLimitError, match="joint 4"):
        m.check_limits(q=q)
    with pytest.raises(JointLimitError, match="velocity"):
        m.check_limits(qd=np.full(7, 10.0))
    with pytest.raises(JointLimitError, match="torque"):
        m.check_limits(tau=np.full(7, 1000.0))
    with pytest.raises(NonFiniteError):
        m.check_limits(q=np.full(7, np.nan))
    with pytest.raises(
        JointLimitError, match=r"^move_joints: joint 4 position 2.11\d* rad is outside .*; nothing was sent$"
    ):
        m.check_limits(q=q, what="move_joints", consequence="nothing was sent")


def test_capsule_validation():
    with pytest.raises(ModelError):
        sc.robots.Capsule(1, np.zeros(3), np.ones(3), 0.0)
    with pytest.raises(InputShapeError):
        sc.robots.Capsule(1, np.zeros(2), np.ones(3), 0.1)
    with pytest.raises(ModelError, match="link 9"):
        sc.robots.RobotModel.from_dh(**_dh(2), capsules=[sc.robots.Capsule(9, np.zeros(3), np.ones(3), 0.1)])
    with pytest.raises(InputTypeError, match="capsules must be Capsule instances, got tuple"):
        sc.robots.RobotModel.from_dh(**_dh(2), capsules=[(1, np.zeros(3), np.ones(3), 0.1)])


def test_with_tool_moves_the_tcp_and_stretches_the_wrist_capsule():
    m = sc.robots.iiwa14()
    tool = np.eye(4)
    tool[2, 3] = 0.25
    mt = m.with_tool(tool)
    np.testing.assert_allclose(sc.kinematics.tcp_pose(mt, np.zeros(7))[:3, 3], [0, 0, 1.306 + 0.25], atol=1e-12)
    wrist = {c.name: c for c in mt.capsules}["wrist_tool"]
    np.testing.assert_allclose(wrist.end, [0, 0, 0.25])
    assert {c.name: c for c in mt.capsules}["forearm"] is {c.name: c for c in m.capsules}["forearm"]
    # same result as building the model with that tool
    np.testing.assert_allclose(sc.robots.iiwa14(tool=tool).capsules[3].end, wrist.end)


def test_with_tool_equals_a_model_built_from_scratch_and_checks_the_tool():
    """The fast path (the validated chain copied, only the tool and capsules set) gives exactly what a
    full construction gives, and a bad tool is refused with a typed error."""
    from dataclasses import replace

    m = sc.robots.iiwa7()
    tool = np.array([[0, -1, 0, 0.01], [1, 0, 0, 0], [0, 0, 1, 0.12], [0, 0, 0, 1.0]])
    mt = m.with_tool(tool)
    full = replace(mt, tool=mt.tool.copy())  # __post_init__ validates everything again
    for name in ("tool", "tcp_offset", "tcp_point", "capsule_pack", "packed"):
        np.testing.assert_array_equal(getattr(mt, name), getattr(full, name))
        assert not getattr(mt, name).flags.writeable
    assert mt.capsules == full.capsules and mt.packed is m.packed
    np.testing.assert_array_equal(m.tool, np.eye(4))  # the original is untouched
    with pytest.raises(InputShapeError, match="tool"):
        m.with_tool(np.eye(3))
    with pytest.raises(NonFiniteError, match="tool"):
        m.with_tool(np.full((4, 4), np.nan))
    with pytest.raises(ModelError, match="homogeneous"):
        m.with_tool(np.diag([1.0, 1.0, -1.0, 1.0]))  # a reflection
