"""The compiled chunk of the cell loop on the twin: m control cycles of controller, task and twin in one call.

Between two perception updates (an IMU sample, a laser scan), staleness changes and observer ticks,
nothing :meth:`CellLoop.cycle <safecobot.cell.loop.CellLoop.cycle>` does needs Python: read the
twin's joints, run the thesis controller (sec. 3.3.5) and the task state machine (Alg. 3.4) on the
coworker of the last perception update (or stand still while the perception is not ready), check
the command as ``TwinRobot.command_joint_velocities`` does, and run ``TwinRobot.step``'s cycle
(velocity integration with the joint limit check, servo, coworker, ``mj_step`` with the sensors).
:func:`run_chunk` does exactly that, cycle after cycle, with the same kernels in the same order as
the Python objects, so every number equals the Python loop's to the last bit, and writes each
cycle into the loop's :class:`~safecobot.cell.record.CycleRecord` columns.

A chunk stops *before* the first cycle at which the Python loop would do something else: a sensor
sample falls due (``t + CLOCK_EPS >= due``, as ``SampleClock.is_due``), or the stale source the loop
would find there (``CellLoop._check_sources``: after the calibration, the scanner's then the IMUs'
newest sample older than its ``stale_after``) differs from the chunk's; and *after* the cycle that
reaches the end of the run (``data.time >= t_end``).

Status (``status[0]``): OK; the controller's status (a ``safecobot._kernel_call.Status``, < 64);
``SPEED`` (a command ``command_joint_velocities`` would refuse: not finite or above ``qd_max``);
``JOINT`` (``step()`` would refuse it: the velocity integration leaves a joint limit, ``status[2]``
the joint). ``status[1]`` is the cycle (from the chunk's start); that cycle is not recorded and the
twin has not run it (the controller and the task did step, as in the Python loop before the
refusal), so the caller can repeat its Python calls to raise their typed errors.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, types

from ..control._task_kernels import CY_DMIN, CY_IN_ZONE, CYCLE_LEN, control_cycle, task_active
from ..sim._cycle_kernel import run_cycles

#: Tolerance of the sensors' sample clocks (``SampleClock.EPS``): a sample is due at ``t + EPS >= due``.
CLOCK_EPS = 1e-9
#: Status codes beyond the controller's.
SPEED, JOINT = 64, 65
#: Stale-source codes (``CellLoop._check_sources``): none, the laser scanner, the IMU stream.
FRESH, STALE_SCANNER, STALE_IMUS = 0, 1, 2

# Typed Any: Numba's ExternalFunction declares the call of its typing template, not of the C function.
#: int clock_gettime(clockid_t, struct timespec *): the controller's step time, as the Python loop measures it.
_clock_gettime: Any = types.ExternalFunction("clock_gettime", types.int32(types.int32, types.voidptr))


@njit(cache=True, inline="always")
def stale_code(t, cal_end, latest, stale_after):
    """``CellLoop._check_sources`` at loop time t: which source is stale (``latest`` (2,): the newest
    scan's and IMU reading's times, -inf for none; ``stale_after`` (2,) their limits [s])."""
    if t >= cal_end:
        if t - latest[0] > stale_after[0]:
            return STALE_SCANNER
        if t - latest[1] > stale_after[1]:
            return STALE_IMUS
    return FRESH


@njit(cache=True, inline="always")
def _now_us(clock, ts):
    _clock_gettime(clock, ts.ctypes.data)
    return ts[0] * 1e6 + ts[1] * 1e-3


@njit(cache=True)
def run_chunk(
    m,
    dt,
    t0,
    t_end,
    due,
    latest,
    stale_after,
    cal_end,
    stale,
    ready,
    mode,
    clock,
    ts,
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
    t_prev,
    c_t,
    c_period,
    c_q,
    c_qd,
    c_goal,
    c_d,
    c_zone,
    c_active,
    c_mode,
    c_us,
    row0,
    status,
):
    """Run up to ``m`` cycles from loop time ``t0`` (= ``data.time``); returns the cycles run.

    ``t_end``: the run ends after the cycle at whose end ``data.time >= t_end``. ``due`` (2,): the
    scanner's and the IMUs' next sample times [s]; ``latest``, ``stale_after``, ``cal_end``: see
    :func:`stale_code`, ``stale`` its value at the chunk's start; ``ready``: act on the perception
    (else stand still); ``mode``: the record's mode of these cycles; ``clock``: the clock id of
    ``clock_gettime`` (``time.CLOCK_MONOTONIC``), ``ts`` (2,) int64 scratch. ``P`` ... ``info``: the
    controller's arrays; ``human`` (k, 7), ``hvel`` (k, 2, 3): the perceived coworker; ``has_task``
    ... ``goal_pauses``: see ``control_cycle``; ``qd_cmd`` (n,): the loop's command buffer;
    ``qd_max`` (n,): the limits of ``command_joint_velocities``; ``tw``: the twin's
    ``TwinRobot.compiled_cycle_args()``; ``t_prev``: the start time of the cycle before (NaN for
    none); ``c_*``: the record's columns t, period, q, qd_cmd, goal, d_perceived, in_zone, active,
    mode, control_us, written from row ``row0``; ``status`` (3,) int64.
    """
    status[0] = 0
    n = qd_cmd.shape[0]
    qpos, qvel, twin_cmd = tw[9], tw[12], tw[4]
    cycle = np.zeros(CYCLE_LEN)  # control_cycle's outputs
    t = t0
    for k in range(m):
        if t + CLOCK_EPS >= due[0] or t + CLOCK_EPS >= due[1] or stale_code(t, cal_end, latest, stale_after) != stale:
            return k
        r = row0 + k
        active = task_active(path, state) if has_task else True
        g = goal if has_task else hold
        c_t[r] = t
        c_period[r] = t - t_prev  # CellLoop.cycle: the time since the previous cycle's start (NaN first)
        for j in range(n):
            c_q[r, j] = qpos[j]
        for j in range(3):
            c_goal[r, j] = g[j]
        if ready:
            u0 = _now_us(clock, ts)
            st = control_cycle(
                P, tcp, caps, block, info, qpos, qvel, g, active, human, hvel, has_task, path, params, state, goal,
                goal_pauses, dt, qd_cmd, cycle,
            )  # fmt: skip
            c_us[r] = _now_us(clock, ts) - u0
            if st != 0:
                status[0], status[1] = st, k
                return k
            c_d[r] = cycle[CY_DMIN]
            c_zone[r] = cycle[CY_IN_ZONE] != 0.0
        else:  # stand still: never act on an old or missing pose
            for j in range(n):
                qd_cmd[j] = 0.0
            c_d[r] = math.nan
            c_zone[r] = False
            c_us[r] = math.nan
        c_active[r] = active
        c_mode[r] = mode
        # TwinRobot.command_joint_velocities: finite and within qd_max, else refused
        for j in range(n):
            if not (math.isfinite(qd_cmd[j]) and abs(qd_cmd[j]) <= qd_max[j]):
                status[0], status[1], status[2] = SPEED, k, j
                return k
        for j in range(n):
            twin_cmd[j] = qd_cmd[j]
            c_qd[r, j] = qd_cmd[j]
        # TwinRobot.step(): one cycle in velocity mode, the sensors evaluated
        _, joint = run_cycles(
            tw[0], tw[1], 1, dt, t, tw[2], tw[3], twin_cmd, True, tw[5], tw[6], tw[7], tw[8], qpos, tw[10],
            tw[11], qvel, tw[13], tw[14], tw[15], tw[16], tw[17], tw[18], tw[19], tw[20], tw[21], tw[22],
            tw[23], tw[24], tw[25], tw[26], tw[27], tw[28], tw[29], tw[30], tw[31], tw[32], tw[33], tw[34],
            tw[35], tw[36], tw[37], tw[38], tw[39], tw[40],
        )  # fmt: skip
        if joint >= 0:
            status[0], status[1], status[2] = JOINT, k, joint
            return k
        t_prev = t
        t += dt  # data.time, as MuJoCo advances it
        if t >= t_end:
            return k + 1
    return m


__all__ = ["run_chunk", "stale_code", "CLOCK_EPS", "SPEED", "JOINT", "FRESH", "STALE_SCANNER", "STALE_IMUS"]
