"""``make demo`` / ``safecobot demo``: what the core computes, on an iiwa 14 motion.

A kinematics and dynamics showcase (``make demo`` then runs the assembly cell on the twin): a
joint-space motion from the home pose with its torques (RNEA), gravity share, kinetic energy and
limit margins, plus an inverse-kinematics tracking of a TCP circle. It writes metrics.json,
report.html and figures.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

import safecobot as sc

from ._progress import bar, warm_up
from .report import write_report


def joint_motion(m, duration: float = 4.0, rate: float = 100.0):
    """q(t) = HOME + A sin(2 pi t / duration) with A at 60 % of each joint's speed limit."""
    t = np.arange(0.0, duration + 1e-9, 1.0 / rate)
    w = 2 * np.pi / duration
    amp = np.minimum(0.6 * m.qd_max / w, 0.5)
    q = sc.robots.HOME + np.outer(np.sin(w * t), amp)
    qd = np.outer(w * np.cos(w * t), amp)
    qdd = np.outer(-w * w * np.sin(w * t), amp)
    return t, q, qd, qdd


def run_demo(out: Path, console: Console | None = None) -> dict:
    """Run the showcase; writes metrics.json, report.html and figures into ``out``; returns the metrics."""
    console = console or Console()
    m = sc.robots.iiwa14("media_flange_electric")
    t, q, qd, qdd = joint_motion(m)
    tau = np.empty_like(q)
    grav = np.empty_like(q)
    kinetic = np.empty(t.size)
    tcp = np.empty((t.size, 3))
    T_home = sc.kinematics.tcp_pose(m, sc.robots.HOME)
    with warm_up(console):  # every kernel below once, so the bars measure the work
        sc.dynamics.inverse_dynamics(m, q[0], qd[0], qdd[0])
        sc.dynamics.gravity_torques(m, q[0])
        sc.dynamics.mass_matrix(m, q[0])
        sc.kinematics.inverse(m, T_home, sc.robots.HOME)
    with bar(console, "dynamics along the motion", t.size, "samples") as progress:
        for k in range(t.size):
            m.check_limits(q=q[k], qd=qd[k])
            tau[k] = sc.dynamics.inverse_dynamics(m, q[k], qd[k], qdd[k])
            grav[k] = sc.dynamics.gravity_torques(m, q[k])
            kinetic[k] = 0.5 * qd[k] @ sc.dynamics.mass_matrix(m, q[k]) @ qd[k]
            tcp[k] = sc.kinematics.tcp_pose(m, q[k])[:3, 3]
            progress.advance()
    torque_ratio = np.abs(tau).max(axis=0) / m.tau_max

    # IK: follow a 10 cm circle in the y-z plane around the home TCP position, warm-started.
    angles = np.linspace(0, 2 * np.pi, 73)
    qk = sc.robots.HOME.copy()
    ik_pos_err, ik_iters, ik_q = [], [], []
    t0 = time.perf_counter()
    with bar(console, "inverse kinematics on a circle", angles.size, "points") as progress:
        for a in angles:
            target = T_home.copy()
            target[:3, 3] += 0.1 * np.array([0.0, np.cos(a) - 1.0, np.sin(a)])
            res = sc.kinematics.inverse(m, target, qk)
            qk = res.q
            ik_pos_err.append(res.position_error)
            ik_iters.append(res.iterations)
            ik_q.append(res.q)
            progress.advance()
    ik_time = (time.perf_counter() - t0) / angles.size

    fig1 = Figure(figsize=(11, 4), layout="constrained")
    ax = fig1.subplots(1, 2)
    for j in range(m.n):
        ax[0].plot(t, tau[:, j], label=f"A{j + 1}")
        ax[1].plot(t, grav[:, j])
    ax[0].set(xlabel="time [s]", ylabel="joint torque [N m]", title="RNEA torque along the motion")
    ax[1].set(xlabel="time [s]", ylabel="gravity torque [N m]", title="gravity share g(q)")
    ax[0].legend(ncol=4, fontsize=8)
    fig2 = Figure(figsize=(11, 4), layout="constrained")
    ax = fig2.subplots(1, 3)
    ax[0].bar(range(1, 8), 100 * torque_ratio)
    ax[0].set(xlabel="joint", ylabel="peak |tau| / tau_max [%]", title="torque margin")
    ax[1].plot(t, kinetic)
    ax[1].set(xlabel="time [s]", ylabel="kinetic energy [J]", title="0.5 qd' M(q) qd")
    ax[2].semilogy(np.rad2deg(angles), np.maximum(ik_pos_err, 1e-16), "o-", ms=3)
    ax[2].set(xlabel="circle angle [deg]", ylabel="IK position error [m]", title="IK tracking a 10 cm circle")
    fig3 = Figure(figsize=(5, 5))
    ax3 = fig3.add_subplot(projection="3d")
    ax3.plot(*tcp.T, label="joint motion")
    circ = np.array([sc.kinematics.tcp_pose(m, qq)[:3, 3] for qq in ik_q])
    ax3.plot(*circ.T, "r.-", label="IK circle")
    ax3.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title="TCP paths (base frame)")
    ax3.legend()

    metrics = {
        "robot": m.name,
        "samples": int(t.size),
        "peak_torque_ratio": float(torque_ratio.max()),
        "peak_torque_Nm": np.abs(tau).max(axis=0).round(3).tolist(),
        "peak_speed_ratio": float((np.abs(qd).max(axis=0) / m.qd_max).max()),
        "kinetic_energy_max_J": float(kinetic.max()),
        "ik_max_position_error_m": float(max(ik_pos_err)),
        "ik_mean_iterations": float(np.mean(ik_iters)),
        "ik_mean_time_s": ik_time,
    }
    path = write_report(
        out,
        "safecobot demo: iiwa 14 R820 kinematics and dynamics",
        metrics,
        [
            ("Joint torques from RNEA and their gravity share along a sinusoidal motion from the home pose", fig1),
            ("Torque margins, kinetic energy and IK accuracy", fig2),
            ("TCP paths in the robot base frame", fig3),
        ],
        "A sinusoidal joint motion (60 % of each speed limit) from the home pose of an iiwa 14 with an electric "
        "media flange, evaluated with the GDAHJ mass matrix, RNEA and gravity torques; then damped "
        "least-squares IK tracks a 10 cm TCP circle.",
        console=console,
    )
    console.print(
        f"demo: peak torque {100 * metrics['peak_torque_ratio']:.1f} % of the limit, "
        f"IK max error {metrics['ik_max_position_error_m']:.2e} m; report {path.resolve()}",
        highlight=False,
    )
    return metrics
