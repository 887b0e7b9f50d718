from __future__ import annotations

import math

import pytest

from host.localization import GyroCalibration, calibrate_from_samples, calibrate_gyro
from host.localization.calibration import gyro_dps_per_digit


def test_bias_is_mean_of_samples() -> None:
    samples = [(10, -4, 2), (12, -6, 2), (14, -5, 5)]
    cal = calibrate_from_samples(samples, 0.00875)
    assert cal.bias_digits == pytest.approx((12.0, -5.0, 3.0))
    assert cal.samples == 3


@pytest.mark.parametrize(
    ("raw", "bias", "sens", "expected_rad_s"),
    [
        ((112, 0, 0), (12.0, 0.0, 0.0), 0.00875, (100 * 0.00875 * math.pi / 180, 0.0, 0.0)),
        ((0, 0, -1000), (0.0, 0.0, 0.0), 0.070, (0.0, 0.0, -70.0 * math.pi / 180)),
        ((5, 5, 5), (5.0, 5.0, 5.0), 0.0175, (0.0, 0.0, 0.0)),
    ],
)
def test_rate_formula(raw: tuple[int, int, int], bias: tuple[float, float, float], sens: float,
                      expected_rad_s: tuple[float, float, float]) -> None:
    assert GyroCalibration(bias, sens).rate_rad_s(raw) == pytest.approx(expected_rad_s)


def test_calibrate_gyro_takes_n_samples_with_waits() -> None:
    calls = {"read": 0, "wait": 0}

    def read() -> tuple[int, int, int]:
        calls["read"] += 1
        return (calls["read"], 0, 0)

    def wait() -> None:
        calls["wait"] += 1

    cal = calibrate_gyro(read, 0.00875, n=1000, wait=wait)
    assert calls == {"read": 1000, "wait": 999}
    assert cal.bias_digits[0] == pytest.approx(500.5)


@pytest.mark.parametrize(("fs", "dps"), [(250, 0.00875), (500, 0.0175), (2000, 0.070)])
def test_sensitivity_table(fs: int, dps: float) -> None:
    assert gyro_dps_per_digit(fs) == pytest.approx(dps)


@pytest.mark.parametrize("bad", [0, 1000, 245])
def test_unknown_full_scale(bad: int) -> None:
    with pytest.raises(ValueError):
        gyro_dps_per_digit(bad)


def test_no_samples() -> None:
    with pytest.raises(ValueError):
        calibrate_from_samples([], 0.00875)
