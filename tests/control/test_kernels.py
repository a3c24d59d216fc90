"""The compiled step and its scalar pieces against plain numpy (the reference step and direct formulas)."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

import safecobot as sc
from models import MODELS
from safecobot.control import AvoidanceConfig, AvoidanceController, ReferenceAvoidanceController, attraction, repulsion
from safecobot.control import _kernels as K

CFG = AvoidanceConfig()


def numpy_dls(J, lam, v):
    """J^T (J J^T + lambda^2 I)^-1 v (eqs. 3.33, 3.34)."""
    return J.T @ np.linalg.solve(J @ J.T + lam * lam * np.eye(J.shape[0]), v)


@pytest.mark.parametrize("rank", [3, 2, 1, 0])
def test_dls3_matches_numpy_also_for_partial_jacobians(rank):
    rng = np.random.default_rng(rank)
    for _ in range(50):
        J6 = np.zeros((6, 7))
        cols = rng.integers(0, 8)
        J6[:, :cols] = rng.normal(0, 0.5, (6, cols))
        if rank < 3:  # rank-deficient positional part (e.g. a point on the first links)
            J6[:3, :cols] = rng.normal(size=(3, rank)) @ rng.normal(size=(rank, cols)) if rank else 0.0
        v = rng.normal(size=3)
        out = np.full(7, 0.25)
        K.dls3_into(J6, 0.05**2, v[0], v[1], v[2], out, False)
        np.testing.assert_allclose(out, numpy_dls(J6[:3], 0.05, v), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(out, sc.kinematics.dls(J6[:3], 0.05) @ v, rtol=1e-9, atol=1e-12)
        added = np.full(7, 0.25)
        K.dls3_into(J6, 0.05**2, v[0], v[1], v[2], added, True)
        np.testing.assert_allclose(added, 0.25 + out, rtol=1e-12, atol=1e-15)


def test_scalar_equations_match_the_numpy_ones_on_their_boundaries():
    c = CFG
    d0 = 0.2
    ds = [
        -0.1,
        0.0,
        c.d_cr,
        c.d_cr + 1e-13,
        c.d_cr + 0.01,
        c.d_cr + d0 / 2,
        c.d_cr + d0 - 1e-13,
        c.d_cr + d0,
        c.d_cr + d0 + 1e-13,
        c.l1,
        c.l1 + 1e-13,
        0.3,
        c.l2 - 1e-13,
        c.l2,
        1.0,
        np.inf,
    ]
    vs = [-1.0, -1e-13, 0.0, 1e-13, 0.4]
    for v in vs:
        assert K.influence_distance(v, c.d1, c.c_v) == repulsion.influence_distance(v, c.d1, c.c_v)
    for d in ds:
        want = min(float(repulsion.distance_repulsion(d, d0, c.d_cr, c.k1)), c.v_rep_max)
        assert K.distance_repulsion(d, d0, c.d_cr, c.k1, c.v_rep_max) == pytest.approx(want, rel=1e-15, abs=0)
        assert K.proximity_blend(d, c.l1, c.l2) == pytest.approx(
            float(repulsion.proximity_blend(d, c.l1, c.l2)), rel=1e-15, abs=1e-300
        )
        assert K.attraction_scale(d, d0, c.d_cr) == pytest.approx(
            float(attraction.attraction_scale(d, d0, c.d_cr)), rel=1e-15, abs=1e-300
        )
        for v in vs:
            cc = K.proximity_blend(d, c.l1, c.l2)
            assert K.velocity_repulsion(v, cc, c.k2) == float(repulsion.velocity_repulsion(v, cc, c.k2))


def random_human(rng, k, center):
    """k capsules 5-60 cm long within about 0.6 m of ``center``, radii 3-20 cm."""
    P = center + rng.normal(0, 0.35, (k, 3))
    U = P + rng.normal(0, 0.2, (k, 3))
    return np.column_stack([P, U, rng.uniform(0.03, 0.2, k)])


@pytest.mark.parametrize("name", ["iiwa14", "iiwa7-media-flange-tool", "planar6", "random8"])
def test_kernel_step_equals_the_numpy_reference_step(name):
    m = MODELS[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    cfg = AvoidanceConfig(ki=20.0, v_rel_filter=0.005)  # a quick integral so that it matters within the run
    fast, slow = AvoidanceController(m, cfg), ReferenceAvoidanceController(m, cfg)
    q = np.where(rng.random(m.n) < 0.5, m.q_min, m.q_max) * rng.uniform(0.9, 0.99, m.n)  # near the limits
    qd = np.zeros(m.n)
    tcp = sc.kinematics.tcp_pose(m, q)[:3, 3]
    worst = 0.0
    seen = {"in_zone": set(), "limited": set(), "capped": False, "v_rep2": False}
    for k in range(400):
        if k % 40 == 0:  # a new scene: human capsules (5 to 7) near the robot, moving
            nh = int(rng.integers(5, 8))
            H = random_human(rng, nh, tcp + rng.normal(0, 0.2 if k % 80 else 0.8, 3))
            V = rng.normal(0, 0.5, (nh, 2, 3))
            goal = tcp + rng.normal(0, 0.1, 3)
        active = (k // 25) % 3 != 1  # switches both ways
        a, ia = fast.step(q, qd, goal, H, V, active=active)
        b, ib = slow.step(q, qd, goal, H, V, active=active)
        da, db = ia.as_dict(), ib.as_dict()
        if da["robot_capsule"] != db["robot_capsule"]:  # an exact tie (chain capsules share end points)
            A = sc.kinematics.capsule_table(m, q)
            rc, hc = A[da["robot_capsule"]], H[db["human_capsule"]]
            other = sc.geometry.capsule_distance(rc[:3], rc[3:6], rc[6], hc[:3], hc[3:6], hc[6])
            assert abs(other.distance - db["d_min"]) < 1e-12
            for key in ("robot_capsule", "link"):
                da.pop(key), db.pop(key)
        for key in da:
            x, y = np.asarray(da[key], float), np.asarray(db[key], float)
            np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-11, err_msg=f"{key} at step {k}")
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-11, err_msg=f"command at step {k}")
        worst = max(worst, float(np.abs(a - b).max()))
        seen["in_zone"].add(ia.in_safety_zone)
        seen["limited"].add(ia.limited)
        seen["capped"] |= ia.v_rep == cfg.v_rep_max
        seen["v_rep2"] |= ia.v_rep2 > 0
        qd = a.copy()
        q = q + a * cfg.dt
        H[:, :6] += V.reshape(nh, 6) * cfg.dt
    assert worst < 1e-11
    # the regimes were exercised: in and out of the zone, capped repulsion, some limit acting
    assert seen["in_zone"] == {True, False} and seen["capped"] and seen["v_rep2"] and len(seen["limited"]) > 1


def test_kernel_step_without_human_capsules_equals_reference():
    m = MODELS["iiwa14"]
    fast, slow = AvoidanceController(m), ReferenceAvoidanceController(m)
    q = sc.robots.HOME
    goal = sc.kinematics.tcp_pose(m, q)[:3, 3] + [0.02, -0.01, 0.03]
    for _ in range(20):
        a, ia = fast.step(q, np.zeros(7), goal, np.zeros((0, 7)))
        b, ib = slow.step(q, np.zeros(7), goal, np.zeros((0, 7)))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)
    assert ia.d_min == ib.d_min == np.inf and ia.beta == 1.0 and ia.v_rep == 0.0 and ia.robot_capsule == -1
