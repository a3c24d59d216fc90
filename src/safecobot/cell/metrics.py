"""Ground-truth metrics of a cell run: distances, contact, ISO/TS 15066 separation, task, speeds.

Computed from the twin's ground truth (:class:`~.twin.TwinTruth`, one row per 10 ms tick), never
from what the controller perceived: ``min_true_distance_m``, ``contact`` (true distance <= 0),
``contact_while_moving`` (contact while any robot point moved faster than 0.01 m/s), the time below the
protective separation distance (:mod:`.ssm` for an unshielded run; for a shielded one the S_p the
shield itself declared, at the true human speed: :func:`declared_ssm_violation`), path deviation, TCP
speed.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kinematics
from ..safety.separation import SeparationMargins, separation_terms
from ..safety.shield import MODES
from .spec import CellSpec
from .ssm import SsmParameters, protective_distance, violation_time


def contact_metrics(d_true, moving) -> dict:
    """``min_true_distance_m``, ``contact`` and ``contact_while_moving`` from true distances [m] and
    the robot-moving flags of the same instants."""
    d = np.asarray(d_true, float)
    mv = np.asarray(moving, bool)
    if d.size == 0:
        return {"min_true_distance_m": math.inf, "contact": False, "contact_while_moving": False}
    touch = d <= 0.0
    return {
        "min_true_distance_m": float(d.min()),
        "contact": bool(touch.any()),
        "contact_while_moving": bool(np.any(touch & mv)),
    }


def ssm_violation(t, d_true, r1, r2, params: SsmParameters | None = None) -> float:
    """Seconds with the true distance below the protective separation distance S_p, the speeds of the
    closest points along their connecting line taken from the ground truth (finite differences)."""
    t, d = np.asarray(t, float), np.asarray(d_true, float)
    if t.size < 2:
        return 0.0
    v_r, v_h = _closest_point_speeds(t, np.asarray(r1, float), np.asarray(r2, float))
    return violation_time(t, d, protective_distance(v_h, v_r, params or SsmParameters()))


def _closest_point_speeds(t, r1, r2) -> tuple[np.ndarray, np.ndarray]:
    """Directed speeds [m/s] of the true closest points along their connecting line: the robot's towards
    the coworker, the coworker's towards the robot (finite differences of the ground truth)."""
    n = r1 - r2
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
    v1, v2 = np.gradient(r1, t, axis=0), np.gradient(r2, t, axis=0)
    return -np.sum(v1 * n, axis=1), np.sum(v2 * n, axis=1)


def declared_ssm_violation(t, d_true, r1, r2, declared, moving, v_h=None) -> float:
    """Seconds with the true distance below the S_p the shield itself declared, at the true human speed
    (the instants of :func:`below_declared_ssm`)."""
    t = np.asarray(t, float)
    return _duration(t, below_declared_ssm(t, d_true, r1, r2, declared, moving, v_h))


def _duration(t: np.ndarray, mask: np.ndarray) -> float:
    """Seconds of the instants ``mask`` of samples at times t (each counts until the next, as in :mod:`.ssm`)."""
    if t.size < 2:
        return 0.0
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    return float(np.sum(dt[mask]))


def below_declared_ssm(t, d_true, r1, r2, declared, moving, v_h=None) -> np.ndarray:
    """Instants (s,) with the true distance below the S_p the shield itself declared, at the true human speed.

    At each ground-truth instant S_p (ISO/TS 15066 5.5.4, :func:`~safecobot.safety.separation_terms`)
    is recomputed from the shield's declared T_r, T_s, B, v_r, C, Z_d, Z_r of that instant's last
    cycle (``declared`` (s, 7) in the order of :data:`~.twin.DECLARED`) with ``v_h`` the true speed of
    the coworker's closest point towards the robot. Only instants with the robot moving count
    (``moving``: a robot point faster than :data:`~.twin.MOVING_POINT_SPEED`): SSM lets the coworker
    come close to a robot at rest. Instants without a declaration (nobody perceived, the loop
    holding the robot still) do not count either. ``v_h`` (s,) [m/s]: the coworker's true speed
    towards the robot where the ground truth has it (``v_h_true`` of :class:`~.twin.WorldTruth`);
    None takes it from finite differences of the closest points ``r2`` (which jump where the
    closest pair changes).
    """
    t, d = np.asarray(t, float), np.asarray(d_true, float)
    dec = np.asarray(declared, float).reshape(len(t), 7) if len(t) else np.zeros((0, 7))
    if t.size < 2:
        return np.zeros(t.size, bool)
    if v_h is None:
        _, v_h = _closest_point_speeds(t, np.asarray(r1, float), np.asarray(r2, float))
    else:
        v_h = np.asarray(v_h, float)
    ok = np.all(np.isfinite(dec), axis=1) & np.asarray(moving, bool)
    s_p = np.full(t.size, -np.inf)
    for key in {tuple(row) for row in dec[ok][:, 4:7]}:
        rows = ok & np.all(dec[:, 4:7] == key, axis=1)
        t_r, t_s, b, v_r = dec[rows, :4].T
        s_p[rows] = separation_terms(v_h[rows], v_r, t_r, t_s, b, SeparationMargins(*key))["s_p"]
    return d < s_p


def path_deviation(spec: CellSpec, tcp: np.ndarray) -> float:
    """Largest distance [m] of the TCP positions (s, 3) from the nominal path (or the hold point)."""
    task = spec.task
    if task.path is None:
        return float(np.max(np.linalg.norm(tcp - np.asarray(task.hold_point, float), axis=1)))
    best = np.full(len(tcp), np.inf)
    for seg in task.path.segments:
        a, b = seg.start, seg.end
        u = b - a
        s = np.clip((tcp - a) @ u / max(u @ u, 1e-12), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(tcp - (a + s[:, None] * u), axis=1))
    return float(best.max())


def hold_time(spec: CellSpec, t, tcp) -> float:
    """A hold-point task's completion time [s] from the first row: the start of the final stretch with the
    TCP within the reach tolerance of the hold point (NaN if it is not there at the end, or the task is
    a path: the loop times those, ``task_time_s`` of :func:`~.loop.loop_metrics`)."""
    task = spec.task
    t, tcp = np.asarray(t, float), np.asarray(tcp, float).reshape(-1, 3)
    if task.path is not None or t.size == 0:
        return math.nan
    near = np.linalg.norm(tcp - np.asarray(task.hold_point, float), axis=1) < task.reach_tolerance
    if not near[-1]:
        return math.nan
    away = np.flatnonzero(~near)
    first = away[-1] + 1 if away.size else 0
    return float(t[first] - t[0])


def truth_metrics(spec: CellSpec, cols: dict, task_completed: bool) -> dict:
    """Every ground-truth metric of a run from :class:`~.twin.TwinTruth` columns.

    ``ssm_violation_s`` is the yardstick of :mod:`.ssm` for an unshielded run and
    :func:`declared_ssm_violation` for a shielded one (the yardstick is then kept as
    ``ssm_yardstick_violation_s``).
    """
    t = np.array(cols["t"])
    tcp = np.array(cols["tcp"])
    perceived = np.array(cols["d_perceived"], dtype=float)
    ssm = SsmParameters()
    metrics = {
        **contact_metrics(cols["d_true"], cols["moving"]),
        "min_perceived_distance_m": float(np.nanmin(perceived)) if np.isfinite(perceived).any() else math.inf,
        "task_completed": bool(task_completed),
        "path_deviation_max_m": path_deviation(spec, tcp),
        "tcp_speed_max_mps": float(np.max(cols["speed"])),
        "ssm_violation_s": ssm_violation(t, cols["d_true"], cols["r1"], cols["r2"], ssm),
        "ssm_parameters": ssm.as_dict(),
    }
    if spec.task.path is None:  # a path's completion is timed by the loop
        metrics["task_time_s"] = hold_time(spec, t, tcp)
    if spec.shield.mode != "off" and cols.get("declared"):
        below = below_declared_ssm(
            t, cols["d_true"], cols["r1"], cols["r2"], cols["declared"], cols["moving"], cols.get("v_h_true")
        )
        sm = np.asarray(cols["shield_mode"])
        braking = (sm == MODES.index("braking")) | (sm == MODES.index("stopped"))
        metrics.update(
            {
                "ssm_yardstick_violation_s": metrics["ssm_violation_s"],
                "ssm_violation_s": _duration(t, below),
                "ssm_violation_braking_s": _duration(t, below & braking),
                "ssm_violation_retreat_s": _duration(t, below & np.asarray(cols["retreating"], bool)),
            }
        )
    if cols["d_fixture"]:
        metrics.update(
            {
                "min_fixture_distance_m": float(np.min(cols["d_fixture"])),
                "fixture_contact": bool(np.min(cols["d_fixture"]) <= 0.0),
            }
        )
    return metrics


def record_columns(record, model, every: int = 10) -> dict:
    """Columns like :class:`~.twin.TwinTruth`'s from the loop's own record (a real cell has no ground
    truth): ``t``, ``tcp`` (measured joints through the model), ``goal``, ``d_perceived``, ``speed``
    (TCP speed from successive measured TCP positions [m/s]), every ``every``-th cycle."""
    t = record.column("t")[::every]
    q = record.column("q")[::every]
    tcp = np.array([kinematics.tcp_pose(model, qi)[:3, 3] for qi in q]) if len(q) else np.zeros((0, 3))
    speed = np.zeros(len(t))
    if len(t) > 1:
        speed[1:] = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    return {
        "t": list(t),
        "tcp": list(tcp),
        "goal": list(record.column("goal")[::every]),
        "d_perceived": list(record.column("d_perceived")[::every]),
        "speed": list(speed),
        "d_fixture": [],
    }


def measured_metrics(spec: CellSpec, cols: dict, task_completed: bool) -> dict:
    """The metrics a real cell can give without ground truth (from :func:`record_columns`)."""
    perceived = np.array(cols["d_perceived"], dtype=float)
    tcp = np.array(cols["tcp"])
    metrics = {
        "min_perceived_distance_m": float(np.nanmin(perceived)) if np.isfinite(perceived).any() else math.inf,
        "task_completed": bool(task_completed),
        "path_deviation_max_m": path_deviation(spec, tcp) if len(tcp) else math.nan,
        "tcp_speed_max_mps": float(np.max(cols["speed"])) if cols["speed"] else 0.0,
    }
    if spec.task.path is None:
        metrics["task_time_s"] = hold_time(spec, cols["t"], tcp)
    return metrics


def task_completed(spec: CellSpec, state_machine, tcp_last) -> bool:
    """The path's state machine completed, or the TCP is at the hold point (within the reach tolerance)."""
    if state_machine is not None:
        return bool(state_machine.completed)
    hold = np.asarray(spec.task.hold_point, float)
    return bool(np.linalg.norm(np.asarray(tcp_last, float) - hold) < spec.task.reach_tolerance)


__all__ = [
    "below_declared_ssm",
    "contact_metrics",
    "declared_ssm_violation",
    "hold_time",
    "measured_metrics",
    "path_deviation",
    "record_columns",
    "ssm_violation",
    "task_completed",
    "truth_metrics",
]
