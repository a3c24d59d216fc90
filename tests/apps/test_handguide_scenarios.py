"""The hand-guiding scenarios on the twin (short runs): metrics, targets and reports."""

import json
import math

import numpy as np
import pytest

import safecobot as sc
from safecobot import kinematics
from safecobot.apps.report import unexplained
from safecobot.apps.scenarios import SCENARIOS, handguide_contact, handguide_line
from safecobot.sim import CellLayout, TwinRobot

pytestmark = pytest.mark.slow  # the scenarios' trials on the twin

KEYS = (
    "offaxis_deviation_max_mm",
    "baseline_offaxis_deviation_max_mm",
    "orientation_drift_max_deg",
    "vibration_max_mps2",
    "baseline_vibration_max_mps2",
    "contact_force_max_n",
    "joint_limit_violations",
    "cycle_us_p50",
)


def test_registered():
    assert {"handguide-line", "handguide-contact"} <= set(SCENARIOS)


def test_the_cell_runs_every_controller_on_the_industrial_joint_servo():
    from safecobot.apps.scenarios._handguide_cell import SERVO, Trial

    layout = Trial("joint", (), None, 0).layout
    assert layout.servo_ki > 0.0 and layout.servo_velocity_feedforward and layout.servo_setpoint_filter > 0.0
    assert layout.servo_dynamics_feedforward and layout.servo_setpoint_filter2 > 0.0  # model-based, 2nd-order set point
    assert layout == CellLayout(**SERVO)  # the same servo for every controller
    assert handguide_contact.layout().servo_ki == SERVO["servo_ki"] and handguide_contact.layout().obstacles


def test_line_first_stroke_precise_beats_the_baseline(tmp_path):
    m = handguide_line.run(tmp_path, seed=1, duration=3.6)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    assert all(k in saved for k in KEYS)
    assert m["strokes_precise"][0]["travel_mm"] > 190.0
    assert m["baseline_offaxis_deviation_max_mm"] > 10.0 * m["offaxis_deviation_max_mm"]
    # on the cell's industrial-joint servo (integral, velocity and model-based feed-forward, set-point
    # filter) the x stroke of seed 1 deviates ~0.05 mm rest to rest, ~0.035 mm during the steady push:
    # within the 0.1 mm target both ways (the -z stroke's release: test_the_cell_servo_holds_the_hands_push)
    assert m["offaxis_deviation_max_mm"] < 0.1 and m["offaxis_deviation_push_max_mm"] < 0.1
    assert m["orientation_drift_max_deg"] < 1.0 < m["baseline_orientation_drift_max_deg"]
    assert m["joint_limit_violations"] == 0
    assert (tmp_path / "report.html").read_text().count("<img") >= 6


def test_contact_stroke_slides_on_the_box(tmp_path):
    m = handguide_contact.run(tmp_path, seed=0, duration=4.5)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    assert all(k in saved for k in KEYS)
    assert m["contact_time_s"] > 0.5 and m["travel_mm"] > 240.0
    assert m["joint_limit_violations"] == 0
    assert m["contact_force_max_n"] < m["without_nullspace_contact_force_max_n"]
    assert m["offaxis_deviation_max_mm"] < 0.2 * m["without_nullspace_offaxis_deviation_max_mm"]


def _stroke_poses(start, directions, length, q_hint=None, per_stroke=10):
    """Joint positions along consecutive straight strokes of the TCP from ``start`` [m] (base frame), by IK."""
    from safecobot.apps.scenarios._handguide_cell import hand_model, start_configuration

    model = hand_model()
    q = start_configuration(model, np.asarray(start, dtype=float), q_hint)
    T = kinematics.tcp_pose(model, q)
    p = np.asarray(start, dtype=float)
    poses = [q]
    for d in directions:
        for s in np.linspace(0.0, length, per_stroke + 1)[1:]:
            T_s = T.copy()
            T_s[:3, 3] = p + s * np.asarray(d, dtype=float)
            q = kinematics.inverse(model, T_s, q).q
            poses.append(q)
        p = p + length * np.asarray(d, dtype=float)
    return model, np.array(poses)


def _held_push(model, q0, layout, stroke, push_s=1.5, after_s=0.5):
    """Hold ``q0`` and push the handle with ``stroke.force`` along ``stroke.direction`` (raised-cosine ramps of
    ``stroke.ramp``, as the simulated operator grips and lets go); largest TCP deflection off the push axis [m]."""
    from safecobot.apps.scenarios._handguide_cell import TOOL

    twin = TwinRobot(model, layout, tool=TOOL, q0=q0)
    twin.command_joint_positions(q0)
    twin.step(500)
    p0 = kinematics.tcp_pose(model, twin.joint_positions())[:3, 3]
    body, site = twin.mj.body("tool").id, twin.mj.site("tcp").id
    u = np.asarray(stroke.direction, dtype=float) / np.linalg.norm(stroke.direction)
    ramp, t0 = stroke.ramp, twin.time()

    def hand(data, t):
        tt = t - t0
        if tt < ramp:
            level = 0.5 * (1.0 - math.cos(math.pi * tt / ramp))
        elif tt < ramp + push_s:
            level = 1.0
        elif tt < 2.0 * ramp + push_s:
            level = 0.5 * (1.0 + math.cos(math.pi * (tt - ramp - push_s) / ramp))
        else:
            level = 0.0
        f = stroke.force * level * u
        data.xfrc_applied[body, :3] = f  # at the handle: the moment about the tool's COM
        data.xfrc_applied[body, 3:] = np.cross(data.site_xpos[site] - data.xipos[body], f)

    twin.hooks = (hand,)
    side = 0.0
    for _ in range(int(round((2.0 * ramp + push_s + after_s) / twin.period))):
        twin.step()
        d = kinematics.tcp_pose(model, twin.joint_positions())[:3, 3] - p0
        side = max(side, float(np.linalg.norm(d - (d @ u) * u)))
    return side


def test_the_cell_servo_holds_the_hands_push():
    """The integral holds the joints against the hand, as an industrial position-controlled joint does.

    The feed-forward does not know the hand's force; the integral's lag behind the hand torque as the
    push fades in and out is what bends the -z stroke at its release. Held still at that stroke's end
    pose, the operator's push with its ramps moves the TCP off the push axis by < 0.1 mm; half the
    integral gain (the former servo) does not hold it within that.
    """
    from safecobot.apps.scenarios._handguide_cell import SERVO, cell_layout

    directions = [s.direction for s in handguide_line.strokes()]
    model, poses = _stroke_poses(handguide_line.START, directions, handguide_line.STROKE)
    stroke = handguide_line.strokes()[-1]  # -z, the operator's force and ramps
    assert stroke.direction == (0.0, 0.0, -1.0)
    side = _held_push(model, poses[-1], cell_layout(), stroke)
    side_half = _held_push(model, poses[-1], cell_layout(servo_ki=0.5 * SERVO["servo_ki"]), stroke)
    print(
        f"-z stroke end pose, {stroke.force:g} N push with {stroke.ramp:g} s ramps: off-axis deflection "
        f"{side * 1e3:.3f} mm (ki {SERVO['servo_ki']:g}), {side_half * 1e3:.3f} mm (ki {0.5 * SERVO['servo_ki']:g})"
    )
    assert 0.0 < side < 1e-4 < side_half


def test_the_cell_servo_integral_is_stable_on_every_joint_over_the_strokes():
    """Per joint J s^3 + kv s^2 + kp s + ki (J = M_jj with the tool) is stable for ki < kv kp / J.

    Over the hand-guiding strokes (line and contact, IK of the commanded path) the margin kv kp / (J ki)
    is at least 4 on every joint, and at least 3 in the worst pose of joints 1-2 (arm stretched horizontally).
    tests/sim/test_servo_options.py checks the formula against the twin.
    """
    from safecobot.apps.scenarios._handguide_cell import SERVO, TOOL

    directions = [s.direction for s in handguide_line.strokes()]
    model, line = _stroke_poses(handguide_line.START, directions, handguide_line.STROKE)
    _, contact = _stroke_poses(
        handguide_contact.START, [(0.0, 1.0, 0.0)], handguide_contact.STROKE, handguide_contact.Q_HINT
    )
    dyn = model.with_payload(TOOL.mass, TOOL.com, TOOL.inertia)
    J = np.max([np.diag(sc.dynamics.mass_matrix(dyn, q)) for q in np.vstack((line, contact))], axis=0)
    stretched = np.diag(sc.dynamics.mass_matrix(dyn, np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])))
    kp, kv, ki = SERVO["servo_kp"], SERVO["servo_kv"], SERVO["servo_ki"]
    margin, worst = kv * kp / (J * ki), kv * kp / (stretched * ki)
    for name, inertia, m in (("largest over the strokes", J, margin), ("arm stretched horizontally", stretched, worst)):
        print(
            f"{name}: M_jj [kg m^2] "
            + " ".join(f"{x:.3f}" for x in inertia)
            + "; margin kv kp / (J ki) "
            + " ".join(f"{x:.1f}" for x in m)
        )
    assert margin.min() > 4.0
    assert worst.min() > 3.0
