"""The newton benchmark on a quick run (the recorded run is `safecobot bench newton`)."""

import json
from pathlib import Path

import pytest

from safecobot.apps.bench import SUITES
from safecobot.apps.bench import newton as B

pytestmark = pytest.mark.slow  # runs the benchmark end to end


def test_quick_run_writes_section_metrics_and_report(tmp_path: Path, monkeypatch):
    monkeypatch.setattr(B, "SEEDS_QUICK", (8,))
    assert SUITES["newton"] == "safecobot.apps.bench.newton"
    md = tmp_path / "benchmarks.md"
    md.write_text("# Benchmarks\n\n<!-- bench:twin:start -->\nkept\n<!-- bench:twin:end -->\n")
    res = B.run(quick=True, markdown=md, out=tmp_path)
    text = md.read_text()
    assert "kept" in text and "<!-- bench:newton:start -->" in text and "## Newton" in text
    saved = json.loads((tmp_path / "newton" / "metrics.json").read_text())
    for k in (
        "iterations_newton",
        "iterations_gd",
        "iterations_momentum",
        "min_clearance_newton_m",
        "min_clearance_gd_m",
        "newton_iteration_us",
        "penetration",
    ):
        assert k in saved
    assert res["seeds"] == [8] and res["penetration"] is False
    assert res["newton_iteration_us"] > 0.0
    assert set(saved["scenes"]) == {"open", "cluttered-start"} and "Scene *cluttered-start*" in text
    assert saved["iterations_gd"] == saved["scenes"]["cluttered-start"]["iterations_gd"]  # top level: the default scene
    stiff = saved["stiff_attraction"]
    assert stiff["k_att"] == 1.0 and set(stiff["scenes"]) == {"open", "cluttered-start"}
    assert "attraction 10x stiffer" in text
    for scene, m in saved["scenes"].items():
        assert m["status"][0][0] == "reached" and m["iterations_newton"][0] < m["iterations_gd"][0]
        # the gradient's count falls with a stiffer attraction (its step is held by the repulsion)
        assert stiff["scenes"][scene]["iterations_gd"][0] < m["iterations_gd"][0]
        assert (tmp_path / "newton" / scene / "seed8" / "report.html").exists()
    assert (tmp_path / "newton" / "report.html").exists()
