"""The host's clock seam: any object with ``now()`` in seconds and ``sleep(seconds)``."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float: ...

    def sleep(self, dt_s: float) -> None: ...


class SystemClock:
    """The robot's clock: monotonic time, real sleeps."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, dt_s: float) -> None:
        if dt_s > 0:
            time.sleep(dt_s)
