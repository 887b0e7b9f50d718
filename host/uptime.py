"""A module's uptime counter as the host sees it: its wrap, its tolerances, the reboot test.

GET_STATUS' ``uptime_ms`` and GET_ENCODERS' latch timestamp are the module's u32
millisecond counter (protocol-v1.md section 4). The driver's reboot detection
(``host.drivers.base``) and the encoders' plausibility rules (``host.plausibility``) judge
it by the same facts, kept here: below both, so that neither imports the other's package.
"""

from __future__ import annotations

from typing import Final

UPTIME_WRAP_MS: Final = 1 << 32
_WRAP_WINDOW_MS: Final = 600_000  # a drop from the last 10 min of the range to its first 10 min is a wrap
UPTIME_SLACK_MS: Final = 100
"""Latching delay of a returned timestamp plus the bus time of the read (A)."""
UPTIME_RATE_TOLERANCE: Final = 0.02
"""Module clock (internal RC or crystal) against the host's, generous (A)."""


def uptime_floor_ms(last_ms: int | None, last_t_s: float, now_s: float) -> int | None:
    """The least uptime a module seen at ``last_ms`` (host time ``last_t_s``) can show at
    ``now_s`` if it did not reboot; None before the first reading.

    Up to ``UPTIME_SLACK_MS`` below ``last_ms`` soon after it: a latched timestamp (the
    encoders') can be a few ms older than an uptime read just before (GET_STATUS's), and
    taking that for a reboot cost a GET_STATUS on one host tick in twenty."""
    if last_ms is None:
        return None
    floor = last_ms + int((now_s - last_t_s) * 1000.0 * (1.0 - UPTIME_RATE_TOLERANCE)) - UPTIME_SLACK_MS
    return floor % UPTIME_WRAP_MS if floor >= 0 else 0


def uptime_went_back(new_ms: int, last_ms: int) -> bool:
    """Whether ``new_ms`` is behind ``last_ms`` other than by the counter's u32 wrap."""
    if new_ms >= last_ms:
        return False
    return not (last_ms > UPTIME_WRAP_MS - _WRAP_WINDOW_MS and new_ms < _WRAP_WINDOW_MS)
