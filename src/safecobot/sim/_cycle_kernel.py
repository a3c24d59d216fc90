"""Numba kernel of the twin's control cycles: servo target, coworker mocap and ``mj_step``, n times.

One Python call runs n 1 ms cycles of exactly what :meth:`TwinRobot.step` does per cycle in
Python (velocity-command integration with the joint-limit check, joint target to the position
servos, the coworker moved to the cycle's time, one physics step). Python costs ~10 µs a
cycle; MuJoCo's step of the cell ~11 µs; so this is what lets the cell run 50x faster than
real time.
"""

from __future__ import annotations

from numba import njit

from ..dynamics._rnea_kernels import gravity_kernel
from . import _mjlib
from ._coworker_kernels import apply_mocap


@njit(cache=True)
def run_cycles(m_addr, d_addr, n, dt, t0, ctrl, target, qd_cmd, velocity_mode, q_min, q_max,
               P, gravity, qpos, kp, tau_g,
               with_coworker, table, t0s, params, ids, work, mocap_pos, mocap_quat, sensordata, sensor_log):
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
        compensation), saturated as a whole at ``tau_max`` by the actuator's force range.
    tau_g : (n_joints,) scratch for g(q) [N m]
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
        gravity_kernel(P, qpos, gravity, tau_g)
        for j in range(nj):
            ctrl[j] = target[j] + tau_g[j] / kp
        if with_coworker:
            apply_mocap(t, table, t0s, params, ids, work, mocap_pos, mocap_quat)
        _mjlib.mj_step(m_addr, d_addr)
        t += dt
        if log_rows:
            for j in range(sensordata.shape[0]):
                sensor_log[k, j] = sensordata[j]
    return n, -1
