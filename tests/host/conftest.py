from __future__ import annotations

import sys
from pathlib import Path

# the repository is not necessarily installed; make host/ importable from a plain `pytest`
_ROOT = str(Path(__file__).resolve().parents[2])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)
