"""Wheel odometry of the skid-steer robot.

A side's travel is the mean of its two wheels; the body moves on the exact arc
that those travels define with the odometric track (hardware.md section 1).
Counts are the controller's wrapping i32 counters; differences are taken
modulo 2^32, so a wrap between two readings is harmless.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar, Final

from host.frozen import FrozenValue
from host.robot_constants import (
    ENCODER_COUNTS_PER_REV,
    LEFT_WHEELS,
    RIGHT_WHEELS,
    TRACK_MM,
    WHEEL_DIAMETER_MM,
)


def count_delta(new: int, old: int, bits: int = 32) -> int:
    """Signed difference of two wrapping two's-complement counters."""
    m = 1 << bits
    half = m >> 1
    return ((new - old + half) % m) - half


class OdometryStep(FrozenValue):
    FIELDS: ClassVar[tuple[str, ...]] = ("left_mm", "right_mm")

    def __init__(self, left_mm: float, right_mm: float) -> None:
        self.left_mm: Final = left_mm
        self.right_mm: Final = right_mm

    @property
    def centre_mm(self) -> float:
        return 0.5 * (self.left_mm + self.right_mm)

    def dtheta_rad(self, track_mm: float) -> float:
        return (self.right_mm - self.left_mm) / track_mm


def arc_displacement(ds_mm: float, dtheta_rad: float, heading_rad: float) -> tuple[float, float]:
    """World-frame displacement of moving ``ds_mm`` along an arc turning by ``dtheta_rad``
    from ``heading_rad``: exact for a constant-curvature step."""
    if abs(dtheta_rad) < 1e-9:
        # second-order expansion avoids 0/0 and keeps the straight-line case exact
        mid = heading_rad + 0.5 * dtheta_rad
        return ds_mm * math.cos(mid), ds_mm * math.sin(mid)
    r = ds_mm / dtheta_rad
    h1 = heading_rad + dtheta_rad
    return r * (math.sin(h1) - math.sin(heading_rad)), -r * (math.cos(h1) - math.cos(heading_rad))


class WheelOdometry:
    """Turns successive encoder readings into side travels, and integrates its own pose."""

    def __init__(
        self,
        wheel_diameter_mm: float = WHEEL_DIAMETER_MM,
        track_mm: float = TRACK_MM,
        counts_per_rev: int = ENCODER_COUNTS_PER_REV,
    ) -> None:
        self.wheel_diameter_mm = wheel_diameter_mm
        self.track_mm = track_mm
        self.counts_per_rev = counts_per_rev
        self.mm_per_count = math.pi * wheel_diameter_mm / counts_per_rev
        self._last: tuple[int, ...] | None = None
        self._epoch: object = None
        self.x_mm = 0.0
        self.y_mm = 0.0
        self.heading_rad = 0.0
        self.distance_mm = 0.0  # centre path length, unsigned sum
        # the wheel indices as lists: compiled, a list loop is native, a tuple's is an iterator
        self._left_wheels = list(LEFT_WHEELS)
        self._right_wheels = list(RIGHT_WHEELS)

    def rebaseline(self) -> None:
        """Forget the previous reading (e.g. the controller rebooted and its counts restarted)."""
        self._last = None

    def step(self, counts: Sequence[int], epoch: object = None) -> OdometryStep:
        """Travel since the previous reading. The first reading, or one from a new ``epoch``
        (boot of the controller), only sets the baseline."""
        if len(counts) != 4:
            raise ValueError(f"need 4 wheel counts, got {len(counts)}")
        # index loops, not generators or zip: compiled, each of those is a Python-level
        # iterator on every tick of the motion loop (the sums are the same ints); ``cur``
        # one Python tuple, as a fixed-size one would be boxed again at every use below
        cur: tuple[int, ...] = (int(counts[0]), int(counts[1]), int(counts[2]), int(counts[3]))
        last = self._last
        if last is None or epoch != self._epoch:
            self._last = cur
            self._epoch = epoch
            return OdometryStep(0.0, 0.0)
        d = [count_delta(cur[i], last[i]) for i in range(4)]
        self._last = cur
        k = self.mm_per_count
        left_sum = 0
        for i in self._left_wheels:
            left_sum += d[i]
        right_sum = 0
        for i in self._right_wheels:
            right_sum += d[i]
        left = k * left_sum / len(LEFT_WHEELS)
        right = k * right_sum / len(RIGHT_WHEELS)
        st = OdometryStep(left, right)
        dth = st.dtheta_rad(self.track_mm)
        dx, dy = arc_displacement(st.centre_mm, dth, self.heading_rad)
        self.x_mm += dx
        self.y_mm += dy
        self.heading_rad += dth
        self.distance_mm += abs(st.centre_mm)
        return st
