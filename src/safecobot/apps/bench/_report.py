"""Benchmark results as markdown, one section per suite (out/bench/benchmarks.md; the record: docs/benchmarks.md)."""

from __future__ import annotations

import os
import platform
import re
from datetime import UTC, datetime
from pathlib import Path

_HEADER = """# Benchmarks

Every figure below was produced by the command named in its section, on the machine it names.
Comparisons inside a section are measured side by side in one process (interleaved rounds,
medians), so read the **ratios**: absolute times move with the machine's load.
"""


def machine_description() -> str:
    """CPU model, core count, Python and key library versions."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import numba
    import numpy

    libs = f"numpy {numpy.__version__}, numba {numba.__version__}"
    try:
        import pinocchio

        libs += f", pinocchio {pinocchio.__version__}"
    except ImportError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {libs}"


def write_section(markdown: Path, suite: str, body: str) -> None:
    """Replace (or append) the section of ``suite`` in ``markdown``, keeping the others."""
    markdown = Path(markdown)
    start, end = f"<!-- bench:{suite}:start -->", f"<!-- bench:{suite}:end -->"
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    block = f"{start}\n{body.rstrip()}\n\n_Recorded {stamp}._\n{end}"
    text = markdown.read_text() if markdown.exists() else _HEADER
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.S)
    if pattern.search(text):
        text = pattern.sub(lambda _: block, text)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    markdown.parent.mkdir(parents=True, exist_ok=True)
    markdown.write_text(text)


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)
