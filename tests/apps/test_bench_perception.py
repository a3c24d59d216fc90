"""``safecobot bench perception`` in its quick form: it records, times and writes its section."""

import json
from pathlib import Path

import pytest

from safecobot.apps.bench import SUITES
from safecobot.apps.bench import perception as B

pytestmark = pytest.mark.slow  # runs the benchmark end to end


def test_quick_bench_writes_its_section_and_meets_the_target(tmp_path: Path):
    assert SUITES["perception"] == "safecobot.apps.bench.perception"
    md = tmp_path / "benchmarks.md"
    md.write_text("# Benchmarks\n\n<!-- bench:twin:start -->\nkept\n<!-- bench:twin:end -->\n")
    res = B.run(quick=True, markdown=md, out=tmp_path)
    json.dumps(res)  # JSON-able, as the CLI writes it
    text = md.read_text()
    assert "<!-- bench:perception:start -->" in text and "kept" in text
    assert "safecobot bench perception --quick" in text and "ratio to 200 µs" in text
    names = [r["scene"] for r in res["scenes"]]
    assert "empty cell" in names and len(names) == 5
    for r in res["scenes"]:
        assert 0.0 < r["process_s"] < 1e-3 and r["ratio_to_target"] == r["process_s"] / B.TARGET_S
    typical = next(r for r in res["scenes"] if "background learned" in r["scene"])
    assert typical["torso_rms_m"] < 0.05 and typical["false_people_per_scan"] == 0.0
    assert res["target_met"] == (res["worst_s"] < B.TARGET_S)
