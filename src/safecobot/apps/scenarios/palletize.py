"""``safecobot run palletize``: minimum-time palletising, the payload changing on the fly (thesis sec. 5.2.5, Fig. 5.7).

The iiwa 14 picks boxes from a conveyor station and stacks them on a pallet. Each box carries a
label (the thesis' bar-code sticker) with its mass, centre of mass and inertia; the label is read at
the pick, the box is merged into link 7 (``RobotModel.with_payload``, parallel-axis theorem) and
every path of the carry leg (Cartesian line up, joint-space transfer, Cartesian line down) is
re-planned time-optimally with the new dynamics (:func:`safecobot.planning.time_optimal`: TOPP-RA
with the path-projected dynamics of eqs. 5.37/5.50). The return leg is planned with the empty
flange. The twin's joint position servos execute the 1 kHz samples of each plan.

The twin's tool load is fixed when its MuJoCo model is compiled, so each leg (carry with box k,
return empty) runs on a fresh :class:`~safecobot.sim.TwinRobot` with that leg's ``ToolLoad``,
started at rest where the previous leg ended (every leg starts and stops at rest).

The planner's torque limit is ``TORQUE_FRACTION * tau_max`` and its speed limit
``VELOCITY_FRACTION * qd_max``, leaving the servo room for its tracking torques;
``max_torque_ratio`` is measured on the twin (peak |tau| / tau_max over the cycle).
``payload_blind_plan_torque_ratio`` is what the carry paths would demand (peak |tau| / tau_max,
computed with the box's dynamics) had they been planned for the empty flange: the reason to re-plan.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ... import kinematics, planning, robots
from ...errors import InputShapeError, InputValueError
from ...sim import CellLayout, ToolLoad, TwinRobot
from .._progress import bar, warm_up
from ..report import write_report

#: What ``safecobot run palletize`` runs, in one line (``safecobot run --help``).
SUMMARY = "minimum-time palletising with the payload changing on the fly (re-planned per box)"

#: Fraction of ``tau_max`` the planner may use (the rest is left to the servo's tracking).
TORQUE_FRACTION = 0.6
#: Fraction of ``qd_max`` the planner may use (limits hold at grid points; margin in between).
VELOCITY_FRACTION = 0.85
#: Joint acceleration limits of the plan [rad/s^2] (KUKA publishes none for the iiwa).
QDD_MAX = np.array([8.0, 8.0, 10.0, 10.0, 12.0, 15.0, 15.0])
#: Servo damping [N m s/rad] with velocity feed-forward: the default 80 leaves the proximal joints
#: under-damped with a heavy box (30 % speed overshoot, centiradian ringing after a stop).
SERVO_KV = 400.0
GRID_POINTS = 100
DWELL_S = 0.3  # grasp / release: the robot holds still
N_BOXES = 4
LIFT = 0.20  # approach height above pick and place [m]
PICK = np.array([0.50, -0.35, 0.30])  # conveyor station, robot base frame [m]
#: Pallet slots (robot base frame [m]), used in turn.
SLOTS = np.array([[0.40, 0.25, 0.25], [0.40, 0.40, 0.25], [0.55, 0.25, 0.25], [0.55, 0.40, 0.25]])
DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z pointing down


@dataclass(frozen=True)
class BoxLabel:
    """Inertial data printed on a box's label (box frame = TCP frame at the grasp)."""

    name: str
    mass: float  # [kg]
    com: np.ndarray  # (3,) [m] in the TCP frame
    inertia: np.ndarray  # (3, 3) about the COM [kg m^2]

    def text(self) -> str:
        i = self.inertia
        return (
            f"ID={self.name};M={self.mass:.3f};COM={','.join(f'{v:.4f}' for v in self.com)};"
            f"I={i[0, 0]:.5f},{i[1, 1]:.5f},{i[2, 2]:.5f},{i[0, 1]:.5f},{i[0, 2]:.5f},{i[1, 2]:.5f}"
        )


def parse_label(text: str) -> BoxLabel:
    """Read ``ID=..;M=kg;COM=x,y,z;I=Ixx,Iyy,Izz,Ixy,Ixz,Iyz`` (SI units) from a label string."""
    try:
        fields = dict(part.split("=", 1) for part in text.strip().split(";") if part)
        m = float(fields["M"])
        com = np.array([float(v) for v in fields["COM"].split(",")])
        ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in fields["I"].split(","))
    except (KeyError, ValueError) as exc:
        raise InputValueError(f"box label {text!r} is not 'ID=..;M=..;COM=x,y,z;I=6 values': {exc}") from None
    if com.shape != (3,):
        raise InputShapeError(f"box label COM must have 3 values, got {com.size}")
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return BoxLabel(fields.get("ID", "?"), m, com, inertia)


def make_labels(seed: int, count: int) -> list[str]:
    """Labels of ``count`` solid boxes with random size and density, hanging below the gripper."""
    rng = np.random.default_rng(seed)
    labels = []
    for k in range(count):
        a, b, c = rng.uniform([0.10, 0.10, 0.06], [0.30, 0.25, 0.20])
        mass = rng.uniform(2.0, 14.0)  # the iiwa 14's rated payload is 14 kg
        com = np.array([rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.5 * c])  # below the flange
        inertia = mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        labels.append(BoxLabel(f"BOX-{k + 1:02d}", mass, com, inertia).text())
    return labels


def _pose(p) -> np.ndarray:
    """TCP pointing down, its x axis radial from the robot's base axis (joint 7 stays mid-range)."""
    c, s = np.cos(np.arctan2(p[1], p[0])), np.sin(np.arctan2(p[1], p[0]))
    T = np.eye(4)
    T[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ DOWN
    T[:3, 3] = p
    return T


def _ik(model, p, seed) -> np.ndarray:
    """IK of the TCP pose at p, the redundancy pulled towards HOME turned to face p."""
    nominal = robots.HOME.copy()
    nominal[0] = np.arctan2(p[1], p[0])
    return kinematics.inverse(model, _pose(p), seed, restarts=5, nullspace_gain=0.5, q_nominal=nominal).q


def _plan_leg(model, base_model, payload, q_from, p_from, p_to):
    """Paths and plans of one leg (line up, joint transfer, line down) with ``payload``.

    Returns (list of TimedPath, list of re-plan seconds, q at the end).
    """
    up = down = np.array([0.0, 0.0, LIFT])
    lift = planning.line_path(base_model, _pose(p_from), _pose(p_from + up), q_from)
    q_a = lift.waypoints[-1]
    q_b = _ik(base_model, p_to + down, q_a)
    transfer = planning.JointPath(np.stack([q_a, q_b]), model=base_model)
    lower = planning.line_path(base_model, _pose(p_to + down), _pose(p_to), q_b)
    grids = [planning.sample_path(p, GRID_POINTS) for p in (lift, transfer, lower)]
    plans, replan, blind = [], [], 0.0
    for g in grids:
        t0 = time.perf_counter()
        loaded = base_model if payload is None else base_model.with_payload(payload.mass, payload.com, payload.inertia)
        lim = planning.Limits.for_model(
            loaded, QDD_MAX, velocity_fraction=VELOCITY_FRACTION, torque_fraction=TORQUE_FRACTION
        )
        plans.append(planning.time_optimal(loaded, g, lim))
        replan.append(time.perf_counter() - t0)
        if payload is not None:  # what a plan made for the empty flange would demand with this box
            empty = planning.time_optimal(base_model, g, lim)
            m, c, d = planning.path_dynamics(loaded, g.q, g.qs, g.qss)
            u = np.concatenate([empty.sdd, empty.sdd[-1:]])
            tau = m * u[:, None] + c * (empty.sd**2)[:, None] + d
            blind = max(blind, float((np.abs(tau) / base_model.tau_max).max()))
    return plans, replan, lower.waypoints[-1], blind


def _execute(model, layout, payload, q0, plans, dt, log):
    """Run one leg on a fresh twin carrying ``payload``, started at rest at ``q0``; append (t, q_cmd, q,
    qd, tau) rows to ``log``. Returns the largest |q - q_cmd| at the end of a segment's dwell [rad]."""
    tool = None if payload is None else ToolLoad(payload.mass, tuple(payload.com), payload.inertia)
    twin = TwinRobot(model, layout, tool=tool, q0=q0)
    t_off = log["t"][-1][-1] + dt if log["t"] else 0.0
    twin.command_joint_positions(q0)
    settle = 0.0
    for plan in plans:
        _, q, _, _ = plan.sample(dt)
        for k in range(1, len(q)):
            twin.command_joint_positions(q[k])
            twin.step()
            log["t"].append(np.array([t_off + twin.time()]))
            log["cmd"].append(q[k])
            log["q"].append(twin.joint_positions())
            log["qd"].append(twin.joint_velocities())
            log["tau"].append(twin.measured_torques())
        for _ in range(int(round(DWELL_S / dt))):  # settle at the end of each segment (keep streaming)
            twin.command_joint_positions(q[-1])
            twin.step()
            log["t"].append(np.array([t_off + twin.time()]))
            log["cmd"].append(q[-1])
            log["q"].append(twin.joint_positions())
            log["qd"].append(twin.joint_velocities())
            log["tau"].append(twin.measured_torques())
        settle = max(settle, float(np.abs(twin.joint_positions() - q[-1]).max()))
    return settle


def run(out: Path, seed: int = 0, duration: float | None = None, console: Console | None = None) -> dict:
    console = console or Console()
    model = robots.iiwa14()
    layout = CellLayout(servo_kv=SERVO_KV, servo_velocity_feedforward=True)
    dt = layout.timestep
    n_boxes = N_BOXES if duration is None else max(1, min(N_BOXES, int(duration // 8.0)))
    labels = make_labels(seed, n_boxes)
    with warm_up(console):  # compile (or load from cache) the planner's kernels outside the timed re-plans
        warm = planning.JointPath(np.stack([robots.HOME, robots.HOME + 0.1]))
        planning.time_optimal(model, warm, planning.Limits.for_model(model, QDD_MAX), points=10)
        q = _ik(model, PICK, robots.HOME)
    log: dict[str, list] = {"t": [], "cmd": [], "q": [], "qd": [], "tau": []}
    legs: list[dict] = []
    replan_s: list[float] = []
    all_plans: list[tuple] = []
    settle_err = 0.0
    blind_ratio = 0.0
    wall0 = time.perf_counter()
    with bar(console, "palletize: plan and run each leg", 2 * n_boxes, "legs") as progress:
        for k, text in enumerate(labels):
            box = parse_label(text)  # "scan" the label at the pick station
            slot = SLOTS[k % len(SLOTS)]
            for name, payload, p_from, p_to in (
                (f"carry {box.name}", box, PICK, slot),
                (f"return {box.name}", None, slot, PICK),
            ):
                plans, rs, q_end, blind = _plan_leg(model, model, payload, q, p_from, p_to)
                blind_ratio = max(blind_ratio, blind)
                replan_s += rs
                all_plans += [(name, payload, p) for p in plans]
                t_start = log["t"][-1][-1] + dt if log["t"] else 0.0
                settle_err = max(settle_err, _execute(model, layout, payload, q, plans, dt, log))
                q = q_end  # plan from the commanded end (the controller's reference)
                legs.append(
                    {
                        "leg": name,
                        "payload_kg": 0.0 if payload is None else payload.mass,
                        "planned_s": float(sum(p.duration for p in plans)),
                        "executed_s": float(log["t"][-1][-1] + dt - t_start),
                        "replan_ms": [1e3 * r for r in rs],
                    }
                )
                progress.advance()
    wall = time.perf_counter() - wall0
    t = np.concatenate(log["t"])
    cmd, qm, qdm, tau = (np.array(log[k]) for k in ("cmd", "q", "qd", "tau"))
    ratio = np.abs(tau) / model.tau_max
    planned_ratio = max(float(np.max(np.abs(p.tau) / model.tau_max)) for _, _, p in all_plans)
    replan_ms = 1e3 * np.array(replan_s)
    motion_s = float(sum(p.duration for _, _, p in all_plans))
    metrics = {
        "cycle_time_s": float(t[-1] + dt),
        "motion_time_s": motion_s,
        "boxes": n_boxes,
        "legs": len(legs),
        "segments_planned": len(all_plans),
        "max_torque_ratio": float(ratio.max()),
        "max_torque_ratio_per_joint": ratio.max(axis=0).tolist(),
        "planned_max_torque_ratio": planned_ratio,
        "torque_fraction_planned": TORQUE_FRACTION,
        "payload_blind_plan_torque_ratio": blind_ratio,
        "velocity_fraction_planned": VELOCITY_FRACTION,
        "saturated_cycles": int(np.sum(ratio.max(axis=1) >= 0.999)),
        "max_speed_ratio": float(np.max(np.abs(qdm) / model.qd_max)),
        "max_tracking_error_rad": float(np.abs(cmd - qm).max()),
        "max_settle_error_rad": settle_err,
        "replan_ms_p50": float(np.median(replan_ms)),
        "replan_ms_max": float(replan_ms.max()),
        "grid_points": GRID_POINTS,
        "servo_kp": layout.servo_kp,
        "servo_kv": layout.servo_kv,
        "labels": labels,
        "leg_summary": legs,
        "wall_time_s": wall,
        "real_time_factor": float(t[-1] + dt) / wall,  # planning included
        "seed": seed,
    }
    out = Path(out)
    figures = _figures(t, qdm, tau, model, all_plans)
    write_report(
        out,
        "Palletising: minimum-time paths with the payload changing on the fly",
        metrics,
        figures,
        f"The iiwa 14 carries {n_boxes} boxes of different mass and inertia (read from their labels) from the "
        f"conveyor to the pallet. Every carry and return path is re-planned time-optimally (TOPP-RA, "
        f"{GRID_POINTS} grid points, path-projected dynamics from the mass matrix and the recursive "
        f"Christoffel symbols, eqs. 5.37/5.50) with the leg's payload merged into link 7, under "
        f"{VELOCITY_FRACTION:g} qd_max, the acceleration limits {QDD_MAX.tolist()} rad/s^2 and "
        f"{TORQUE_FRACTION:g} tau_max, and executed by the twin's 1 kHz joint position servos "
        "(one twin per leg: the tool load is compiled into the MuJoCo model).",
        console=console,
    )
    console.print(
        f"palletize: cycle {metrics['cycle_time_s']:.2f} s for {n_boxes} boxes, max torque ratio "
        f"{metrics['max_torque_ratio']:.3f}, re-plan p50 {metrics['replan_ms_p50']:.2f} ms",
        highlight=False,
    )
    return metrics


def _figures(t, qd, tau, model, plans) -> list:
    n = model.n
    fig1 = Figure(figsize=(11, 8), layout="constrained")
    axes = fig1.subplots(n, 2, sharex=True)
    for j in range(n):
        a, b = axes[j]
        a.plot(t, qd[:, j], lw=0.8)
        for s in (-1, 1):
            a.axhline(s * model.qd_max[j], color="r", lw=0.6, ls="--")
        a.set_ylabel(f"qd{j + 1}", fontsize=7)
        b.plot(t, tau[:, j], lw=0.8)
        for s in (-1, 1):
            b.axhline(s * model.tau_max[j], color="r", lw=0.6, ls="--")
            b.axhline(s * TORQUE_FRACTION * model.tau_max[j], color="orange", lw=0.6, ls=":")
        b.set_ylabel(f"tau{j + 1}", fontsize=7)
        for ax in (a, b):
            ax.tick_params(labelsize=6)
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("Joint velocities on the twin [rad/s] (red: qd_max)")
    axes[0, 1].set_title("Measured joint torques [N m] (red: tau_max, orange: planner limit)")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig2 = Figure(figsize=(11, 4), layout="constrained")
    a, b = fig2.subplots(1, 2)
    colors = {"velocity": "C0", "acceleration": "C1", "torque": "C3", "reach": "0.6", "none": "0.8"}
    tau_kind = planning.ACTIVE_KINDS.index("torque")
    name, payload, p = max(plans, key=lambda e: (int(np.sum(e[2].active_kind == tau_kind)), e[2].duration))
    for kind in colors:
        sel = np.array([planning.ACTIVE_KINDS[k] == kind for k in p.active_kind])
        if sel.any():
            a.scatter(p.grid.s[:-1][sel], p.sd[:-1][sel], s=8, color=colors[kind], label=kind)
    a.plot(p.grid.s, p.sd, color="k", lw=0.6)
    a.plot(p.grid.s, np.sqrt(p.controllable[:, 1]), color="k", lw=0.6, ls="--", label="controllable set max")
    kg = 0.0 if payload is None else payload.mass
    a.set(xlabel="s", ylabel="sd [unit s / s]", title=f"{name} ({kg:.1f} kg): path speed and active limits")
    a.legend(fontsize=7)
    a.grid(alpha=0.3)
    for j in range(n):
        b.plot(p.t, np.abs(p.tau[:, j]) / model.tau_max[j], lw=0.8, label=f"joint {j + 1}")
    b.axhline(TORQUE_FRACTION, color="orange", ls=":", lw=0.8)
    b.set(xlabel="time in segment [s]", ylabel="planned |tau| / tau_max", title="Same segment: planned torque use")
    b.legend(fontsize=6)
    b.grid(alpha=0.3)
    return [
        ("Joint velocities and measured torques over the whole palletising cycle", fig1),
        (
            "The segment with the most torque-limited grid intervals: time-optimal path speed coloured by the active "
            "limit (left) and its planned torques (right, orange: the planner's torque limit)",
            fig2,
        ),
    ]
