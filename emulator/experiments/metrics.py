"""Localization error measures: estimate against ground truth."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from emulator.world.angles import wrap_deg  # noqa: F401 - the run and tests take it from here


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
    n = len(samples)
    if n < 2:
        return 0.0, 0.0
    cols = np.array([(s.t_s, s.est_x_m, s.est_y_m, s.est_heading_rad, s.true_x_m, s.true_y_m,
                      s.true_heading_rad) for s in samples], dtype=float).T
    t, ex, ey, eh, tx, ty, th = cols
    ce, se, ct, st = np.cos(eh), np.sin(eh), np.cos(th), np.sin(th)
    # the pairs of one lag k at a time, as whole arrays (a run has ~10^5 pairs); each lag's
    # worst pair is then evaluated again in scalar math, so the figures are exactly those of
    # a pair-by-pair loop, whatever the last bit of numpy's vectorised cos and hypot
    best_p: tuple[float, int, int] = (-1.0, 0, 0)
    best_h: tuple[float, int, int] = (-1.0, 0, 0)
    for k in range(1, n):
        i = np.nonzero(t[k:] - t[:-k] <= span_s + 1e-9)[0]
        if i.size == 0:
            break  # samples are in time order: a longer lag spans more
        j = i + k
        dxe, dye = ex[j] - ex[i], ey[j] - ey[i]
        dxt, dyt = tx[j] - tx[i], ty[j] - ty[i]
        p = np.hypot(ce[i] * dxe + se[i] * dye - (ct[i] * dxt + st[i] * dyt),
                     -se[i] * dxe + ce[i] * dye - (-st[i] * dxt + ct[i] * dyt))
        m = int(np.argmax(p))
        if p[m] > best_p[0]:
            best_p = (float(p[m]), int(i[m]), int(j[m]))
        dh = np.abs(np.remainder((eh[j] - eh[i]) - (th[j] - th[i]) + np.pi, 2 * np.pi) - np.pi)
        m = int(np.argmax(dh))
        if dh[m] > best_h[0]:
            best_h = (float(dh[m]), int(i[m]), int(j[m]))
    return (_pair_heading_deg(samples[best_h[1]], samples[best_h[2]]),
            _pair_position_m(samples[best_p[1]], samples[best_p[2]]))


def _pair_position_m(a: Sample, b: Sample) -> float:
    de = _local(b.est_x_m - a.est_x_m, b.est_y_m - a.est_y_m, a.est_heading_rad)
    dt = _local(b.true_x_m - a.true_x_m, b.true_y_m - a.true_y_m, a.true_heading_rad)
    return math.hypot(de[0] - dt[0], de[1] - dt[1])


def _pair_heading_deg(a: Sample, b: Sample) -> float:
    dh = (b.est_heading_rad - a.est_heading_rad) - (b.true_heading_rad - a.true_heading_rad)
    return abs(math.degrees(math.remainder(dh, 2 * math.pi)))
