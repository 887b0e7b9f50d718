"""The statistics docs/gen_fidelity.py quotes (emulator/experiments/stats.py)."""

from __future__ import annotations

import math

import pytest

from emulator.experiments.stats import mean_abs, mean_sem, miss_probability, spearman, within_band


def test_mean_abs_and_its_standard_error() -> None:
    m, sem = mean_abs([1.0, -3.0, 2.0, -2.0])
    assert m == pytest.approx(2.0)
    assert sem == pytest.approx(math.sqrt(2.0 / 3.0) / 2.0)  # s = sqrt(2/3), n = 4
    assert math.isnan(mean_abs([-1.5])[1]) and mean_abs([-1.5])[0] == 1.5
    with pytest.raises(ValueError):
        mean_abs([])


@pytest.mark.parametrize("ratio, ok", [(1.0, True), (0.5, True), (2.0, True), (0.49, False), (2.01, False)])
def test_within_band(ratio: float, ok: bool) -> None:
    assert within_band(ratio, 2.0) is ok


def test_miss_probability_shrinks_with_runs_and_is_reproducible() -> None:
    one = miss_probability(1.0, 1.0, 1, 2.0, draws=50_000)
    many = miss_probability(1.0, 1.0, 20, 2.0, draws=50_000)
    assert 0.2 < one < 0.5 and many < 0.01 < one
    assert miss_probability(1.0, 1.0, 5, 2.0, draws=10_000) == miss_probability(1.0, 1.0, 5, 2.0, draws=10_000)
    # a model whose mean is 3x the reference misses almost always
    assert miss_probability(3.0, 1.0, 20, 2.0, draws=10_000) > 0.95  # ~2 sigma of a 17 % spread
    assert math.isnan(miss_probability(float("nan"), 1.0, 5, 2.0))


@pytest.mark.parametrize("xs, ys, rho", [
    ([1, 2, 3, 4], [10, 20, 30, 40], 1.0),
    ([1, 2, 3, 4], [4, 3, 2, 1], -1.0),
    ([1, 2, 3, 4], [1, 3, 2, 4], 0.8),           # one swapped pair: 1 - 6 * 2 / (4 * 15)
    ([1, 2, 2, 3], [1, 2, 3, 4], 0.9486832980505138),  # a tie gets the mean rank
    ([1, 1, 1], [1, 2, 3], 0.0),                 # no ranking on one side
])
def test_spearman(xs: list[float], ys: list[float], rho: float) -> None:
    assert spearman(xs, ys) == pytest.approx(rho)


def test_mean_sem_is_the_signed_mean_and_its_standard_error():
    m, se = mean_sem([1.0, -1.0, 3.0, 1.0])
    assert m == 1.0 and se == pytest.approx(math.sqrt(8.0 / 3.0) / 2.0)
    assert math.isnan(mean_sem([2.0])[1])
    with pytest.raises(ValueError, match="no values"):
        mean_sem([])
