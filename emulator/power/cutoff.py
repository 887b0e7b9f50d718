"""Undervoltage comparator with hysteresis on the pack voltage (hardware.md section 2, T).

Off when the pack falls below 9.3 V; on again only when it reaches 9.6 V. After a
cutoff the load drops and the pack recovers by I * R, which stays inside the 0.3 V
band, so a loaded pack near the threshold switches once instead of chattering.
"""

from __future__ import annotations

OFF_BELOW_V = 9.3    # (T)
ON_AT_V = 9.6        # (T)
# The rising threshold is met within this margin: setting the pack to exactly 9.6 V
# leaves the terminal a fraction of a millivolt lower under the auxiliary line's load
# (A: comparator and divider tolerance are far larger than this).
TOLERANCE_V = 0.001


class UndervoltageCutoff:
    __slots__ = ("off_below_v", "on_at_v", "on", "transitions")

    def __init__(self, off_below_v: float = OFF_BELOW_V, on_at_v: float = ON_AT_V,
                 initial_v: float | None = None) -> None:
        if not on_at_v > off_below_v:
            raise ValueError(f"hysteresis needs on_at_v ({on_at_v}) > off_below_v ({off_below_v})")
        self.off_below_v = off_below_v
        self.on_at_v = on_at_v
        self.on = True if initial_v is None else initial_v >= on_at_v - TOLERANCE_V
        self.transitions = 0

    def update(self, pack_v: float) -> bool:
        """Feed the pack voltage; returns True when the output changed."""
        if self.on:
            if pack_v < self.off_below_v:
                self.on = False
                self.transitions += 1
                return True
        elif pack_v >= self.on_at_v - TOLERANCE_V:
            self.on = True
            self.transitions += 1
            return True
        return False
