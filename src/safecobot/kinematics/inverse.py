"""Iterative inverse kinematics: damped least squares with joint limits (thesis eqs. 2.8-2.10)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_joint_vector, pose_matrix
from ..errors import InputValueError, JointLimitError, UnreachablePoseError
from ..robots.model import RobotModel
from .jacobian import tcp_pose_and_jacobian
from .rotations import pose_error


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`inverse`.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Best joint configuration found [rad], always within the joint limits.
    success : bool
        Both residuals are below their tolerances.
    iterations : int
        Iterations used, over all restarts.
    position_error : float
        Remaining TCP position error [m].
    orientation_error : float
        Remaining TCP orientation error (rotation angle) [rad].
    restarts : int
        Random restarts used after the first attempt.
    """

    q: np.ndarray
    success: bool
    iterations: int
    position_error: float
    orientation_error: float
    restarts: int = 0

    @property
    def residual(self) -> float:
        """Largest of the two residuals, each in its own unit (m or rad)."""
        return max(self.position_error, self.orientation_error)


def inverse(
    model: RobotModel,
    target_pose,
    q0,
    *,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    max_iterations: int = 200,
    damping: float = 1e-3,
    max_step: float = 0.2,
    restarts: int = 10,
    seed: int = 0,
    q_nominal=None,
    nullspace_gain: float = 0.0,
    raise_on_failure: bool = True,
) -> IKResult:
    """Joint positions that put the TCP at ``target_pose``, within the joint limits.

    Each iteration takes a damped least-squares step (eq. 2.8) on the 6-D pose error, adapting the
    damping like Levenberg-Marquardt (raised when a step makes the error worse, lowered when it
    helps), limits the step to ``max_step`` rad, and projects the result onto the joint limits.
    With ``nullspace_gain > 0`` the redundancy pulls towards ``q_nominal`` (default mid-range)
    through the null-space projector (eq. 2.10). If an attempt stalls, it restarts from random
    configurations within the limits (``restarts`` times, reproducible from ``seed``).

    Parameters
    ----------
    model : RobotModel
    target_pose : array_like, shape (4, 4)
        Desired base -> TCP transform.
    q0 : array_like, shape (n,)
        Start configuration [rad]; must lie within the joint limits.
    position_tolerance, orientation_tolerance : float
        Success thresholds [m], [rad].
    raise_on_failure : bool
        Raise :class:`~safecobot.errors.UnreachablePoseError` (carrying the best
        :class:`IKResult`) when no attempt converges; otherwise return it with ``success=False``.

    Returns
    -------
    IKResult

    Raises
    ------
    InputShapeError, NonFiniteError
        ``target_pose`` is not a finite (4, 4) array, or ``q0`` not a finite (n,) vector.
    InputValueError
        ``target_pose`` is not a homogeneous transform, or a solver setting is out of range.
    JointLimitError
        ``q0`` lies outside the joint limits.
    UnreachablePoseError
        No attempt converged and ``raise_on_failure`` is true.
    """
    T_target = pose_matrix(target_pose, "target_pose")
    q0 = finite_joint_vector(q0, model.n, "q0")
    outside = np.flatnonzero((q0 < model.q_min) | (q0 > model.q_max))
    if outside.size:
        j = outside[0]
        raise JointLimitError(
            f"q0: joint {j + 1} at {q0[j]:.6g} rad is outside [{model.q_min[j]:.6g}, {model.q_max[j]:.6g}]"
        )
    if not (max_iterations >= 1 and restarts >= 0 and damping > 0 and max_step > 0):
        raise InputValueError(
            "max_iterations >= 1, restarts >= 0, damping > 0 and max_step > 0 are required, got "
            f"{max_iterations}, {restarts}, {damping}, {max_step}"
        )
    q_nom = (
        0.5 * (model.q_min + model.q_max) if q_nominal is None else finite_joint_vector(q_nominal, model.n, "q_nominal")
    )
    rng = np.random.default_rng(seed)
    best: IKResult | None = None
    total = 0
    start = q0.copy()
    for attempt in range(restarts + 1):
        q, it, ep, eo = _solve_from(
            model,
            T_target,
            start,
            position_tolerance,
            orientation_tolerance,
            max_iterations,
            damping,
            max_step,
            q_nom,
            nullspace_gain,
        )
        total += it
        result = IKResult(q, ep <= position_tolerance and eo <= orientation_tolerance, total, ep, eo, attempt)
        if best is None or result.success or _score(result) < _score(best):
            best = result
        if result.success:
            return IKResult(result.q, True, total, ep, eo, attempt)
        start = rng.uniform(model.q_min, model.q_max)
    assert best is not None  # restarts >= 0: the loop ran at least once
    best = IKResult(best.q, False, total, best.position_error, best.orientation_error, restarts)
    if raise_on_failure:
        raise UnreachablePoseError(
            f"no joint configuration within limits reaches the target pose: best residual "
            f"{best.position_error:.3g} m / {best.orientation_error:.3g} rad after {total} iterations "
            f"and {restarts} restarts",
            best,
        )
    return best


def _score(r: IKResult) -> float:
    return r.position_error + 0.1 * r.orientation_error  # 0.1 m per rad


def _solve_from(model, T_target, q, tol_p, tol_o, max_iterations, lam, max_step, q_nom, k_null):
    lo, hi = model.q_min, model.q_max
    T, J = tcp_pose_and_jacobian(model, q)
    e = pose_error(T_target, T)
    cost = float(e @ e)
    eye6 = np.eye(6)
    it = 0
    for it in range(1, max_iterations + 1):
        if np.linalg.norm(e[:3]) <= tol_p and np.linalg.norm(e[3:]) <= tol_o:
            it -= 1
            break
        A = J @ J.T + (lam * lam) * eye6
        dq = J.T @ np.linalg.solve(A, e)
        if k_null > 0.0:
            Jp = J.T @ np.linalg.solve(A, J)  # damped J^+ J
            dq += k_null * ((q_nom - q) - Jp @ (q_nom - q))
        step = np.abs(dq).max()
        if step > max_step:
            dq *= max_step / step
        q_new = np.clip(q + dq, lo, hi)
        T_new, J_new = tcp_pose_and_jacobian(model, q_new)
        e_new = pose_error(T_target, T_new)
        cost_new = float(e_new @ e_new)
        if cost_new < cost:
            q, T, J, e, cost = q_new, T_new, J_new, e_new, cost_new
            lam = max(lam * 0.5, 1e-9)
        else:
            lam = lam * 4.0
            if lam > 1e3:
                break  # stalled: a local minimum or a limit blocks the way
    return q, it, float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
