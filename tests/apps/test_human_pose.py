"""`safecobot run human-pose` end to end: the accuracy targets on the twin, and the report."""

import json

import pytest

from safecobot.apps.report import unexplained
from safecobot.apps.scenarios import human_pose

pytestmark = pytest.mark.slow  # the whole scenario on the twin


def test_human_pose_meets_the_accuracy_targets_and_reports(tmp_path):
    m = human_pose.run(tmp_path, seed=1)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    assert saved["torso_rms_m"]["1-2 m"] < 0.05 and saved["torso_rms_m"]["2-3 m"] < 0.05  # 1 sigma, 1-3 m
    assert m["limb_end_point_rms_m"] < 0.05 and m["limb_imu_chain_rms_m"] < 0.02
    assert m["detection_rate"] > 0.95
    assert m["false_positives_per_scan"] == 0.0  # the furniture is background
    assert m["stale_flagged_in_outage"] and m["fresh_fraction_outside_outage"] > 0.97
    assert m["scans"] > 200
    html = (tmp_path / "report.html").read_text()
    assert html.count("<img") >= 2
