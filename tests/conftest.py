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
