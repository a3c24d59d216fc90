"""The whole step written out by hand for a one-joint arm, against both the numpy and the compiled controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

import safecobot as sc
from safecobot.control import AvoidanceConfig, AvoidanceController, ReferenceAvoidanceController
from safecobot.robots.model import Capsule

L, R_ARM = 0.8, 0.05  # arm length and capsule radius [m]
ARM = sc.robots.RobotModel.from_dh(
    [0.0],
    [0.0],
    [0.0],
    [1.0],
    [[0.4, 0.0, 0.0]],
    [np.eye(3) * 0.01],
    tool=np.block([[np.eye(3), np.array([[L], [0.0], [0.0]])], [np.zeros((1, 3)), np.ones((1, 1))]]),
    capsules=(Capsule(1, np.zeros(3), np.array([L, 0.0, 0.0]), R_ARM),),
    name="one-joint arm",
)


def by_hand(cfg, theta, qd, goal, hx, hy, rh, vh, steps):
    """Command and (d_min, v_rel, v_rep, gamma, beta) of the ``steps``-th step (0-based) at constant inputs."""
    u = np.array([math.cos(theta), math.sin(theta), 0.0])
    perp = np.array([-math.sin(theta), math.cos(theta), 0.0])  # z x u
    t = min(max(hx * u[0] + hy * u[1], 0.0), L)
    r1, r2 = t * u, np.array([hx, hy, 0.0])  # closest points (the human capsule is vertical through z = 0)
    d_min = np.linalg.norm(r1 - r2) - R_ARM - rh
    s = (r1 - r2) / np.linalg.norm(r1 - r2)  # (3.24)
    v_rel = (t * perp * qd - vh) @ s  # J(r1) = t (z x u): the partial Jacobian of a point at distance t
    d0 = cfg.d1 - cfg.c_v * v_rel if v_rel < 0 else cfg.d1  # (3.26); the low-pass of a constant is itself
    gap = d_min - cfg.d_cr
    v1 = 0.0 if gap >= d0 else cfg.k1 * (d0 / gap - 1) if gap > 0 else cfg.v_rep_max  # (3.25), saturated inside d_cr
    c = (
        1.0
        if d_min <= cfg.l1
        else 0.0
        if d_min >= cfg.l2
        else (1 + math.cos(math.pi * (d_min - cfg.l1) / (cfg.l2 - cfg.l1))) / 2
    )  # (3.28)
    v2 = -c * cfg.k2 * v_rel if v_rel < 0 else 0.0  # (3.27)
    v_rep = min(v1 + v2, cfg.v_rep_max)
    gamma = 1 - math.exp(-steps * cfg.dt / cfg.tau)  # Alg. 3.2, t = now - t0
    beta = 2 / (1 + math.exp(-((gap / d0) ** 2))) - 1 if gap > 0 else 0.0  # (3.32), 0 inside d_cr
    e = L * u - goal  # (3.29)
    psi_i = -cfg.ki * cfg.dt * (steps + 1) * e if gap > d0 else np.zeros(3)  # Alg. 3.3 (zero while in the zone)
    v_att = (1 - gamma * (1 - beta)) * (-cfg.kp * e + psi_i)  # (3.30), (3.31) with the switch blend
    lam2 = cfg.damping**2
    qd_att = (L * perp) @ v_att / (L * L + lam2)  # (3.34) for a 3 x 1 Jacobian: J^T v / (J^T J + lambda^2)
    qd_rep = (t * perp) @ (gamma * v_rep * s) / (t * t + lam2)  # (3.33) with (3.23)
    cmd = qd_att + qd_rep  # (3.35)
    cmd *= min(1.0, cfg.v_max / abs(L * cmd)) if cmd else 1.0  # EEF cap (the joint limits are far)
    return cmd, (d_min, v_rel, v_rep, gamma, beta)


@pytest.mark.parametrize(
    "hx,hy,vh",
    [
        (0.5, 0.25, [0.0, -0.3, 0.0]),  # overlapping (d_min < 0): saturated repulsion, beta = 0
        (0.3, 0.35, [0.1, 0.0, 0.0]),  # inside the zone, human moving along x
        (0.9, 0.6, [0.0, 0.0, 0.0]),  # outside the distance zone: velocity repulsion only, integral accumulates
        (0.6, 0.3, [0.2, 0.2, 0.0]),  # inside d_cr
        (0.45, 0.4, [0.0, -0.8, 0.0]),  # approaching fast: zone enlarged, velocity repulsion
    ],
)
@pytest.mark.parametrize("controller", [ReferenceAvoidanceController, AvoidanceController])
def test_one_joint_arm_by_hand(controller, hx, hy, vh):
    cfg = AvoidanceConfig()
    theta, qd, rh = 0.3, 0.2, 0.06
    goal = np.array([0.7, 0.3, 0.05])
    H = np.array([[hx, hy, -0.5, hx, hy, 0.5, rh]])
    V = np.array([[vh, vh]], float)
    ctrl = controller(ARM, cfg)
    for k in range(12):
        cmd, info = ctrl.step([theta], [qd], goal, H, V)
        want, (d_min, v_rel, v_rep, gamma, beta) = by_hand(cfg, theta, qd, goal, hx, hy, rh, np.array(vh), k)
        assert cmd[0] == pytest.approx(want, rel=1e-10, abs=1e-14)
        assert (info.d_min, info.v_rel, info.v_rep, info.gamma, info.beta) == pytest.approx(
            (d_min, v_rel, v_rep, gamma, beta), rel=1e-12, abs=1e-15
        )
