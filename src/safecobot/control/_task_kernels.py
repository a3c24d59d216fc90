"""The compiled step of the task state machine (thesis Alg. 3.4) on packed path arrays.

:class:`~safecobot.control.TaskStateMachine` keeps its whole state in three float64 arrays and
calls these kernels every cycle; a compiled control loop calls the same kernels on the same
arrays, so the Python object and such a loop run identical arithmetic.

Arrays
------
``path`` (m, PATH_COLS), one row per segment: start (3), end (3), unit direction (3) [m], length
[m], goal speed [m/s], avoidance flag (1/0), arc length of the path before the segment [m]. The
lengths and directions are computed once in Python (``Segment.length``, ``Segment.direction``)
so that every consumer sees the same numbers.

``params`` (PARAM_LEN,): reach tolerance [m], safety distance [m] (used when the flag next to it
is 1; otherwise the controller's own zone test decides), pause on inactive segments (1/0), total
path length [m].

``state`` (STATE_LEN,): segment index, arc length of the goal along it [m], phase code
(MOVING, PAUSED, REACHING, COMPLETED), completed (1/0), human in zone (1/0), switched (1/0).
"""

from __future__ import annotations

import math

from numba import njit

from . import _kernels as K

# ------------------------------------------------------------------------------ path table columns
P_START, P_END, P_DIR, P_LEN, P_SPEED, P_AVOID, P_BEFORE = 0, 3, 6, 9, 10, 11, 12
PATH_COLS = 13
# -------------------------------------------------------------------------------------- parameters
C_REACH, C_SAFETY, C_USE_SAFETY, C_PAUSE_INACTIVE, C_TOTAL = 0, 1, 2, 3, 4
PARAM_LEN = 5
# ------------------------------------------------------------------------------------------- state
S_SEGMENT, S_ARC, S_PHASE, S_COMPLETED, S_IN_ZONE, S_SWITCHED = 0, 1, 2, 3, 4, 5
STATE_LEN = 6
#: Phase codes of ``state[S_PHASE]`` (the state machine names them "moving", "paused", ...).
PH_MOVING, PH_PAUSED, PH_REACHING, PH_COMPLETED = 0, 1, 2, 3


@njit(cache=True, inline="always")
def task_goal(path, state, goal):
    """Write the goal point (3,) of the current state: the point at the goal's arc length on the
    current segment, ``start + clip(arc, 0, length) direction``, or the path's end once completed."""
    if state[S_COMPLETED] != 0.0:
        last = path.shape[0] - 1
        for j in range(3):
            goal[j] = path[last, P_END + j]
        return
    i = int(state[S_SEGMENT])
    s = min(max(state[S_ARC], 0.0), path[i, P_LEN])
    for j in range(3):
        goal[j] = path[i, P_START + j] + s * path[i, P_DIR + j]


@njit(cache=True, inline="always")
def _next_segment(path, state):
    m = path.shape[0]
    i = int(state[S_SEGMENT])
    if i + 1 >= m:
        state[S_COMPLETED] = 1.0
        state[S_PHASE] = PH_COMPLETED
        state[S_ARC] = path[m - 1, P_LEN]
        return
    state[S_SEGMENT] = i + 1
    state[S_ARC] = 0.0
    state[S_PHASE] = PH_MOVING
    state[S_SWITCHED] = 1.0 if path[i + 1, P_AVOID] != path[i, P_AVOID] else 0.0


@njit(cache=True, inline="always")
def task_advance(path, params, state, dt, zone, has_tcp, tx, ty, tz, goal):
    """One cycle of Alg. 3.4 (see :mod:`safecobot.control.state_machine`); writes the next goal.

    ``zone``: the safety-zone test of this cycle; ``has_tcp``: whether ``(tx, ty, tz)``, the TCP
    [m], is known (without it the next segment starts as soon as the goal reaches the end).
    The TCP has reached a segment end when ``sqrt(dx^2 + dy^2 + dz^2) <= reach tolerance``.
    """
    state[S_IN_ZONE] = 1.0 if zone else 0.0
    state[S_SWITCHED] = 0.0
    if state[S_COMPLETED] != 0.0:
        state[S_PHASE] = PH_COMPLETED
    else:
        i = int(state[S_SEGMENT])
        length = path[i, P_LEN]
        hold = zone and (path[i, P_AVOID] != 0.0 or params[C_PAUSE_INACTIVE] != 0.0)
        if state[S_ARC] < length:
            if hold:
                state[S_PHASE] = PH_PAUSED
            else:
                state[S_ARC] = min(state[S_ARC] + path[i, P_SPEED] * dt, length)
                state[S_PHASE] = PH_MOVING
        if state[S_ARC] >= length:
            state[S_PHASE] = PH_REACHING
            reached = True
            if has_tcp:
                dx = tx - path[i, P_END]
                dy = ty - path[i, P_END + 1]
                dz = tz - path[i, P_END + 2]
                reached = math.sqrt(dx * dx + dy * dy + dz * dz) <= params[C_REACH]
            if reached:
                _next_segment(path, state)
    task_goal(path, state, goal)


@njit(cache=True, inline="always")
def zone_of(params, in_zone, d_min):
    """The safety-zone test: ``d_min < safety distance`` when one is set, else the controller's flag."""
    if params[C_USE_SAFETY] != 0.0:
        return d_min < params[C_SAFETY]
    return in_zone


@njit(cache=True)
def task_step_kernel(path, params, state, dt, zone, has_tcp, tcp, goal):
    """:func:`task_advance` with the zone test given and the TCP (3,) as an array (read when ``has_tcp``)."""
    task_advance(path, params, state, dt, zone, has_tcp, tcp[0], tcp[1], tcp[2], goal)


@njit(cache=True)
def task_step_info_kernel(path, params, state, dt, info, goal):
    """:func:`task_advance` fed by an avoidance controller's info block (``AvoidanceInfo``'s buffer):
    its zone flag or d_min (:func:`zone_of`) and its EEF as the TCP. What a compiled loop calls."""
    zone = zone_of(params, info[K.I_IN_ZONE] != 0.0, info[K.I_DMIN])
    task_advance(path, params, state, dt, zone, True, info[K.I_EEF], info[K.I_EEF + 1], info[K.I_EEF + 2], goal)


@njit(cache=True)
def task_goal_kernel(path, state, goal):
    """:func:`task_goal` as a callable kernel (after a reset)."""
    task_goal(path, state, goal)


@njit(cache=True, inline="always")
def task_active(path, state):
    """The avoidance flag of the current segment (``TaskStateMachine.avoidance_active``)."""
    return path[int(state[S_SEGMENT]), P_AVOID] != 0.0


#: Layout of ``cycle`` in :func:`control_cycle`: d_min [m] and the safety-zone flag of the
#: controller (``AvoidanceInfo.d_min``, ``in_safety_zone``), the zone test the task used (1/0).
CY_DMIN, CY_IN_ZONE, CY_TASK_ZONE = 0, 1, 2
CYCLE_LEN = 3


@njit(cache=True, inline="always")
def control_cycle(
    P, tcp, caps, block, info, q, qd, g, active, human, hvel, has_task, path, params, state, goal, goal_pauses, dt,
    out, cycle,
):  # fmt: skip
    """One cycle of the thesis controller on its task: what ``AvoidanceController.step`` followed by
    ``TaskStateMachine.step`` do, in one compiled call (the same kernels, the same order).

    ``g`` (3,), ``active``: the goal and mode of this cycle (the state machine's ``goal`` and
    :func:`task_active` with a task, else the hold point and True). ``block``, ``info``: the
    controller's buffer and its info section (``AvoidanceController.kernel_arrays``); ``path``,
    ``params``, ``state``, ``goal``: the state machine's arrays (``TaskStateMachine.kernel_arrays``),
    stepped when ``has_task``. With ``goal_pauses`` the zone test is the controller's
    (:func:`zone_of`), without it the goal never pauses (``step(dt, in_zone=False, tcp=info.eef)``);
    the controller's EEF is the TCP. Writes the command into ``out`` (n,) and ``cycle``
    (CYCLE_LEN,); returns the controller's status (non-zero: the state machine did not step).
    """
    status = K.avoidance_step_kernel(P, tcp, caps, block, q, qd, g, human, hvel, 1 if active else 0, out)
    cycle[CY_DMIN] = info[K.I_DMIN]
    cycle[CY_IN_ZONE] = info[K.I_IN_ZONE]
    if status != 0:
        return status
    zone = zone_of(params, info[K.I_IN_ZONE] != 0.0, info[K.I_DMIN]) if goal_pauses else False
    cycle[CY_TASK_ZONE] = 1.0 if zone else 0.0
    if has_task:
        task_advance(path, params, state, dt, zone, True, info[K.I_EEF], info[K.I_EEF + 1], info[K.I_EEF + 2], goal)
    return status


# internal API for other packages' kernels (the compiled cell loop steps the task with these)
__all__ = [
    "PARAM_LEN",
    "PATH_COLS",
    "STATE_LEN",
    "S_SEGMENT",
    "S_ARC",
    "S_PHASE",
    "S_COMPLETED",
    "S_IN_ZONE",
    "S_SWITCHED",
    "PH_MOVING",
    "PH_PAUSED",
    "PH_REACHING",
    "PH_COMPLETED",
    "task_advance",
    "task_goal",
    "zone_of",
    "task_step_info_kernel",
    "control_cycle",
    "task_active",
    "CY_DMIN",
    "CY_IN_ZONE",
    "CY_TASK_ZONE",
    "CYCLE_LEN",
]
