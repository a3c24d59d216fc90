"""The control benchmark on a quick run (the recorded run is `safecobot bench control`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from safecobot.apps.bench import SUITES
from safecobot.apps.bench import control as B
from safecobot.control import AvoidanceController


def test_scene_puts_the_coworker_inside_the_zone():
    for k in B.HUMAN_SIZES:
        m, q, goal, H, V = B.scene(k)
        assert H.shape == (k, 7) and V.shape == (k, 2, 3) and len(m.capsules) == 4
        _, info = AvoidanceController(m).step(q, np.zeros(7), goal, H, V)
        assert info.in_safety_zone and info.v_rep > 0


@pytest.mark.slow  # runs the benchmark end to end
def test_quick_run_writes_its_section(tmp_path: Path):
    assert SUITES["control"] == "safecobot.apps.bench.control"
    md = tmp_path / "benchmarks.md"
    md.write_text("# Benchmarks\n\n<!-- bench:twin:start -->\nkept\n<!-- bench:twin:end -->\n")
    res = B.run(quick=True, markdown=md, out=tmp_path)
    text = md.read_text()
    assert "kept" in text and "<!-- bench:control:start -->" in text and "## Control" in text
    assert [r["k"] for r in res["rows"]] == list(B.HUMAN_SIZES)
    for r in res["rows"]:
        assert 0 < r["step"]["p50_s"] <= r["step"]["p99_s"] <= r["step"]["max_s"]
        assert r["max_abs_diff_vs_reference"] < 1e-12
        assert r["numpy_reference"]["p50_s"] > r["step"]["p50_s"]
    assert res["target_met"] in (True, False)
