"""link_frames, tcp_pose and capsule_endpoints against numpy DH products and Pinocchio."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import safecobot as sc
from models import random_state
from oracles import pinocchio_model
from oracles_numpy import frames
from safecobot.errors import InputShapeError, InputTypeError, NonFiniteError


def test_link_frames_match_numpy_and_pinocchio(model, rng):
    pm, pd = pinocchio_model(model)
    for _ in range(3):
        q = random_state(model, rng)[0]
        T = sc.kinematics.link_frames(model, q)
        np.testing.assert_allclose(T, frames(model, q), atol=1e-12)
        pin.forwardKinematics(pm, pd, q)
        for i in range(model.n):
            np.testing.assert_allclose(T[i], pd.oMi[i + 1].homogeneous, atol=1e-11)


def test_tcp_pose_includes_flange_and_tool(model, rng):
    pm, pd = pinocchio_model(model)
    q = random_state(model, rng)[0]
    T = sc.kinematics.tcp_pose(model, q)
    np.testing.assert_allclose(T, frames(model, q)[-1] @ model.flange @ model.tool, atol=1e-12)
    pin.framesForwardKinematics(pm, pd, q)
    np.testing.assert_allclose(T, pd.oMf[pm.getFrameId("tcp")].homogeneous, atol=1e-11)


def test_out_buffer_and_strided_input():
    m = sc.robots.iiwa14()
    q = np.linspace(-1, 1, 14)[::2]  # non-contiguous view
    out = np.empty((7, 4, 4))
    res = sc.kinematics.link_frames(m, q, out=out)
    assert res is out
    np.testing.assert_allclose(out, frames(m, np.ascontiguousarray(q)), atol=1e-12)
    np.testing.assert_allclose(sc.kinematics.tcp_pose(m, list(q)), sc.kinematics.tcp_pose(m, q))


@pytest.mark.parametrize(
    "q, error",
    [
        (np.zeros(6), InputShapeError),
        (np.zeros((7, 1)), InputShapeError),
        ([0, 0, 0, np.inf, 0, 0, 0], NonFiniteError),
        ("seven", InputTypeError),
    ],
)
def test_bad_joint_vectors(q, error):
    m = sc.robots.iiwa14()
    for fn in (sc.kinematics.link_frames, sc.kinematics.tcp_pose, sc.kinematics.capsule_endpoints):
        with pytest.raises(error):
            fn(m, q)


def test_bad_out_buffer():
    m = sc.robots.iiwa14()
    with pytest.raises(InputShapeError, match="out"):
        sc.kinematics.tcp_pose(m, np.zeros(7), out=np.empty((4, 4), dtype=np.float32))
    with pytest.raises(InputShapeError, match="out"):
        sc.kinematics.link_frames(m, np.zeros(7), out=np.empty((7, 4, 4))[:, ::-1])


_ON_BASE = sc.robots.Capsule(link=0, start=(0.0, 0.0, 0.0), end=(0.0, 0.0, 0.2), radius=0.12, name="pedestal")


@pytest.mark.parametrize(
    "m",
    [
        sc.robots.random_chain(6, 2),
        sc.robots.iiwa14("media_flange_electric"),
        replace(sc.robots.iiwa7(), capsules=(_ON_BASE, *sc.robots.iiwa7().capsules)),
    ],
    ids=["random6", "iiwa14", "iiwa7+base capsule"],
)
def test_capsule_endpoints_follow_their_links(m, rng):
    q = random_state(m, rng)[0]
    T = frames(m, q)
    start, end, radius = sc.kinematics.capsule_endpoints(m, q)
    assert start.shape == end.shape == (len(m.capsules), 3)
    for i, c in enumerate(m.capsules):
        R, p = (np.eye(3), np.zeros(3)) if c.link == 0 else (T[c.link - 1, :3, :3], T[c.link - 1, :3, 3])
        np.testing.assert_allclose(start[i], R @ c.start + p, atol=1e-12)
        np.testing.assert_allclose(end[i], R @ c.end + p, atol=1e-12)
        assert radius[i] == c.radius


def test_capsule_table_packs_the_endpoints(rng):
    m = sc.robots.iiwa14()
    q = random_state(m, rng)[0]
    start, end, radius = sc.kinematics.capsule_endpoints(m, q)
    table = sc.kinematics.capsule_table(m, q)
    np.testing.assert_array_equal(table, np.column_stack([start, end, radius]))
    out = np.empty((len(m.capsules), 7))
    assert sc.kinematics.capsule_table(m, q, out=out) is out
    with pytest.raises(InputShapeError):
        sc.kinematics.capsule_table(m, q, out=np.empty((2, 7)))
