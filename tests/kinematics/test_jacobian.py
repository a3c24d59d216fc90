"""Jacobians at the TCP and partial Jacobians at points of links (eqs. 2.3-2.4)."""

import numpy as np
import pinocchio as pin
import pytest

import safecobot as sc
from models import random_state
from oracles import pinocchio_model
from oracles_numpy import point_jacobian
from safecobot.errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError


def test_tcp_jacobian_matches_pinocchio(model, rng):
    pm, pd = pinocchio_model(model)
    q = random_state(model, rng)[0]
    J = sc.kinematics.jacobian(model, q)
    Jp = pin.computeFrameJacobian(pm, pd, q, pm.getFrameId("tcp"), pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(J, Jp, atol=1e-10 * max(1.0, np.abs(Jp).max()))


def test_partial_jacobian_matches_numpy_and_finite_differences(model, rng):
    q = random_state(model, rng)[0]
    link = int(rng.integers(1, model.n + 1))
    point = rng.normal(size=3) * 0.2
    J = sc.kinematics.jacobian(model, q, link=link, point=point)
    np.testing.assert_allclose(J, point_jacobian(model, q, link, point), atol=1e-12)
    assert not J[:, link:].any()  # joints after the link do not move it
    # linear part = d(point position)/dq by central differences
    h = 1e-6

    def pos(qq):
        T = sc.kinematics.link_frames(model, qq)[link - 1]
        return T[:3, :3] @ point + T[:3, 3]

    fd = np.column_stack([(pos(q + h * e) - pos(q - h * e)) / (2 * h) for e in np.eye(model.n)])
    np.testing.assert_allclose(J[:3], fd, atol=1e-7 * max(1.0, np.abs(fd).max()))


def test_tcp_pose_and_jacobian_agree_with_separate_calls(rng):
    m = sc.robots.iiwa7("media_flange_electric")
    q = random_state(m, rng)[0]
    T, J = sc.kinematics.tcp_pose_and_jacobian(m, q)
    np.testing.assert_allclose(T, sc.kinematics.tcp_pose(m, q))
    np.testing.assert_allclose(J, sc.kinematics.jacobian(m, q))


def test_bad_link_and_point():
    m = sc.robots.iiwa14()
    for bad in (0, 8, -1):
        with pytest.raises(InputValueError, match=r"link must be an integer in 1\.\.7, got"):
            sc.kinematics.jacobian(m, np.zeros(7), link=bad)
    for bad in (2.0, True, "3"):
        with pytest.raises(InputTypeError, match="link must be an integer"):
            sc.kinematics.jacobian(m, np.zeros(7), link=bad)
    with pytest.raises(InputShapeError, match="point"):
        sc.kinematics.jacobian(m, np.zeros(7), link=2, point=[1.0, 2.0])
    with pytest.raises(NonFiniteError, match="point"):
        sc.kinematics.jacobian(m, np.zeros(7), link=2, point=[1.0, np.nan, 2.0])
