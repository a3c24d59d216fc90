"""Ground-truth metrics of a run: contact, contact while moving, separation, path deviation."""

import numpy as np
import pytest

from safecobot.cell import CellSpec, TaskSpec
from safecobot.cell.metrics import contact_metrics, path_deviation, ssm_violation, task_completed
from safecobot.cell.ssm import SsmParameters

from .conftest import line_cell


def test_contact_while_moving_needs_both_at_once():
    m = contact_metrics([0.2, 0.0, -0.01, 0.3], [True, False, False, True])
    assert m == {"min_true_distance_m": -0.01, "contact": True, "contact_while_moving": False}
    assert contact_metrics([0.2, -0.01], [False, True])["contact_while_moving"]
    assert contact_metrics([], [])["min_true_distance_m"] == np.inf


def test_ssm_violation_of_a_coworker_walking_up_to_a_still_robot():
    """The human's closest point walks at 1 m/s towards a still robot: S_p = v_h T_r + C + Z_d + Z_r."""
    p = SsmParameters()
    t = np.arange(0.0, 2.0, 0.01)
    r1 = np.zeros((t.size, 3))
    r2 = np.column_stack([2.0 - t, np.zeros_like(t), np.zeros_like(t)])
    d = r2[:, 0]
    s_p = 1.0 * p.reaction_time_s + p.intrusion_m + p.human_uncertainty_m + p.robot_uncertainty_m
    expected = np.sum(d < s_p) * 0.01
    assert ssm_violation(t, d, r1, r2, p) == pytest.approx(expected, abs=1e-9)
    assert expected > 0.0


def test_path_deviation_and_completion():
    spec = line_cell()
    on = np.array([[0.55, 0.0, 0.40], [0.55, 0.3, 0.40]])
    assert path_deviation(spec, on) == pytest.approx(0.0, abs=1e-12)
    assert path_deviation(spec, on + [0.0, 0.0, 0.05]) == pytest.approx(0.05, abs=1e-12)
    hold = CellSpec(name="hold", task=TaskSpec(hold_point=(0.5, 0.0, 0.4)))
    assert task_completed(hold, None, (0.5, 0.0, 0.41)) and not task_completed(hold, None, (0.5, 0.0, 0.45))


def test_columns_from_the_loop_record_follow_the_ground_truth(cell_spec):
    """What a real cell reports (measured joints through the model) against the twin's ground truth."""
    from safecobot.cell.build import open_cell
    from safecobot.cell.metrics import measured_metrics, record_columns
    from safecobot.cell.spec import robot_model

    with open_cell(cell_spec, seed=4, snapshots=0) as cell:
        cell.loop.run(2.0)
        cols = record_columns(cell.loop.record, robot_model(cell_spec.robot), cell.loop.tick_cycles)
        truth = cell.truth.cols
    n = min(len(cols["t"]), len(truth["t"]))
    # the record holds q at the start of a tick's cycle, the truth at its end: 9 cycles apart at <= 0.5 m/s
    gap = np.linalg.norm(np.array(cols["tcp"][1:n]) - np.array(truth["tcp"][: n - 1]), axis=1)
    assert gap.max() < 0.006
    m = measured_metrics(cell_spec, cols, False)
    assert m["tcp_speed_max_mps"] == pytest.approx(max(truth["speed"]), abs=0.05)
    assert m["min_perceived_distance_m"] == pytest.approx(np.nanmin(np.array(truth["d_perceived"], float)), abs=0.02)


def test_declared_ssm_violation_uses_the_true_human_speed_and_only_a_moving_robot():
    """The coworker's closest point walks at 1 m/s towards the robot; the shield declared S_p with the
    terms below. The violation is the time d < S_p(v_h = 1 m/s, declared terms) while the robot moves."""
    from safecobot.cell.metrics import declared_ssm_violation

    t = np.arange(0.0, 2.0, 0.01)
    r1 = np.zeros((t.size, 3))
    r2 = np.column_stack([2.0 - t, np.zeros_like(t), np.zeros_like(t)])
    d = r2[:, 0]
    #                  t_r   t_s  b     v_r  c    z_d   z_r
    declared = np.tile([0.1, 0.3, 0.05, 0.2, 0.1, 0.12, 0.01], (t.size, 1))
    s_p = 1.0 * (0.1 + 0.3) + 0.2 * 0.1 + 0.05 + 0.1 + 0.12 + 0.01
    moving = np.ones(t.size, bool)
    expected = np.sum(d < s_p) * 0.01
    assert expected > 0.0
    assert declared_ssm_violation(t, d, r1, r2, declared, moving) == pytest.approx(expected, abs=1e-9)
    # at rest, or without a declaration, an instant does not count
    still = d < s_p
    assert declared_ssm_violation(t, d, r1, r2, declared, moving & ~still) == 0.0
    undeclared = declared.copy()
    undeclared[still] = np.nan
    assert declared_ssm_violation(t, d, r1, r2, undeclared, moving) == 0.0
    # a faster coworker than the declared terms assumed is caught: the same terms, twice the speed
    fast = np.column_stack([2.0 - 2.0 * t, np.zeros_like(t), np.zeros_like(t)])
    d_fast = fast[:, 0]
    s_fast = 2.0 * 0.4 + 0.02 + 0.05 + 0.23
    expected_fast = np.sum(d_fast < s_fast) * 0.01
    assert declared_ssm_violation(t, d_fast, r1, fast, declared, moving) == pytest.approx(expected_fast, abs=1e-9)


def test_a_shielded_run_reports_the_declared_violation_and_what_the_shield_was_doing():
    """Synthetic ground truth of a shielded run: the coworker walks up at 1 m/s to a robot that moves
    throughout; the shield braked in the first half of the violation and let a retreat through in
    the rest. The old yardstick stays under its own name."""
    import dataclasses

    from safecobot.cell import ShieldSpec
    from safecobot.cell.metrics import truth_metrics
    from safecobot.safety.shield import MODES

    spec = dataclasses.replace(line_cell(), shield=ShieldSpec("ssm"))
    t = np.arange(0.0, 2.0, 0.01)
    r1 = np.zeros((t.size, 3))
    r2 = np.column_stack([2.0 - t, np.zeros_like(t), np.zeros_like(t)])
    declared = np.tile([0.1, 0.3, 0.05, 0.2, 0.1, 0.12, 0.01], (t.size, 1))
    below = r2[:, 0] < 1.0 * 0.4 + 0.02 + 0.05 + 0.23
    first = below & (t < t[below][0] + 0.5 * (t[-1] - t[below][0]))
    cols = {
        "t": list(t),
        "tcp": list(np.tile([0.55, 0.0, 0.4], (t.size, 1))),
        "d_true": list(r2[:, 0]),
        "r1": list(r1),
        "r2": list(r2),
        "speed": [0.1] * t.size,
        "point_speed": [0.1] * t.size,
        "moving": [True] * t.size,
        "d_fixture": [],
        "d_perceived": list(r2[:, 0]),
        "declared": list(declared),
        "shield_mode": [MODES.index("braking") if f else MODES.index("free") for f in first],
        "retreating": list(below & ~first),
    }
    m = truth_metrics(spec, cols, True)
    assert m["ssm_violation_s"] == pytest.approx(below.sum() * 0.01, abs=1e-9)
    assert m["ssm_violation_braking_s"] == pytest.approx(first.sum() * 0.01, abs=1e-9)
    assert m["ssm_violation_retreat_s"] == pytest.approx((below & ~first).sum() * 0.01, abs=1e-9)
    assert m["ssm_yardstick_violation_s"] > 0.0 and m["ssm_yardstick_violation_s"] != m["ssm_violation_s"]
    off = truth_metrics(line_cell(), cols, True)
    assert "ssm_violation_braking_s" not in off and off["ssm_violation_s"] == m["ssm_yardstick_violation_s"]


def test_a_hold_point_task_is_done_when_the_tcp_is_back_for_good():
    from safecobot.cell.metrics import hold_time

    hold = CellSpec(name="hold", task=TaskSpec(hold_point=(0.5, 0.0, 0.4)))
    t = np.arange(0.0, 1.0, 0.01)
    tcp = np.tile([0.5, 0.0, 0.4], (t.size, 1))
    assert hold_time(hold, t, tcp) == 0.0  # never left
    tcp[20:60, 1] = 0.2  # gave way, came back at 0.6 s
    assert hold_time(hold, t, tcp) == pytest.approx(0.6)
    tcp[-1, 1] = 0.2  # not back at the end
    assert np.isnan(hold_time(hold, t, tcp))
    assert np.isnan(hold_time(line_cell(), t, tcp))  # a path: the loop times it
