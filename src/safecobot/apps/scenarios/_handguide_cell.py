"""The closed loop behind the hand-guiding scenarios (thesis sec. 4.1.10 tests 2-3, sec. 4.2.3) on the twin.

Every 1 ms cycle the simulated operator (:mod:`safecobot.sim.operator`) pushes on the handle (a
twin hook, before the physics step); the controller reads what a real one would, the measured joint
positions, the flange F/T sensor and the external joint torques, and streams joint positions. The
metrics use the twin's ground truth (TCP from the measured joints, MuJoCo contact forces) and the
simulated accelerometer at the TCP, gravity-compensated as in Appendix C after a calibration on
the twin.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ... import kinematics, robots
from ...control.handguide import (
    ContactConfig,
    ContactHandGuiding,
    HandGuidingTool,
    JointAdmittanceConfig,
    JointAdmittanceHandGuiding,
    PreciseHandGuiding,
    PreciseHandGuidingConfig,
)
from ...errors import JointLimitError
from ...perception.accelerometer import calibrate_mounting, compensate_gravity
from ...sim import PRECISION_SERVO, CellLayout, EefAccelerometer, ToolLoad, TwinRobot
from ...sim.operator import SimulatedOperator
from .._progress import Bar, bar, warm_up_text

HANDLE = 0.12  # handle (TCP) beyond the media flange along z [m]
TOOL = ToolLoad(1.2, (0.0, 0.0, -0.05), np.diag([4e-3, 4e-3, 2e-3]))  # handle + tool, COM 5 cm above the handle
#: The metrics every hand-guiding scenario reports for its main controller.
SCENARIO_KEYS = (
    "offaxis_deviation_max_mm",
    "offaxis_deviation_push_max_mm",
    "orientation_drift_max_deg",
    "vibration_max_mps2",
    "vibration_rms_mps2",
    "joint_acc_max_radps2",
    "joint_jerk_rms_radps3",
    "contact_force_max_n",
    "joint_limit_violations",
    "cycle_us_p50",
    "cycle_us_p99",
    "limit_warning_s",
    "simulated_s",
)
WARNING_OUTPUT = 0  # digital output driven by limit_warning (the thesis' yellow light)
WARMUP = 0.3  # s of holding q0 before the trial (sensor transients of the start)
SETTLE = 0.25  # s after a stroke's release still counted in its deviation
#: The twin's joint servos as an industrial position-controlled joint (:data:`safecobot.sim.PRECISION_SERVO`:
#: PD + integral, velocity and model-based torque feed-forward, second-order set-point filter): every
#: controller of the scenarios (precise, contact, joint-level baseline) runs on this servo.
SERVO = PRECISION_SERVO


def cell_layout(**kw) -> CellLayout:
    """The hand-guiding cell: :data:`SERVO` plus ``kw`` (obstacles ...)."""
    return CellLayout(**{**SERVO, **kw})


def hand_model():
    T = np.eye(4)
    T[2, 3] = HANDLE
    return robots.iiwa14("media_flange_electric", tool=T)


def start_configuration(model, point, q_hint=None) -> np.ndarray:
    """Joints with the TCP at ``point`` pointing straight down (the home orientation)."""
    q_hint = robots.HOME if q_hint is None else q_hint
    T = kinematics.tcp_pose(model, robots.HOME)
    T[:3, 3] = point
    return kinematics.inverse(model, T, q_hint).q


@dataclass
class Trial:
    """One run of one controller under one operator."""

    kind: str  # "precise", "joint" or "contact"
    strokes: tuple
    q0: np.ndarray
    seed: int
    layout: CellLayout = field(default_factory=cell_layout)
    max_time: float = 30.0
    precise_config: PreciseHandGuidingConfig = field(default_factory=PreciseHandGuidingConfig)
    contact_config: ContactConfig = field(default_factory=ContactConfig)


def calibrate_accelerometer(model, seed: int) -> np.ndarray:
    """Appendix C on the twin: read the accelerometer at rest with the EEF x axis, then y axis, up."""
    readings = []
    for axis in (0, 1):
        T = np.eye(4)
        T[:3, 3] = (0.3, 0.0, 0.8)
        # EEF axis `axis` along +z of the base, the EEF z axis pointing away from the robot (+x)
        T[:3, :3] = (
            np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
            if axis == 0
            else np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        )
        q = kinematics.inverse(model, T, robots.HOME).q
        twin = TwinRobot(model, cell_layout(), tool=TOOL, q0=q)
        twin.command_joint_positions(q)
        twin.step(600)
        acc = EefAccelerometer(twin.mj, seed=seed + 7 + axis)
        samples = []
        for _ in range(200):
            twin.step()
            samples.append(acc.read(twin.data).acc)
        readings.append(np.mean(samples, axis=0))
    return calibrate_mounting(readings[0], readings[1])


def _contact_force(twin, robot_geoms, obstacle_geoms, buf) -> float:
    import mujoco

    d = twin.data
    total = 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if (g1 in robot_geoms and g2 in obstacle_geoms) or (g2 in robot_geoms and g1 in obstacle_geoms):
            mujoco.mj_contactForce(twin.mj, d, i, buf)
            total += float(np.linalg.norm(buf[:3]))
    return total


def run_trial(trial: Trial, progress: Bar | None = None, name: str = "") -> dict:
    """Simulate one trial; returns the per-cycle log as arrays.

    ``progress`` (a :func:`~safecobot.apps._progress.bar` over the trial's ``max_time``) is advanced
    every 0.5 s simulated and, once the first cycle has run (on a first run it compiles the
    controller's kernels), described as ``name``.
    """
    model = hand_model()
    op = SimulatedOperator(trial.strokes, seed=trial.seed)
    twin = TwinRobot(model, trial.layout, tool=TOOL, q0=trial.q0)
    twin.command_joint_positions(trial.q0)
    twin.step(int(round(WARMUP / twin.period)))  # the servos take the load before anyone reads a sensor
    twin.data.time = 0.0
    twin.hooks = (op.apply,)
    tool = HandGuidingTool.at_flange(model, TOOL.mass, TOOL.com)
    joint: JointAdmittanceHandGuiding | None = None
    precise: PreciseHandGuiding | None = None
    contact: ContactHandGuiding | None = None
    if trial.kind == "joint":
        joint = JointAdmittanceHandGuiding(model, JointAdmittanceConfig(dt=twin.period))
        joint.reset(trial.q0)
    else:
        precise = PreciseHandGuiding(model, tool, trial.precise_config)
        if trial.kind == "contact":
            config = dataclasses.replace(
                trial.contact_config, modeled_payload_mass=TOOL.mass, modeled_payload_com_tcp=TOOL.com
            )
            contact = ContactHandGuiding(precise, config)
            contact.reset(trial.q0)
        else:
            precise.reset(trial.q0)
    acc = EefAccelerometer(twin.mj, seed=trial.seed + 101)
    robot_geoms = {i for i in range(twin.mj.ngeom) if (twin.mj.geom(i).name or "").startswith("robot_")}
    obstacle_geoms = {i for i in range(twin.mj.ngeom) if (twin.mj.geom(i).name or "").startswith("obstacle_")}
    cbuf = np.zeros(6)
    keys = (
        "t",
        "q",
        "q_cmd",
        "tcp",
        "R",
        "acc",
        "stroke",
        "phase",
        "f_op",
        "f_meas",
        "group",
        "alpha",
        "warning",
        "tau_ext",
        "tau_c",
        "qd_n",
        "contact_n",
        "step_us",
        "refused",
    )
    log: dict[str, list] = {k: [] for k in keys}
    steps = int(round(trial.max_time / twin.period))
    refused = 0
    for k in range(steps):
        t = twin.time()
        q = twin.joint_positions()
        w = twin.flange_wrench()
        info_f, alpha, warning, tau_c, qd_n = np.zeros(3), 1.0, False, np.zeros(model.n), np.zeros(model.n)
        group = 0
        tau = None if trial.kind == "precise" else twin.external_torques()
        hand = None
        c0 = time.perf_counter()  # the controller's cycle (the backend's sensor reads are not part of it)
        if joint is not None:
            q_cmd, _ = joint.step(q, tau, t=t, tau_time=t)
            step_us = 1e6 * (time.perf_counter() - c0)
        elif contact is not None:
            q_cmd, cinfo = contact.step(q, w, tau, t=t, wrench_time=t, tau_time=t)
            step_us = 1e6 * (time.perf_counter() - c0)
            hand, tau_c, qd_n = cinfo.hand, cinfo.tau_c, cinfo.qd_n
        else:
            assert precise is not None
            q_cmd, hand = precise.step(q, w, t=t, wrench_time=t)
            step_us = 1e6 * (time.perf_counter() - c0)
        if hand is not None:
            info_f, alpha, warning, group = hand.f_b, hand.alpha, hand.limit_warning, hand.group
        try:
            twin.command_joint_positions(q_cmd)
        except JointLimitError:
            refused += 1
        twin.set_digital_output(WARNING_OUTPUT, bool(warning))
        twin.step()
        q_after = twin.joint_positions()
        T = kinematics.tcp_pose(model, q_after)
        log["t"].append(twin.time())
        log["q"].append(q_after)
        log["q_cmd"].append(q_cmd)
        log["tcp"].append(T[:3, 3].copy())
        log["R"].append(T[:3, :3].copy())
        log["acc"].append(acc.read(twin.data).acc)
        log["stroke"].append(op.stroke_index)
        log["phase"].append(op.phase)
        log["f_op"].append(op.force.copy())
        log["f_meas"].append(info_f)
        log["group"].append(group)
        log["alpha"].append(alpha)
        log["warning"].append(warning)
        log["tau_ext"].append(tau if tau is not None else np.zeros(model.n))
        log["tau_c"].append(tau_c)
        log["qd_n"].append(qd_n)
        log["contact_n"].append(_contact_force(twin, robot_geoms, obstacle_geoms, cbuf) if obstacle_geoms else 0.0)
        log["step_us"].append(step_us)
        log["refused"].append(refused)
        if progress is not None and k % 500 == 0:
            progress.update(twin.time())
            if k == 0 and name:
                progress.describe(name)
        if op.done and op.phase == "done":
            break
    out: dict[str, Any] = {k: np.array(v) for k, v in log.items()}
    out["kind"] = trial.kind
    out["strokes"] = trial.strokes
    out["model"] = model
    return out


def run_trials(trials, console: Console, name: str) -> list[dict]:
    """Run the trials one after the other, each with a progress bar of simulated seconds; each log records
    the wall time it took (``wall_s``)."""
    logs = []
    for i, tr in enumerate(trials):
        label = f"{name} ({tr.kind}, trial {i + 1}/{len(trials)})"
        first = f"{label}: {warm_up_text(short=True)}" if i == 0 else label
        wall0 = time.perf_counter()
        with bar(console, first, tr.max_time) as progress:
            log = run_trial(tr, progress, label)
        log["wall_s"] = time.perf_counter() - wall0
        logs.append(log)
    return logs


def real_time_factor(logs: list[dict]) -> float:
    """Simulated seconds of all trials over the wall seconds they took (compilation included)."""
    return float(sum(log["t"][-1] for log in logs) / sum(log["wall_s"] for log in logs))


# ------------------------------------------------------------------------------------------- metrics
def stroke_windows(log) -> list[tuple[int, np.ndarray]]:
    """(stroke index, boolean mask of its cycles: from the push start to SETTLE after the release)."""
    t, stroke, phase = log["t"], log["stroke"], log["phase"]
    out = []
    for k in range(len(log["strokes"])):
        active = (stroke == k) & (phase != "rest")
        if not active.any():
            continue
        i0 = int(np.flatnonzero(active)[0])
        i1 = int(np.flatnonzero(active)[-1])
        t_end = t[i1] + SETTLE
        mask = np.zeros(len(t), dtype=bool)
        mask[i0:] = t[i0:] <= t_end
        out.append((k, mask))
    return out


def stroke_metrics(log, calib_R) -> dict:
    """Per-stroke and overall figures of one trial."""
    tcp, R, t = log["tcp"], log["R"], log["t"]
    per: list[dict[str, Any]] = []
    for k, mask in stroke_windows(log):
        d = np.asarray(log["strokes"][k].direction, float)
        d /= np.linalg.norm(d)
        i0 = int(np.flatnonzero(mask)[0])
        p0 = tcp[i0 - 1] if i0 > 0 else tcp[i0]
        rel = tcp[mask] - p0
        along = rel @ d
        perp = rel - along[:, None] * d
        dev = np.linalg.norm(perp, axis=1)
        R0 = R[i0 - 1] if i0 > 0 else R[i0]
        ang = np.array([np.linalg.norm(kinematics.rotation_vector(Ri @ R0.T)) for Ri in R[mask]])
        push = log["phase"][mask] == "push"
        push_dev = math.nan
        if push.sum() > 10:  # the thesis' measure: deviation from the mean while the push is steady
            pp = perp[push]
            push_dev = float(np.linalg.norm(pp - pp.mean(axis=0), axis=1).max() * 1e3)
        per.append(
            {
                "axis": "xyz"[int(np.argmax(np.abs(d)))],
                "travel_mm": float(along.max() * 1e3),
                "offaxis_deviation_max_mm": float(dev.max() * 1e3),
                "offaxis_deviation_push_max_mm": push_dev,
                "orientation_drift_max_deg": float(np.degrees(ang.max())),
                "duration_s": float(t[mask][-1] - t[mask][0]),
            }
        )
    moving = np.zeros(len(t), dtype=bool)
    for _, m in stroke_windows(log):
        moving |= m
    gam = compensate_gravity(log["acc"], calib_R, log["R"])
    mag = np.linalg.norm(gam, axis=1)
    q = log["q"]
    dt = float(np.median(np.diff(t)))
    jerk = np.diff(q, n=3, axis=0) / dt**3
    qdd = np.diff(q, n=2, axis=0) / dt**2
    return {
        "strokes": per,
        "offaxis_deviation_max_mm": max(p["offaxis_deviation_max_mm"] for p in per) if per else math.nan,
        "offaxis_deviation_push_max_mm": max(p["offaxis_deviation_push_max_mm"] for p in per) if per else math.nan,
        "orientation_drift_max_deg": max(p["orientation_drift_max_deg"] for p in per) if per else math.nan,
        "vibration_max_mps2": float(mag[moving].max()) if moving.any() else math.nan,
        "vibration_rms_mps2": float(np.sqrt(np.mean(mag[moving] ** 2))) if moving.any() else math.nan,
        "joint_acc_max_radps2": float(np.abs(qdd).max()),
        "joint_jerk_rms_radps3": float(np.sqrt(np.mean(jerk**2))),
        "joint_limit_violations": int(
            np.sum(np.any((q < log["model"].q_min) | (q > log["model"].q_max), axis=1)) + log["refused"][-1]
        ),
        "contact_force_max_n": float(log["contact_n"].max()),
        "cycle_us_p50": float(np.median(log["step_us"])),
        "cycle_us_p99": float(np.percentile(log["step_us"], 99)),
        "limit_warning_s": float(np.sum(log["warning"]) * dt),
        "simulated_s": float(t[-1]),
    }


# ------------------------------------------------------------------------------------------- figures
def fig_positions(log, title) -> Figure:
    """EEF position and hand-guiding force against time (Figs. 4.10, 4.14-4.15, 4.28-4.29)."""
    t, tcp = log["t"], log["tcp"]
    fig = Figure(figsize=(10, 6), layout="constrained")
    a, b = fig.subplots(2, 1, sharex=True)
    for i, ax in enumerate("xyz"):
        a.plot(t, tcp[:, i] * 1e3, label=f"TCP {ax}")
    a.set(ylabel="position (base) [mm]", title=title)
    a.legend(fontsize=8, ncol=3)
    for i, ax in enumerate("xyz"):
        b.plot(t, log["f_op"][:, i], label=f"operator {ax} (truth)", color=f"C{i}")
        if log["kind"] != "joint":
            b.plot(t, log["f_meas"][:, i], ":", color=f"C{i}", label=f"hand-guiding f^b {ax} (eq. 4.3)")
    b.set(xlabel="time [s]", ylabel="force at the handle [N]")
    b.legend(fontsize=7, ncol=2)
    return fig


def fig_paths(logs, labels, title) -> Figure:
    """Off-axis deviation of each stroke against the travel (Figs. 4.11-4.12, 4.30-4.31)."""
    strokes = logs[0]["strokes"]
    fig = Figure(figsize=(11, 3.4 * len(strokes)), layout="constrained")
    axs = np.atleast_2d(fig.subplots(len(strokes), 2, squeeze=False))
    for row, s in enumerate(strokes):
        d = np.asarray(s.direction, float) / np.linalg.norm(s.direction)
        k_main = int(np.argmax(np.abs(d)))
        others = [i for i in range(3) if i != k_main]
        for col, j in enumerate(others):
            ax = axs[row, col]
            for log, lab in zip(logs, labels):
                win = [m for k, m in stroke_windows(log) if k == row]
                if not win:
                    continue
                mask = win[0]
                i0 = int(np.flatnonzero(mask)[0])
                p0 = log["tcp"][max(i0 - 1, 0)]
                rel = log["tcp"][mask] - p0
                ax.plot(rel[:, k_main] * 1e3, rel[:, j] * 1e3, label=lab)
            ax.axhline(0.0, color="k", ls="--", lw=0.8, label="nominal path")
            ax.set(
                xlabel=f"{'xyz'[k_main]} travel [mm]",
                ylabel=f"{'xyz'[j]} deviation [mm]",
                title=f"{title}: stroke {row + 1} along {'xyz'[k_main]}, plane {'xyz'[j]}{'xyz'[k_main]}",
            )
            ax.legend(fontsize=7)
    return fig


def fig_orientation(logs, labels) -> Figure:
    """EEF orientation as a unit quaternion (Figs. 4.16-4.17)."""
    fig = Figure(figsize=(10, 3.0 * len(logs)), layout="constrained")
    axs = np.atleast_1d(fig.subplots(len(logs), 1))
    for ax, log, lab in zip(axs, logs, labels):
        qs = np.array([kinematics.quaternion_wxyz_from_matrix(R) for R in log["R"][::10]])
        for i, c in enumerate("wxyz"):
            ax.plot(log["t"][::10], qs[:, i], label=c)
        ax.set(ylabel="quaternion", title=f"EEF orientation, {lab}")
        ax.legend(fontsize=7, ncol=4)
    axs[-1].set_xlabel("time [s]")
    return fig


def fig_joints(logs, labels) -> Figure:
    """Joint angles (Figs. 4.18-4.19, 4.26)."""
    fig = Figure(figsize=(10, 3.0 * len(logs)), layout="constrained")
    axs = np.atleast_1d(fig.subplots(len(logs), 1))
    for ax, log, lab in zip(axs, logs, labels):
        for i in range(log["q"].shape[1]):
            ax.plot(log["t"], np.degrees(log["q"][:, i]), label=f"q{i + 1}")
        ax.set(ylabel="joint angle [deg]", title=f"Joint angles, {lab}")
        ax.legend(fontsize=7, ncol=7)
    axs[-1].set_xlabel("time [s]")
    return fig


def fig_vibration(logs, labels, calib_R) -> Figure:
    """Acceleration magnitude after gravity compensation (Fig. 4.21)."""
    fig = Figure(figsize=(10, 3.5), layout="constrained")
    ax = fig.subplots()
    for log, lab in zip(logs, labels):
        mag = np.linalg.norm(compensate_gravity(log["acc"], calib_R, log["R"]), axis=1)
        ax.plot(log["t"], mag, lw=0.6, label=lab)
    ax.set(
        xlabel="time [s]",
        ylabel="|acceleration| [m/s^2]",
        title="EEF acceleration magnitude after gravity compensation (Appendix C)",
    )
    ax.legend(fontsize=8)
    return fig
