"""Test helpers of this folder (scenes on the twin, numpy references) importable by name."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
