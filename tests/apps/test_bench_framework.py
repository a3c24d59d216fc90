"""Benchmark plumbing: interleaved timing and the per-suite markdown sections."""

import time

from safecobot.apps.bench._report import markdown_table, write_section
from safecobot.apps.bench._timing import compare, fmt_time


def test_compare_orders_a_slow_and_a_fast_callable():
    res = compare({"fast": lambda: None, "slow": lambda: time.sleep(2e-4)}, rounds=3, target_s=2e-3)
    assert 0 < res["fast"] < res["slow"]
    assert res["slow"] >= 2e-4


def test_sections_are_replaced_in_place(tmp_path):
    md = tmp_path / "b.md"
    write_section(md, "one", "first")
    write_section(md, "two", "second")
    write_section(md, "one", "first again")
    text = md.read_text()
    assert text.count("bench:one:start") == 1 and "first again" in text and "second" in text
    assert text.index("first again") < text.index("second")


def test_formatting():
    assert fmt_time(1.5e-6) == "1.50 µs" and fmt_time(2e-9) == "2 ns" and fmt_time(3.0) == "3.00 s"
    assert markdown_table(["a", "b"], [[1, 2]]).splitlines() == ["| a | b |", "|---|---|", "| 1 | 2 |"]
