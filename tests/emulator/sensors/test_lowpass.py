"""The gyroscope's digital low-pass: the measured rate lags a changing rate by 1 / (2 pi f_c)."""

from __future__ import annotations

import math

import pytest

from emulator.chips import l3gd20
from emulator.sensors.lowpass import RateLowPass

MS = 1_000_000  # ns


def _ramp(f: RateLowPass, slope: float, period_ms: float, n: int) -> tuple[float, float]:
    """Feed x = slope * t every period; the last (input, output)."""
    x = y = 0.0
    for k in range(n + 1):
        t_ns = round(k * period_ms * MS)
        x = slope * t_ns * 1e-9
        y = f.filter((0.0, 0.0, x), t_ns)[2]
    return x, y


@pytest.mark.parametrize("period_ms", [1.0, 10.5, 40.0])
def test_a_ramp_lags_by_the_time_constant_whatever_the_sampling(period_ms):
    f = RateLowPass(12.5)
    x, y = _ramp(f, 100.0, period_ms, round(2000 / period_ms))
    assert (x - y) / 100.0 == pytest.approx(1.0 / (2 * math.pi * 12.5), rel=1e-6)


def test_a_step_settles_exponentially_and_a_constant_passes_unchanged():
    f = RateLowPass(12.5)
    assert f.filter((1.0, 2.0, 3.0), 0) == (1.0, 2.0, 3.0)  # the first input: settled
    assert f.filter((1.0, 2.0, 3.0), 50 * MS) == pytest.approx((1.0, 2.0, 3.0))
    f.reset()
    f.filter((0.0, 0.0, 0.0), 0)
    tau = f.tau_s
    # a step between two samples is a ramp over the interval (the chip sees only samples)
    y = f.filter((0.0, 0.0, 1.0), round(tau * 1e9))[2]
    assert y == pytest.approx(math.exp(-1.0), rel=1e-6)  # y(tau) of a ramp from 0 to 1 over tau
    assert f.filter((0.0, 0.0, 1.0), round(20 * tau * 1e9))[2] == pytest.approx(1.0, abs=1e-6)


def test_zero_cutoff_passes_through_and_time_not_advancing_holds():
    f = RateLowPass(0.0)
    assert f.filter((0.0, 0.0, 5.0), 0) == (0.0, 0.0, 5.0)
    assert f.filter((0.0, 0.0, 7.0), MS) == (0.0, 0.0, 7.0)
    g = RateLowPass(25.0)
    g.filter((0.0, 0.0, 0.0), 0)
    y = g.filter((0.0, 0.0, 1.0), 10 * MS)
    assert g.filter((0.0, 0.0, 9.0), 10 * MS) == y


def test_the_l3gd20_cutoff_follows_its_dr_bw_bits():
    # the sensor module writes DR = 00, BW = 00: 12.5 Hz at 95 Hz (datasheet DR/BW table)
    assert l3gd20.BW_HZ[0][0] == 12.5
    assert l3gd20.BW_HZ[3][3] == 100.0
