"""Localization error measures: estimate against ground truth."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Sample:
    """Estimate and truth at one instant, both in the world frame (m, rad)."""

    t_s: float
    est_x_m: float
    est_y_m: float
    est_heading_rad: float
    true_x_m: float
    true_y_m: float
    true_heading_rad: float


def _local(dx: float, dy: float, heading: float) -> tuple[float, float]:
    c, s = math.cos(heading), math.sin(heading)
    return c * dx + s * dy, -s * dx + c * dy


def wrap_deg(a_deg: float) -> float:
    return math.degrees(math.remainder(math.radians(a_deg), 2 * math.pi))


def final_error(s: Sample) -> tuple[float, float]:
    """(position m, heading deg) of the estimate against the truth."""
    pos = math.hypot(s.est_x_m - s.true_x_m, s.est_y_m - s.true_y_m)
    head = abs(math.degrees(math.remainder(s.est_heading_rad - s.true_heading_rad, 2 * math.pi)))
    return pos, head


def window_errors(samples: Sequence[Sample], span_s: float = 10.0) -> tuple[float, float]:
    """Worst (heading deg, position m) error that builds up within any ``span_s`` window.

    The thesis's goal speaks of the error gathered in 10 s: for each pair of
    samples at most ``span_s`` apart, the estimate's motion from the first is
    compared with the truth's, each expressed in its own frame at the first
    sample (as if the estimate had been reset to the truth there).
    """
    worst_h = worst_p = 0.0
    n = len(samples)
    for i in range(n):
        a = samples[i]
        for j in range(i + 1, n):
            b = samples[j]
            if b.t_s - a.t_s > span_s + 1e-9:
                break
            de = _local(b.est_x_m - a.est_x_m, b.est_y_m - a.est_y_m, a.est_heading_rad)
            dt = _local(b.true_x_m - a.true_x_m, b.true_y_m - a.true_y_m, a.true_heading_rad)
            p = math.hypot(de[0] - dt[0], de[1] - dt[1])
            if p > worst_p:
                worst_p = p
            dh = (b.est_heading_rad - a.est_heading_rad) - (b.true_heading_rad - a.true_heading_rad)
            h = abs(math.degrees(math.remainder(dh, 2 * math.pi)))
            if h > worst_h:
                worst_h = h
    return worst_h, worst_p
