"""Statistics of repeated experiment runs against the thesis's figures (docs/fidelity.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def mean_abs(values: Sequence[float]) -> tuple[float, float]:
    """Mean of |v| and its standard error (NaN for fewer than two values)."""
    a = np.abs(np.asarray(values, dtype=float))
    if a.size == 0:
        raise ValueError("mean_abs of no values")
    m = float(a.mean())
    sem = float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else float("nan")
    return m, sem


def mean_sem(values: Sequence[float]) -> tuple[float, float]:
    """Mean and its standard error (NaN for fewer than two values)."""
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        raise ValueError("mean_sem of no values")
    sem = float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else float("nan")
    return float(a.mean()), sem


def within_band(ratio: float, band: float) -> bool:
    """``ratio`` within a factor ``band`` of 1 (both ways)."""
    return 1.0 / band <= ratio <= band


def miss_probability(mean_abs_value: float, reference: float, n: int, band: float,
                     draws: int = 200_000, seed: int = 0) -> float:
    """P(the mean of |x| over n runs falls outside a factor ``band`` of ``reference``) when x
    is zero-mean Gaussian with E|x| = ``mean_abs_value``. Monte Carlo, seeded, so a document
    that quotes it is reproducible."""
    if not math.isfinite(mean_abs_value):
        return float("nan")
    sigma = mean_abs_value * math.sqrt(math.pi / 2.0)  # E|x| = sigma sqrt(2 / pi)
    m = np.abs(np.random.default_rng(seed).normal(0.0, sigma, (draws, n))).mean(axis=1)
    return float(np.mean((m < reference / band) | (m > reference * band)))


def spearman(xs: Sequence[float], ys: Sequence[float]) -> float:
    """Spearman rank correlation (ties get their mean rank); 0 when either side is constant."""
    from scipy.stats import spearmanr

    if len(xs) != len(ys):
        raise ValueError(f"spearman needs pairs, got {len(xs)} and {len(ys)} values")
    if len(set(xs)) < 2 or len(set(ys)) < 2:
        return 0.0
    return float(spearmanr(xs, ys).statistic)
