"""Thesis tests 1-3 on the twin, closed loop through perception: no contact, task done, every metric explained."""

import json

import pytest

from safecobot.apps.report import unexplained
from safecobot.apps.scenarios import assembly, avoid_approach, avoid_arm

pytestmark = pytest.mark.slow  # whole scenarios on the twin

KEYS = (
    "min_true_distance_m",
    "min_perceived_distance_m",
    "contact",
    "task_completed",
    "path_deviation_max_m",
    "tcp_speed_max_mps",
    "control_step_us_p50",
    "control_step_us_p99",
    "ssm_violation_s",
    "ssm_parameters",
)


@pytest.mark.parametrize(
    "module,seed,speed",
    [(avoid_arm, 3, None), (avoid_approach, 4, 1.0), (assembly, 5, 1.0)],
    ids=["avoid-arm", "avoid-approach", "assembly"],
)
def test_no_contact_and_the_task_completes(module, seed, speed, tmp_path):
    m = module.run(tmp_path, seed=seed, human_speed=speed)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    assert all(k in saved for k in KEYS)
    assert not m["contact"] and m["min_true_distance_m"] > 0.03
    assert m["task_completed"]
    assert abs(m["min_perceived_distance_m"] - m["min_true_distance_m"]) < 0.05  # perception close to the truth
    assert m["tcp_speed_max_mps"] <= 0.6
    assert (tmp_path / "report.html").read_text().count("<img") >= 3
