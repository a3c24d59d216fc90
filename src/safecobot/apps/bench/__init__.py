"""Benchmark suites run by ``safecobot bench SUITE``.

Each suite is a module here with ``run(quick: bool, markdown: Path, out: Path) -> dict`` that
measures side by side in one process, prints a table, writes its section of
``docs/benchmarks.md`` and returns the figures it measured.
"""

SUITES = {
    "dynamics": "safecobot.apps.bench.dynamics",
    "capsules": "safecobot.apps.bench.capsules",
    "twin": "safecobot.apps.bench.twin",
    "control": "safecobot.apps.bench.control",
    "perception": "safecobot.apps.bench.perception",
    "newton": "safecobot.apps.bench.newton",
    "kst": "safecobot.apps.bench.kst",
    "topp": "safecobot.apps.bench.topp",
}
