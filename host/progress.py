"""Progress of long work on stderr, for a person at a terminal and for a log alike.

On a terminal: one line, redrawn in place (``label [#####.....] 12/60  detail  ETA 40 s``)
and erased at the end, so that what the command prints next is not preceded by a copy of
it. Elsewhere (a pipe, a CI log, ``nohup``), where a redrawn line would arrive only as its
last state: a whole line every ``every_s`` seconds and one at the end, so the log shows the
work moving and how it ended.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

EVERY_S = 5.0  # between lines in a log: often enough to see it move, rare enough to read
BAR_WIDTH = 30


class Progress:
    """``update(done)`` as work ends, ``close()`` at the end (also after an error)."""

    def __init__(self, label: str, total: int, unit: str = "", *, enabled: bool = True,
                 stream: TextIO | None = None, tty: bool | None = None,
                 every_s: float = EVERY_S, now: Callable[[], float] = time.monotonic) -> None:
        self.label = label
        self.total = total
        self.unit = f" {unit}" if unit else ""  # what is counted: "runs", "checks"
        self.done = 0
        self.detail = ""
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.every_s = every_s
        self._now = now
        self._t0 = now()
        self._last_line_s = self._t0
        self._drawn = 0  # characters of the redrawn line on the terminal
        self._logged_done = -1
        self._started = False  # an update came: a run that failed before it says nothing

    def update(self, done: int, detail: str = "") -> None:
        self.done, self.detail = done, detail
        self._started = True
        if not self.enabled:
            return
        if self.tty:
            self._draw(self._bar())
        elif self._now() - self._last_line_s >= self.every_s:
            self._log_line()

    def close(self) -> None:
        """Erase the terminal's line; in a log, the last state (unless just written)."""
        if not self.enabled or not self._started:
            return
        if self.tty:
            self._draw("")
        elif self._logged_done != self.done:
            self._log_line()

    # -- the two forms ----------------------------------------------------------------
    def _elapsed_s(self) -> float:
        return self._now() - self._t0

    def _eta(self, sep: str) -> str:
        if not 0 < self.done < self.total:
            return ""
        left_s = self._elapsed_s() / self.done * (self.total - self.done)
        return f"{sep}ETA {left_s:.0f} s"

    def _bar(self) -> str:
        filled = BAR_WIDTH * min(self.done, self.total) // max(self.total, 1)
        detail = f"  {self.detail}" if self.detail else ""
        return (f"{self.label} [{'#' * filled}{'.' * (BAR_WIDTH - filled)}] "
                f"{self.done}/{self.total}{self.unit}{detail}{self._eta('  ')}")

    def _draw(self, text: str) -> None:
        pad = " " * max(self._drawn - len(text), 0)
        self.stream.write(f"\r{text}{pad}" + ("\r" if not text else ""))
        self.stream.flush()
        self._drawn = len(text)

    def _log_line(self) -> None:
        detail = f", {self.detail}" if self.detail else ""
        self.stream.write(f"{self.label}: {self.done}/{self.total}{self.unit}{detail}, "
                          f"{self._elapsed_s():.0f} s{self._eta(', ')}\n")
        self.stream.flush()
        self._last_line_s = self._now()
        self._logged_done = self.done
