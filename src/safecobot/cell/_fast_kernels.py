"""The compiled chunk of the cell loop on the twin: m control cycles of controller, task and twin in one call.

Between two perception updates (an IMU sample, a laser scan) or logging ticks nothing the Python
loop does per cycle needs Python: read the twin's joints, run the thesis controller (sec. 3.3.5)
and the task state machine (Alg. 3.4) on the perceived coworker of the last update, check the
command as ``TwinRobot.command_joint_velocities`` does, and run ``TwinRobot.step``'s cycle
(velocity integration with the joint limit check, servo, coworker, ``mj_step``).
:func:`run_chunk` does exactly that m times (the same kernels in the same order as the Python
objects call them, so the results are bit-for-bit those of the Python loop) and records every
cycle.

Record row (``record_columns(n)`` wide): time at the cycle's start [s], perception ready (1/0),
then ``control_cycle``'s ``cycle`` (mode, d_min [m] (NaN when not ready), zone test, goal used
(3) [m]), the joint velocity command (n) [rad/s], and the joint positions (n) [rad] and velocities
(n) [rad/s] after the cycle.

Status (``status[0]``): OK; the controller's status (``status[1]`` the cycle); ``SPEED`` (a command
above ``qd_max`` or not finite: ``command_joint_velocities`` would refuse it); ``JOINT`` (the
velocity integration would leave a joint limit, ``status[2]`` the joint). On a non-zero status the
cycle it names did not run (no command was applied), so the caller can repeat that cycle's
Python calls to raise their typed errors.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..control._task_kernels import CY_ACTIVE, CY_DMIN, CYCLE_LEN, control_cycle
from ..sim._cycle_kernel import run_cycles

#: Tolerance of the sensors' sample clocks (``SampleClock.EPS``): a sample is due at ``t + EPS >= t_due``.
CLOCK_EPS = 1e-9
#: Record columns before the joint vectors.
R_T, R_READY, R_CYCLE = 0, 1, 2
R_QD = R_CYCLE + CYCLE_LEN
#: Status codes beyond the controller's (which are safecobot._kernel_call.Status values < 64).
SPEED, JOINT = 64, 65


def record_columns(n: int) -> int:
    """Width of a record row for an n-joint robot."""
    return R_QD + 3 * n


@njit(cache=True)
def run_chunk(
    m,
    t_stop,
    dt,
    t0,
    ready,
    P,
    tcp,
    caps,
    block,
    info,
    human,
    hvel,
    has_task,
    path,
    params,
    state,
    goal,
    hold,
    goal_pauses,
    qd_cmd,
    qd_max,
    tw,
    rec,
    row0,
    status,
):
    """Run up to ``m`` cycles from time ``t0`` (= ``data.time``), stopping before the first cycle whose
    start time t has ``t + CLOCK_EPS >= t_stop`` (a sensor sample due); returns the cycles run.

    ``ready``: the perception is fresh (else the command is zero: stand still). ``P`` ... ``info``:
    the controller's arrays; ``human`` (k, 7), ``hvel`` (k, 2, 3): the perceived coworker;
    ``has_task`` ... ``goal_pauses``: see ``control_cycle``; ``qd_cmd`` (n,): the loop's command
    buffer; ``qd_max`` (n,): the speed limits of ``command_joint_velocities``; ``tw``: the twin's
    ``TwinRobot.compiled_cycle_args()``; ``rec``: the record (rows ``row0`` on); ``status`` (3,) int64.
    """
    status[0] = 0
    n = qd_cmd.shape[0]
    qpos, qvel, twin_cmd = tw[9], tw[12], tw[4]
    cycle = np.zeros(CYCLE_LEN)  # control_cycle's outputs
    t = t0
    for k in range(m):
        if t + CLOCK_EPS >= t_stop:
            return k
        if ready:
            st = control_cycle(
                P, tcp, caps, block, info, qpos, qvel, human, hvel, has_task, path, params, state, goal, hold,
                goal_pauses, dt, qd_cmd, cycle,
            )  # fmt: skip
            if st != 0:
                status[0], status[1] = st, k
                return k
        else:
            for j in range(n):
                qd_cmd[j] = 0.0
            cycle[:] = 0.0
            cycle[CY_ACTIVE] = 0.0
            cycle[CY_DMIN] = math.nan
        # TwinRobot.command_joint_velocities: finite and within qd_max, else refused
        for j in range(n):
            if not (math.isfinite(qd_cmd[j]) and abs(qd_cmd[j]) <= qd_max[j]):
                status[0], status[1], status[2] = SPEED, k, j
                return k
        for j in range(n):
            twin_cmd[j] = qd_cmd[j]
        # TwinRobot.step(): one cycle in velocity mode, sensors evaluated
        _, joint = run_cycles(
            tw[0], tw[1], 1, dt, t, tw[2], tw[3], twin_cmd, True, tw[5], tw[6], tw[7], tw[8], qpos, tw[10],
            tw[11], qvel, tw[13], tw[14], tw[15], tw[16], tw[17], tw[18], tw[19], tw[20], tw[21], tw[22],
            tw[23], tw[24], tw[25], tw[26], tw[27], tw[28], tw[29], tw[30], tw[31], tw[32], tw[33], tw[34],
            tw[35], tw[36], tw[37], tw[38], tw[39], tw[40],
        )  # fmt: skip
        if joint >= 0:
            status[0], status[1], status[2] = JOINT, k, joint
            return k
        r = row0 + k
        rec[r, R_T] = t
        rec[r, R_READY] = 1.0 if ready else 0.0
        for j in range(CYCLE_LEN):
            rec[r, R_CYCLE + j] = cycle[j]
        for j in range(n):
            rec[r, R_QD + j] = qd_cmd[j]
            rec[r, R_QD + n + j] = qpos[j]
            rec[r, R_QD + 2 * n + j] = qvel[j]
        t += dt
    return m


__all__ = ["run_chunk", "record_columns", "CLOCK_EPS", "SPEED", "JOINT", "R_T", "R_READY", "R_CYCLE", "R_QD"]
