"""Make the geometry test helpers (capsule_cases, capsule_oracles) importable."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
