"""Headings compared: the one wrap the run's metrics and the recording share.

``math.degrees`` and ``math.radians`` are one multiplication each in CPython
(Modules/mathmodule.c: ``x * (180.0 / pi)``, ``x * (pi / 180.0)``); the compiled
core calls them as generic Python functions, so the hot paths multiply by the same
constants instead, which gives the same bits.
"""

from __future__ import annotations

import math
from typing import Final

DEG_PER_RAD: Final = 180.0 / math.pi  # math.degrees(x) == x * DEG_PER_RAD
RAD_PER_DEG: Final = math.pi / 180.0  # math.radians(x) == x * RAD_PER_DEG
_TURN_RAD: Final = 2.0 * math.pi


def wrap_deg(a_deg: float) -> float:
    """``a_deg`` wrapped into [-180, 180] degrees."""
    return math.remainder(a_deg * RAD_PER_DEG, _TURN_RAD) * DEG_PER_RAD
