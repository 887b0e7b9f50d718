"""Headings compared: the one wrap the run's metrics and the recording share."""

from __future__ import annotations

import math


def wrap_deg(a_deg: float) -> float:
    """``a_deg`` wrapped into [-180, 180] degrees."""
    return math.degrees(math.remainder(math.radians(a_deg), 2 * math.pi))
