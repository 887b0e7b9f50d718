"""ams AS5306 magnetic encoder on a 36-pole-pair ring, counted by the MCU in quadrature.

hardware.md section 3 (T): 160 steps per pole pair x 36 pole pairs = 5760 counts per
wheel revolution. The encoder reads the wheel's own rotation, so tyre slip appears
as odometry error. AS5306's 12 m/s surface-speed limit is far above the wheel's
2.5 rev/s and is not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from emulator.params import param

POLE_PAIRS = 36               # (T)
STEPS_PER_POLE_PAIR = 160     # (T)
COUNTS_PER_REV: int = POLE_PAIRS * STEPS_PER_POLE_PAIR  # 5760


class QuadratureEncoder:
    """Count = floor(angle in counts + phase) - floor(phase); direction from the angle's sign."""

    __slots__ = ("counts_per_rad", "_phase", "_phase0", "offset", "frozen_at")

    def __init__(self, params: EncoderParams | None = None, phase: float = 0.5) -> None:
        p = params if params is not None else EncoderParams()
        self.counts_per_rad = p.counts_per_rev / (2.0 * math.pi)
        self._phase = phase % 1.0
        self._phase0 = math.floor(self._phase)
        # fault injection: counts lost or gained (glitch), and a dropout's frozen count
        self.offset = 0
        self.frozen_at: int | None = None

    def count(self, wheel_angle_rad: float) -> int:
        if self.frozen_at is not None:
            return self.frozen_at
        return (
            math.floor(wheel_angle_rad * self.counts_per_rad + self._phase) - self._phase0
            + self.offset
        )

    def drop_out(self, wheel_angle_rad: float) -> None:
        """Signal lost (magnet gap, broken wire): the MCU's counter stops where it is."""
        self.frozen_at = self.count(wheel_angle_rad)

    def glitch(self, counts: int) -> None:
        """Spurious edges: the count jumps by ``counts`` (signed)."""
        self.offset += counts

    def restore(self, wheel_angle_rad: float) -> None:
        """Signal back: counting resumes from the frozen value; the rotation meanwhile is lost."""
        if self.frozen_at is None:
            return
        frozen = self.frozen_at
        self.frozen_at = None
        self.offset += frozen - self.count(wheel_angle_rad)


@dataclass
class EncoderParams:
    """AS5306 on a 36-pole-pair ring."""

    counts_per_rev: int = param(COUNTS_PER_REV, unit="counts", min=1, doc="quadrature counts per wheel revolution (T)")
