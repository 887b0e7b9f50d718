"""Fast scalar draws from a numpy Generator.

Drawing one normal at a time from numpy costs microseconds; the chips need a
few per sample (the current sensors one per reading). The pool draws a block at once and hands out Python floats,
which keeps the per-sample work pure scalar math while every number still
comes from the chip's own Generator (same seed, same bytes).
"""

from __future__ import annotations

import numpy as np

_BLOCK = 2048


class NormalPool:
    """Standard normal variates, drawn in blocks from ``rng``."""

    __slots__ = ("_rng", "_buf", "_i")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._buf: list[float] = []
        self._i = 0

    def take(self) -> float:
        i = self._i
        if i >= len(self._buf):
            self._buf = self._rng.standard_normal(_BLOCK).tolist()
            i = 0
        self._i = i + 1
        return self._buf[i]

    def skip(self, n: int) -> None:
        """Pass over the next ``n`` variates, as ``n`` ``take()`` calls would (the same draws
        from the Generator)."""
        i = self._i
        size = len(self._buf)
        while n > 0:
            if i >= size:
                self._buf = self._rng.standard_normal(_BLOCK).tolist()
                size = len(self._buf)
                i = 0
            step = n if n < size - i else size - i
            i += step
            n -= step
        self._i = i

    def take3(self) -> tuple[float, float, float]:
        """The next three variates, as three ``take()`` calls would give them (one call
        instead of three: an inertial sample needs three or six)."""
        i = self._i
        buf = self._buf
        if i + 3 <= len(buf):
            self._i = i + 3
            return buf[i], buf[i + 1], buf[i + 2]
        return self.take(), self.take(), self.take()
