"""KST's general-purpose functions (``gen_*``, thesis Appendix B) as plain functions of a robot model.

MATLAB KST computes kinematics and dynamics on the PC, without the robot; here they are
safecobot's own algorithms (:mod:`safecobot.kinematics`, :mod:`safecobot.dynamics`) under KST's
names, on any :class:`~safecobot.robots.model.RobotModel` (``model`` first, as every
safecobot algorithm). :class:`~.client.KstClient` offers them bound to its model
(``client.gen_MassMatrix(q)`` = ``gen_MassMatrix(client.model, q)``). Units are SI, frames the
base frame, joint positions (n,) [rad], velocities [rad/s], accelerations [rad/s^2], torques [N m].

Example: ``T, J = gen_DirectKinematics(robots.iiwa14(), q)``, ``M = gen_MassMatrix(model, q)``.
"""

from __future__ import annotations

import numpy as np

from ...dynamics import christoffel, coriolis_matrix, forward_dynamics, gravity_torques, inverse_dynamics, mass_matrix
from ...kinematics import IKResult, inverse, jacobian, null_space_projector, tcp_pose_and_jacobian
from ...robots.model import RobotModel


def gen_DirectKinematics(model: RobotModel, q) -> tuple[np.ndarray, np.ndarray]:
    """TCP pose (4, 4) [m] and geometric Jacobian (6, n) [v; w] at the TCP, base frame."""
    return tcp_pose_and_jacobian(model, q)


def gen_partialJacobian(model: RobotModel, q, link: int, point) -> np.ndarray:
    """Jacobian (6, n) of ``point`` (3,) [m] given in the frame of ``link`` (1..n); columns of the
    joints beyond ``link`` are zero."""
    return jacobian(model, q, link=link, point=point)


def gen_InverseKinematics(model: RobotModel, q0, T, **kwargs) -> IKResult:
    """Joint positions reaching TCP pose ``T`` (4, 4) [m] from ``q0`` (n,) [rad]: the
    :class:`~safecobot.kinematics.IKResult` of :func:`safecobot.kinematics.inverse` (``kwargs`` go to it)."""
    return inverse(model, T, q0, **kwargs)


def gen_MassMatrix(model: RobotModel, q) -> np.ndarray:
    """Joint-space mass matrix M(q) (n, n) [kg m^2] of ``tau = M qdd + C qd + g``."""
    return mass_matrix(model, q)


def gen_CoriolisMatrix(model: RobotModel, q, qd) -> np.ndarray:
    """C(q, qd) (n, n) with ``C qd`` = all velocity torques (Coriolis and centrifugal) [N m]."""
    return coriolis_matrix(model, q, qd)


def gen_CentrifugalMatrix(model: RobotModel, q) -> np.ndarray:
    """Cc (n, n) with ``Cc[k, i] = c_ii^k`` (the Christoffel symbols): ``Cc @ qd**2`` is the
    centrifugal part of the velocity torques [N m]."""
    G = christoffel(model, q)
    return np.einsum("kii->ki", G).copy()


def gen_GravityVector(model: RobotModel, q) -> np.ndarray:
    """Gravity torques g(q) (n,) [N m]."""
    return gravity_torques(model, q)


def gen_InverseDynamics(model: RobotModel, q, qd, qdd) -> np.ndarray:
    """Joint torques (n,) [N m] that give accelerations ``qdd`` at state (``q``, ``qd``)."""
    return inverse_dynamics(model, q, qd, qdd)


def gen_DirectDynamics(model: RobotModel, q, qd, tau) -> np.ndarray:
    """Joint accelerations (n,) [rad/s^2] under torques ``tau`` at state (``q``, ``qd``)."""
    return forward_dynamics(model, q, qd, tau)


def gen_NullSpaceMatrix(model: RobotModel, q) -> np.ndarray:
    """Null-space projector ``I - J^+ J`` (n, n) of the TCP Jacobian."""
    return null_space_projector(jacobian(model, q))


#: KST's misspellings and MATLAB's name of the same functions.
directKinematics = gen_DirectKinematics
gen_partialJacobeian = gen_partialJacobean = gen_partialJacobian

__all__ = [
    "gen_DirectKinematics",
    "gen_partialJacobian",
    "gen_InverseKinematics",
    "gen_MassMatrix",
    "gen_CoriolisMatrix",
    "gen_CentrifugalMatrix",
    "gen_GravityVector",
    "gen_InverseDynamics",
    "gen_DirectDynamics",
    "gen_NullSpaceMatrix",
    "directKinematics",
    "gen_partialJacobeian",
    "gen_partialJacobean",
]
