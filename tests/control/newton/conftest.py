import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))  # newton_reference.py, the plain-numpy reference
