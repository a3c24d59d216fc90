"""``safecobot bench cell`` in its quick form: both loops, identical records, its section."""

import json
from pathlib import Path

import pytest

from safecobot.apps.bench import SUITES
from safecobot.apps.bench import cell as B

pytestmark = pytest.mark.slow  # runs the benchmark end to end


def test_quick_bench_compares_the_loops_and_writes_its_section(tmp_path: Path):
    assert SUITES["cell"] == "safecobot.apps.bench.cell"
    md = tmp_path / "benchmarks.md"
    md.write_text("# Benchmarks\n\n<!-- bench:twin:start -->\nkept\n<!-- bench:twin:end -->\n")
    res = B.run(quick=True, markdown=md, out=tmp_path)
    json.dumps(res)  # JSON-able, as the CLI writes it
    text = md.read_text()
    assert "<!-- bench:cell:start -->" in text and "kept" in text and "safecobot bench cell --quick" in text
    assert res["records_identical"] == [True]
    assert res["median_compiled"] > res["median_python"] > 0.0
    assert res["ratio"] == pytest.approx(res["median_compiled"] / res["median_python"])
    assert res["target_met"] == (res["median_compiled"] >= B.TARGET_RTF)
    assert all(0.0 < v < 1e-2 for v in res["parts_s"].values())
    assert res["metrics"]["simulated_s"] == pytest.approx(6.0)
