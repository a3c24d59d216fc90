"""The demo runs end to end and reports sane figures."""

import json

import pytest

from safecobot.apps.demo import run_demo
from safecobot.apps.report import unexplained

pytestmark = pytest.mark.slow  # the whole demo


def test_demo_writes_report_and_metrics(tmp_path):
    metrics = run_demo(tmp_path)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    assert saved["samples"] == metrics["samples"] == 401
    assert 0.0 < saved["peak_torque_ratio"] < 1.0  # the motion stays inside the torque limits
    assert saved["peak_speed_ratio"] <= 0.6 + 1e-12
    assert saved["ik_max_position_error_m"] < 1e-6
    html = (tmp_path / "report.html").read_text()
    assert html.count("<img") == 3 and "data:image/png;base64," in html
    assert (tmp_path / "figure1.png").stat().st_size > 10_000
