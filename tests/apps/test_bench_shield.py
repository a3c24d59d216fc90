"""``safecobot bench shield`` in its quick form: every case in its mode, both steps timed, its section."""

import json
from pathlib import Path

import pytest

from safecobot.apps.bench import SUITES, SUMMARIES
from safecobot.apps.bench import shield as B

pytestmark = pytest.mark.slow  # runs the benchmark end to end


def test_quick_bench_times_every_case_beside_the_avoidance_step_and_writes_its_section(tmp_path: Path):
    assert SUITES["shield"] == "safecobot.apps.bench.shield" and "shield" in SUMMARIES
    md = tmp_path / "benchmarks.md"
    md.write_text("# Benchmarks\n\n<!-- bench:control:start -->\nkept\n<!-- bench:control:end -->\n")
    res = B.run(quick=True, markdown=md, out=tmp_path)
    json.dumps(res)  # JSON-able, as the CLI writes it
    text = md.read_text()
    assert "<!-- bench:shield:start -->" in text and "kept" in text and "safecobot bench shield --quick" in text
    cases = res["cases"]
    # each state really is the case it is named after
    assert cases["free"]["modes"] == ["free"] and cases["scaled"]["modes"] == ["scaled"]
    assert cases["stopped"]["modes"] == ["stopped"] and cases["braking"]["modes"] == ["braking"]
    assert "scaled" in cases["scaled, coworker walking in"]["modes"]
    for case in B.SHIELD_CASES:
        assert 0.0 < cases[case]["p50_s"] <= cases[case]["p99_s"] < 0.1 and cases[case]["calls"] > 0
        if case in ("free", "scaled", "stopped"):
            assert cases[f"{case}: avoidance step"]["p50_s"] > 0.0
    assert res["worst_p50_s"] == max(cases[c]["p50_s"] for c in B.SHIELD_CASES)
    assert res["target_met"] == (res["worst_p50_s"] < B.TARGET_P50_S)
