"""Benchmark suites run by ``safecobot bench SUITE``.

Each suite is a module here with ``run(quick: bool, markdown: Path, out: Path) -> dict`` that
measures side by side in one process, prints a table, writes its section of the markdown file
``markdown`` (figures into ``img/`` beside it) and returns the figures it measured. The command
line passes ``out/bench/benchmarks.md`` (``--record``: ``docs/benchmarks.md``, the record).

The tables are static so that ``safecobot bench --help`` imports no suite; a test checks them
against the modules.
"""

#: Suite name -> module.
SUITES = {
    "dynamics": "safecobot.apps.bench.dynamics",
    "capsules": "safecobot.apps.bench.capsules",
    "twin": "safecobot.apps.bench.twin",
    "control": "safecobot.apps.bench.control",
    "perception": "safecobot.apps.bench.perception",
    "newton": "safecobot.apps.bench.newton",
    "kst": "safecobot.apps.bench.kst",
    "topp": "safecobot.apps.bench.topp",
    "cell": "safecobot.apps.bench.cell",
    "shield": "safecobot.apps.bench.shield",
}

#: Suite name -> what it measures, in one line (the first line of the module's docstring).
SUMMARIES = {
    "dynamics": "mass matrix, Christoffel symbols and the dynamics API vs Pinocchio",
    "capsules": "QR method vs Ericson for capsule distances (thesis Figs. 3.5-3.7)",
    "twin": "the cost of each part of the simulated cell and its real-time factor",
    "control": "the cost of one collision-avoidance step (thesis sec. 3.3.5) from Python",
    "perception": "the laser people detector's cost per scan on twin scans",
    "newton": "the Newton-method planar test (thesis sec. 3.4.3) over several seeds",
    "kst": "round-trip latency of the KST protocol on loopback",
    "topp": "time-optimal path parametrisation (thesis sec. 5.2.5) vs toppra",
    "cell": "the cell loop on the twin, the Python loop against the compiled loop",
    "shield": "the cost of one safety-shield step, next to the avoidance step",
}
