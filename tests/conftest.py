"""Shared fixtures and the path of the test helpers (oracles, models)."""

from __future__ import annotations

import sys
from pathlib import Path

from safecobot._gl import prefer_headless_gl

prefer_headless_gl()  # offscreen rendering; must precede the first `import mujoco`

import numpy as np  # noqa: E402
import pytest  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))

from models import MODELS  # noqa: E402


@pytest.fixture(params=list(MODELS), ids=list(MODELS))
def model(request):
    return MODELS[request.param]


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


def pytest_sessionfinish(session, exitstatus):
    """A run that collected tests but passed none of them (all skipped or deselected) fails."""
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None or exitstatus != 0 or getattr(session.config, "workerinput", None) is not None:
        return
    if not reporter.stats.get("passed"):
        reporter.write_line("no test passed: a run that tests nothing must not succeed", red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
