"""``safecobot run palletize``: a short run (one box) writes its metrics (cycle time, torque ratio, re-plan time)."""

import json

import numpy as np
import pytest

from safecobot.apps.scenarios import SCENARIOS, palletize
from safecobot.errors import SafecobotError

pytestmark = pytest.mark.slow  # runs the scenario end to end


def test_label_round_trip():
    text = palletize.make_labels(3, 2)[1]
    box = palletize.parse_label(text)
    assert box.name == "BOX-02" and 2.0 <= box.mass <= 14.0
    assert box.inertia.shape == (3, 3) and np.allclose(box.inertia, box.inertia.T)
    with pytest.raises(SafecobotError, match="box label 'ID=X;M=heavy' is not") as err:
        palletize.parse_label("ID=X;M=heavy")
    assert isinstance(err.value, ValueError)


def test_short_run(tmp_path):
    assert "palletize" in SCENARIOS
    m = palletize.run(tmp_path, seed=1, duration=1.0)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("cycle_time_s", "max_torque_ratio", "replan_ms_p50"):
        assert key in saved and np.isfinite(saved[key])
    assert (tmp_path / "report.html").exists()
    assert m["boxes"] == 1 and m["legs"] == 2 and m["segments_planned"] == 6
    assert 0.0 < m["max_torque_ratio"] <= 1.0
    assert m["planned_max_torque_ratio"] <= palletize.TORQUE_FRACTION * (1 + 1e-2)  # last grid point: extrapolated sdd
    assert m["cycle_time_s"] > m["motion_time_s"] > 0.0
