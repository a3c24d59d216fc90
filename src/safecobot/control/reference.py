"""The avoidance step in plain numpy: readable, slow, and the oracle of the compiled one.

:class:`ReferenceAvoidanceController` has the constructor, :meth:`~ReferenceAvoidanceController.reset`
and :meth:`~ReferenceAvoidanceController.step` of :class:`~safecobot.control.AvoidanceController`
and computes the same command from the public building blocks, one equation per line: the
public kinematics (link frames, the partial Jacobian at a point, the TCP Jacobian), one
:func:`~safecobot.geometry.capsule_distance` call per capsule pair, the numpy equations of
:mod:`.repulsion` and :mod:`.attraction`, :class:`.Reshaping`, :func:`~safecobot.kinematics.dls`
and :func:`.limits.apply_limits`. It costs a few hundred microseconds per step; the benchmark
``safecobot bench control`` runs it beside the kernel for scale.
"""

from __future__ import annotations

import numpy as np

from .. import geometry, kinematics
from .._checks import finite_array, finite_joint_vector
from ..errors import InputValueError
from ..robots.model import RobotModel
from . import _kernels as K
from .attraction import QuasiIntegral, attraction_scale, integral_gate, proportional_term
from .config import AvoidanceConfig
from .info import AvoidanceInfo
from .limits import apply_limits
from .repulsion import distance_repulsion, influence_distance, proximity_blend, velocity_repulsion
from .reshaping import Reshaping


class ReferenceAvoidanceController:
    """:class:`~safecobot.control.AvoidanceController` in plain numpy (same arguments and results)."""

    def __init__(self, model: RobotModel, config: AvoidanceConfig | None = None) -> None:
        self.model = model
        self.config = AvoidanceConfig() if config is None else config
        self.reset()

    def reset(self, active: bool = True) -> None:
        """As :meth:`AvoidanceController.reset`."""
        c = self.config
        self.reshaping = Reshaping(tau=c.tau, active=bool(active))
        self.integral = QuasiIntegral(c.ki, c.integral_max)
        self.v_rel_filtered: float | None = None  # low-passed v_rel (None until the first step)

    def step(self, q, qd, goal, human, human_velocity=None, *, active: bool = True) -> tuple[np.ndarray, AvoidanceInfo]:
        """As :meth:`AvoidanceController.step`; returns a fresh command and a fresh record."""
        m, c = self.model, self.config
        q = finite_joint_vector(q, m.n, "q")
        qd = finite_joint_vector(qd, m.n, "qd")
        goal = finite_array(goal, (3,), "goal")
        H = finite_array(human, (None, 7), "human") if np.size(human) else np.zeros((0, 7))
        k = H.shape[0]
        V = np.zeros((k, 2, 3)) if human_velocity is None else finite_array(human_velocity, (k, 2, 3), "human_velocity")
        if (H[:, 6] < 0).any():
            raise InputValueError(f"human capsule radii (column 6) must be >= 0 m, got {H[:, 6].tolist()}")
        info = np.zeros(K.INFO_LEN)

        # 1. all robot capsules against all human capsules (first minimum in row-major order)
        A = kinematics.capsule_table(m, q)
        best = None
        for i in range(A.shape[0]):
            for j in range(k):
                r = geometry.capsule_distance(A[i, 0:3], A[i, 3:6], A[i, 6], H[j, 0:3], H[j, 3:6], H[j, 6])
                if best is None or r.distance < best[0].distance:
                    best = (r, i, j)
        if best is None:
            d_min, r1, r2, s, i, j, link, t = np.inf, np.zeros(3), np.zeros(3), np.zeros(3), -1, -1, -1, 0.0
            v_robot = v_human = np.zeros(3)
            J_cp = np.zeros((3, m.n))
        else:
            res, i, j = best
            d_min, r1, r2 = res.distance, res.point_1.copy(), res.point_2.copy()
            s = -res.normal  # = (r1 - r2) / |r1 - r2| (eq. 3.24), with the geometry's rule when they touch
            link = m.capsules[i].link
            # 2. relative velocity: partial Jacobian at r1 on its link, human velocity interpolated at r2
            if link >= 1:
                T = kinematics.link_frames(m, q)[link - 1]
                J_cp = kinematics.jacobian(m, q, link=link, point=T[:3, :3].T @ (r1 - T[:3, 3]))[:3]
            else:
                J_cp = np.zeros((3, m.n))
            v_robot = J_cp @ qd
            axis = H[j, 3:6] - H[j, 0:3]
            t = float(np.clip((r2 - H[j, 0:3]) @ axis / (axis @ axis), 0.0, 1.0)) if axis @ axis > 1e-200 else 0.0
            v_human = (1.0 - t) * V[j, 0] + t * V[j, 1]
        v_rel = float((v_robot - v_human) @ s)
        if self.v_rel_filtered is None or c.v_rel_filter <= 0.0:
            vf = v_rel
        else:  # first-order low-pass, exact discretisation
            vf = self.v_rel_filtered + (1.0 - np.exp(-c.dt / c.v_rel_filter)) * (v_rel - self.v_rel_filtered)
        self.v_rel_filtered = vf

        # 3. repulsion amplitude (3.25-3.28) and reshaping (Alg. 3.2)
        d0 = float(influence_distance(vf, c.d1, c.c_v))
        v_rep1 = min(float(distance_repulsion(d_min, d0, c.d_cr, c.k1)), c.v_rep_max)
        cc = float(proximity_blend(d_min, c.l1, c.l2))
        v_rep2 = float(velocity_repulsion(vf, cc, c.k2))
        v_rep = min(v_rep1 + v_rep2, c.v_rep_max)
        gamma = self.reshaping.step(active, c.dt)
        v_cp_rep = gamma * v_rep * s  # (3.23)

        # 4. attraction (3.29-3.32, Alg. 3.3)
        T_e, J_e = kinematics.tcp_pose_and_jacobian(m, q)
        p_e = T_e[:3, 3]
        e = p_e - goal
        in_zone = d_min - c.d_cr < d0
        self.integral.step(e, c.dt, accumulate=(not active) or bool(integral_gate(d_min, d0, c.d_cr)))
        beta = float(attraction_scale(d_min, d0, c.d_cr))
        beta_eff = 1.0 - gamma * (1.0 - beta)
        v_att = beta_eff * (proportional_term(e, c.kp) + self.integral.value)

        # 5. damped least squares at the EEF (3.34) and at the closest point (3.33), summed (3.35)
        qd_cmd = kinematics.dls(J_e[:3], c.damping) @ v_att
        if best is not None:
            qd_cmd = qd_cmd + kinematics.dls(J_cp, c.damping) @ v_cp_rep

        # 6. limits
        qd_cmd, flags, scale = apply_limits(
            qd_cmd, q, m.q_min + c.limit_margin, m.q_max - c.limit_margin, m.qd_max, c.limit_zone, J_e[:3], c.v_max
        )

        for offset, value in (
            (K.I_R1, r1),
            (K.I_R2, r2),
            (K.I_S, s),
            (K.I_EEF, p_e),
            (K.I_ERR, e),
            (K.I_VATT, v_att),
            (K.I_VCP, v_cp_rep),
            (K.I_VROBOT, v_robot),
            (K.I_VHUMAN, v_human),
            (K.I_PSI, self.integral.value),
        ):
            info[offset : offset + 3] = value
        for offset, value in (
            (K.I_DMIN, d_min),
            (K.I_VREL, v_rel),
            (K.I_VREL_F, vf),
            (K.I_D0, d0),
            (K.I_VREP1, v_rep1),
            (K.I_VREP2, v_rep2),
            (K.I_C, cc),
            (K.I_VREP, v_rep),
            (K.I_VREPMOD, gamma * v_rep),
            (K.I_GAMMA, gamma),
            (K.I_BETA, beta),
            (K.I_BETA_EFF, beta_eff),
            (K.I_ROBOT_CAP, i),
            (K.I_LINK, link),
            (K.I_HUMAN_CAP, j),
            (K.I_HUMAN_T, t),
            (K.I_LIMITED, flags),
            (K.I_IN_ZONE, float(in_zone)),
            (K.I_ACTIVE, float(bool(active))),
            (K.I_SCALE, scale),
        ):
            info[offset] = value
        return qd_cmd, AvoidanceInfo(info)


__all__ = ["ReferenceAvoidanceController"]
