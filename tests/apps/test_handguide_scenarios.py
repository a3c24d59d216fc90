"""The hand-guiding scenarios on the twin (short runs): metrics, targets and reports."""

import json

import pytest

from safecobot.apps.scenarios import SCENARIOS, handguide_contact, handguide_line

KEYS = ("offaxis_deviation_max_mm", "baseline_offaxis_deviation_max_mm", "orientation_drift_max_deg",
        "vibration_max_mps2", "baseline_vibration_max_mps2", "contact_force_max_n", "joint_limit_violations",
        "cycle_us_p50")


def test_registered():
    assert {"handguide-line", "handguide-contact"} <= set(SCENARIOS)


def test_the_cell_runs_every_controller_on_the_industrial_joint_servo():
    from safecobot.apps.scenarios._handguide_cell import SERVO, Trial

    layout = Trial("joint", (), None, 0).layout
    assert layout.servo_ki > 0.0 and layout.servo_velocity_feedforward and layout.servo_setpoint_filter > 0.0
    assert handguide_contact.layout().servo_ki == SERVO["servo_ki"] and handguide_contact.layout().obstacles


def test_line_first_stroke_precise_beats_the_baseline(tmp_path):
    m = handguide_line.run(tmp_path, seed=1, duration=3.6)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert all(k in saved for k in KEYS)
    assert m["strokes_precise"][0]["travel_mm"] > 190.0
    assert m["baseline_offaxis_deviation_max_mm"] > 10.0 * m["offaxis_deviation_max_mm"]
    # on the cell's industrial-joint servo (integral, feed-forward, set-point filter): ~0.18 / 0.08 mm
    assert m["offaxis_deviation_max_mm"] < 0.3 and m["offaxis_deviation_push_max_mm"] < 0.15
    assert m["orientation_drift_max_deg"] < 1.0 < m["baseline_orientation_drift_max_deg"]
    assert m["joint_limit_violations"] == 0
    assert (tmp_path / "report.html").read_text().count("<img") >= 6


def test_contact_stroke_slides_on_the_box(tmp_path):
    m = handguide_contact.run(tmp_path, seed=0, duration=4.5)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert all(k in saved for k in KEYS)
    assert m["contact_time_s"] > 0.5 and m["travel_mm"] > 240.0
    assert m["joint_limit_violations"] == 0
    assert m["contact_force_max_n"] < m["without_nullspace_contact_force_max_n"]
    assert m["offaxis_deviation_max_mm"] < 0.2 * m["without_nullspace_offaxis_deviation_max_mm"]
