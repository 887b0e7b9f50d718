"""GET_IMU's sample counter as a reboot detector, one rule for the sync and async drivers.

``seq`` counts a unit's samples since the module booted (u16). Between two reads it can
advance by at most what the output data rate allows in the host time between them; an
advance far beyond that means the counter started again from zero - the module rebooted
while nobody was asking (a fresh boot's counter "advances" by ~65k modulo 2^16). The
driver then asks GET_STATUS, which decides (``check_reboot``). Without I/O: the caller
passes its clock and does the asking.
"""

from __future__ import annotations

from typing import Final

SEQ_MODULUS: Final = 1 << 16
# the module's ODR is RC-clocked (a few %); 1.5x and 5 samples cover that, the read's own
# time and a sample latched just before or after the request
SEQ_RATE_MARGIN: Final = 1.5
SEQ_SLACK_SAMPLES: Final = 5


class SeqWatch:
    """The last ``seq`` seen per IMU unit, and when."""

    def __init__(self) -> None:
        self._last: dict[int, tuple[int, float]] = {}

    def clear(self) -> None:
        """Forget every unit (after the module was configured again)."""
        self._last.clear()

    def restarted(self, unit: int, seq: int, now_s: float, odr_hz: float) -> bool:
        """Record ``seq`` read at ``now_s``; True when it cannot follow the last one."""
        last = self._last.get(unit)
        self._last[unit] = (seq, now_s)
        if last is None:
            return False
        advance = (seq - last[0]) % SEQ_MODULUS
        return advance > (now_s - last[1]) * odr_hz * SEQ_RATE_MARGIN + SEQ_SLACK_SAMPLES
