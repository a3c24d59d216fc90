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
