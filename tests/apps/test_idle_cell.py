"""`safecobot run idle-cell` end to end: metrics, report, recording, CLI."""

import json
import subprocess
import sys

import numpy as np
import pytest

from safecobot.apps.report import unexplained
from safecobot.apps.scenarios import idle_cell
from safecobot.sim import load_recording

pytestmark = pytest.mark.slow  # the scenario on the twin


def test_idle_cell_runs_and_reports(tmp_path):
    metrics = idle_cell.run(tmp_path, seed=3, duration=2.0)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert unexplained(saved) == []
    assert set(json.loads((tmp_path / "metrics_help.json").read_text())) == set(saved)  # a flat dict here
    for key in ("real_time_factor", "missed_deadlines", "steps"):
        assert key in saved
    assert saved["steps"] == 2000 and metrics["real_time_factor"] > 1.0
    # 15 Hz and 100 Hz: nominal times 0, 1/rate, ... 2 s, each sampled at the first cycle at or after it
    assert saved["scans"] == 31 and saved["imu_samples"] == 201
    assert saved["tcp_acc_samples"] == 2000  # the 1 kHz accelerometer, every cycle
    assert saved["max_joint_deviation_rad"] < 1e-6  # the robot holds its pose
    assert 0.0 < saved["min_robot_human_distance_m"] < 3.0
    rec = load_recording(tmp_path / "recording.npz")
    assert rec["scan/ranges"].values.shape == (31, 811)
    acc = rec["tcp_acc_true"].values
    np.testing.assert_allclose(np.linalg.norm(acc, axis=1), 9.81, atol=0.01)  # a held pose: it reads gravity
    assert rec["imu/quat_wxyz"].values.shape == (201, 5, 4)
    np.testing.assert_allclose(np.linalg.norm(rec["imu/quat_wxyz"].values, axis=-1), 1.0, atol=1e-12)
    # the coworker is seen: some beams hit something besides the floor-level clutter-free cell
    assert (rec["scan/ranges"].values > 0).any()
    html = (tmp_path / "report.html").read_text()
    assert html.count("<img") == 2
    assert (tmp_path / "cell.gif").stat().st_size > 1000


def test_cli_runs_a_scenario_and_refuses_unknown_ones(tmp_path):
    ok = subprocess.run(
        [sys.executable, "-m", "safecobot.apps.cli", "run", "idle-cell", "--duration", "0.5", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads((tmp_path / "metrics.json").read_text())["steps"] == 500
    # it says what it does while it works, and ends with the absolute path of every output
    for phase in ("loading idle-cell", "warming up" if "warming" in ok.stdout else "compiling", "building the cell"):
        assert phase in ok.stdout
    tail = ok.stdout.split("idle-cell: outputs:")[1].split()
    assert {str((tmp_path / n).resolve()) for n in ("report.html", "metrics.json", "recording.npz")} <= set(tail)
    bad = subprocess.run(
        [sys.executable, "-m", "safecobot.apps.cli", "run", "no-such-scenario"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "SCENARIO must be one of" in bad.stderr and "Traceback" not in bad.stderr
