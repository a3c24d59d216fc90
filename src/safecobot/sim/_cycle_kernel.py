"""Numba kernel of the twin's control cycles: servo target, coworker mocap and ``mj_step``, n times.

One Python call runs n 1 ms cycles of exactly what :meth:`TwinRobot.step` does per cycle in
Python (velocity-command integration with the joint-limit check, joint target to the position
servos, the coworker moved to the cycle's time, one physics step). Python costs ~10 µs a
cycle; MuJoCo's step of the cell ~11 µs; so this is what lets the cell run 50x faster than
real time.

The servo is the iiwa's joint position control as the twin models it: PD plus model-based gravity
compensation, and optionally integral action, velocity feed-forward, a first- or second-order
set-point filter and the inverse dynamics of the set point fed forward (``CellLayout.servo_*``).
"""

from __future__ import annotations

from numba import njit

from ..dynamics._rnea_kernels import gravity_kernel, inverse_dynamics_kernel
from . import _mjlib
from ._coworker_kernels import apply_mocap


@njit(cache=True)
def run_cycles(
    m_addr,
    d_addr,
    n,
    dt,
    t0,
    ctrl,
    target,
    qd_cmd,
    velocity_mode,
    q_min,
    q_max,
    P,
    gravity,
    qpos,
    kp,
    tau_g,
    qvel,
    kv,
    ki,
    integral,
    integral_max,
    tau_max,
    feedforward,
    prev_target,
    ff_alpha,
    ff_vel,
    sp_alpha,
    ref,
    dyn_ff,
    prev_vel,
    acc_alpha,
    ff_acc,
    sp2_alpha,
    ref2,
    r_now,
    with_coworker,
    table,
    t0s,
    params,
    ids,
    work,
    mocap_pos,
    mocap_quat,
    sensordata,
    sensor_log,
):
    """Run ``n`` control cycles; returns (cycles done, joint index that stopped it or -1).

    Parameters
    ----------
    m_addr, d_addr : int
        ``MjModel._address`` and ``MjData._address``.
    n : int
        Cycles to run.
    dt : float
        Physics step = control period [s] (``model.opt.timestep``).
    t0 : float
        ``data.time`` at entry [s]; advanced by ``dt`` per step as MuJoCo does (same float sums).
    ctrl : (nu,) view of ``data.ctrl``
        Position-servo targets (one actuator per joint, in joint order).
    target : (n_joints,)
        Joint target [rad]; updated in place in velocity mode.
    qd_cmd : (n_joints,)
        Joint velocity command [rad/s], integrated when ``velocity_mode``.
    q_min, q_max : (n_joints,)
        Joint limits [rad]: a velocity command that would cross one stops the run *before* that
        cycle (target and simulation untouched), and the joint is returned.
    P, gravity : RobotModel.packed (with the tool's payload) and its gravity (3,) [m/s^2]
    qpos : (n_joints,) view of the robot's entries of ``data.qpos``
    kp : float
        Servo stiffness [N m/rad]: the servo target is ``target + g(q) / kp``, so the position
        servo delivers ``kp (target - q) - kv qd + g(q)`` (the iiwa's model-based gravity
        compensation), saturated as a whole at ``tau_max`` by the actuator's force range. The
        integral and velocity feed-forward torques (below) enter the same way, ``/ kp`` on the
        target, so they are inside that saturation and in the ``jointactuatorfrc`` sensors.
    tau_g : (n_joints,) scratch for g(q) [N m]
    qvel : (n_joints,) view of the robot's entries of ``data.qvel``
    kv : float
        Servo damping [N m s/rad] (MuJoCo's actuator applies ``-kv qd``, implicitly integrated).
    ki : float
        Integral gain [N m/(rad s)]; 0 switches the integral off (``integral`` is then not touched).
        Each cycle ``integral += (target - q) dt``, clamped to ``+-integral_max`` [rad s], and not
        advanced while the drive saturates at ``tau_max`` in the error's direction (conditional
        integration); ``ki * integral`` is added to the servo torque.
    integral, integral_max, tau_max : (n_joints,)
        Integrator state [rad s] (updated in place), its clamp [rad s], the drives' limits [N m].
    feedforward : bool
        Velocity feed-forward: ``kv qd_target`` is added, so the damping acts on
        ``qd_target - qd``; ``qd_target`` is ``qd_cmd`` in velocity mode, else the finite
        difference of successive targets ``(target - prev_target) / dt``.
    prev_target : (n_joints,)
        The target of the previous cycle [rad] (updated in place when ``feedforward``).
    ff_alpha : float
        Smoothing of the feed-forward velocity, ``dt / (T + dt)`` of a first-order low-pass of time
        constant T (1: none); ``ff_vel`` (n_joints,) is its state [rad/s], updated in place.
    sp_alpha : float
        Set-point filter of the drive, ``dt / (T + dt)`` (1: none): the servo (PD, integral,
        feed-forward) follows ``ref``, the target smoothed by a first-order low-pass of time
        constant T, instead of the target itself; ``ref`` (n_joints,) is its state [rad].
    dyn_ff : bool
        Model-based torque feed-forward (needs ``feedforward``): ``tau_g`` becomes the inverse
        dynamics of the set point, ``M(q) qdd_ref + C(q, qd_ref) qd_ref + g(q)`` [N m] by RNEA on
        ``P`` (measured q, the feed-forward velocity ``ff_vel`` as qd_ref), instead of ``g(q)``
        alone; ``qdd_ref`` [rad/s^2] is the backward difference of ``ff_vel`` over ``dt``, smoothed
        by ``acc_alpha``. ``kv dt qdd_ref`` is added as well: MuJoCo integrates the actuator's
        damping implicitly, on the velocity at the end of the step, so the step's effective inertia
        is ``M + kv dt`` and the velocity to damp towards is that of the end of the step (without
        this term a 0.6 N m s^2/rad inertia error, ``kv dt qdd_ref / kp`` = 50 µrad per rad/s^2, is left).
    prev_vel : (n_joints,)
        ``ff_vel`` of the previous cycle [rad/s] (updated in place when ``dyn_ff``).
    acc_alpha : float
        ``dt / (T + dt)`` of the first-order low-pass on ``qdd_ref`` (1: none); ``ff_acc``
        (n_joints,) is its state [rad/s^2], updated in place.
    sp2_alpha : float
        Second stage of the set-point filter, ``dt / (T2 + dt)`` (1: none, a first-order filter):
        ``ref2`` (n_joints,) [rad] follows ``ref`` as ``ref`` follows the target, and the servo
        follows ``ref2``. A second-order set point has a continuous velocity for a step of the target,
        hence a bounded ``qdd_ref``.
    r_now : (n_joints,) scratch: this cycle's set point [rad]
    with_coworker : bool
        Move the coworker's mocap bodies each cycle (``table`` ... ``mocap_quat``: the
        compiled script of :class:`~safecobot.sim.Coworker` and views of ``data.mocap_*``).
    sensordata : (nsensordata,) view of ``data.sensordata``
    sensor_log : (n or 0, nsensordata)
        When it has n rows, row k receives ``sensordata`` after cycle k (1 kHz sensor records
        at the cost of a copy).
    """
    t = t0
    nj = target.shape[0]
    log_rows = sensor_log.shape[0] >= n
    for k in range(n):
        if velocity_mode:
            for j in range(nj):
                nxt = target[j] + qd_cmd[j] * dt
                if not (q_min[j] <= nxt <= q_max[j]):
                    return k, j
            for j in range(nj):
                target[j] += qd_cmd[j] * dt
        # The set point and its derivatives first (each joint's arithmetic as before: without the new
        # options the cycle is bit-for-bit the one it was), then the model torques of this state.
        for j in range(nj):
            r = target[j]
            if sp_alpha < 1.0:  # the drive's set-point filter: the servo follows the smoothed target
                ref[j] += sp_alpha * (target[j] - ref[j])
                r = ref[j]
                if sp2_alpha < 1.0:  # its second stage
                    ref2[j] += sp2_alpha * (r - ref2[j])
                    r = ref2[j]
            r_now[j] = r
            if feedforward:
                if sp_alpha < 1.0 or not velocity_mode:
                    v = (r - prev_target[j]) / dt
                else:
                    v = qd_cmd[j]
                prev_target[j] = r
                ff_vel[j] += ff_alpha * (v - ff_vel[j])
                if dyn_ff:
                    a = (ff_vel[j] - prev_vel[j]) / dt
                    prev_vel[j] = ff_vel[j]
                    ff_acc[j] += acc_alpha * (a - ff_acc[j])
        if dyn_ff:
            inverse_dynamics_kernel(P, qpos, ff_vel, ff_acc, gravity, tau_g)
        else:
            gravity_kernel(P, qpos, gravity, tau_g)
        for j in range(nj):
            r = r_now[j]
            bias = tau_g[j]  # torque added to the PD, as a shift of the position target
            if feedforward:
                bias += kv * ff_vel[j]
                if dyn_ff:  # MuJoCo damps the end-of-step velocity: the step's inertia is M + kv dt
                    bias += kv * dt * ff_acc[j]
            if ki > 0.0:
                e = r - qpos[j]
                nxt = integral[j] + e * dt
                lim = integral_max[j]
                if nxt > lim:
                    nxt = lim
                elif nxt < -lim:
                    nxt = -lim
                u = kp * e - kv * qvel[j] + bias + ki * nxt
                if not (abs(u) > tau_max[j] and u * e > 0.0):
                    integral[j] = nxt
                bias += ki * integral[j]
            ctrl[j] = r + bias / kp
        if with_coworker:
            apply_mocap(t, table, t0s, params, ids, work, mocap_pos, mocap_quat)
        _mjlib.mj_step(m_addr, d_addr)
        t += dt
        if log_rows:
            for j in range(sensordata.shape[0]):
                sensor_log[k, j] = sensordata[j]
    return n, -1


# internal API for other packages' kernels (the compiled cell loop steps the twin with it)
__all__ = ["run_cycles"]
