"""Gyroscope calibration of the thesis (section 5.1.3): at rest, n samples per axis, mean = bias;
rate = (raw - bias) x sensitivity [dps/digit] x pi / 180."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from host.robot_constants import GYRO_CALIBRATION_SAMPLES, L3GD20_MDPS_PER_DIGIT

Vector3 = tuple[float, float, float]


def gyro_dps_per_digit(full_scale_dps: int) -> float:
    try:
        return L3GD20_MDPS_PER_DIGIT[full_scale_dps] / 1000.0
    except KeyError:
        raise ValueError(f"no L3GD20 full scale of {full_scale_dps} dps") from None


@dataclass(frozen=True)
class GyroCalibration:
    bias_digits: Vector3 = (0.0, 0.0, 0.0)
    sensitivity_dps_per_digit: float = L3GD20_MDPS_PER_DIGIT[250] / 1000.0
    samples: int = 0

    def rate_rad_s(self, raw: Sequence[int | float]) -> Vector3:
        gain = self.sensitivity_dps_per_digit * math.pi / 180.0
        b = self.bias_digits
        return ((raw[0] - b[0]) * gain, (raw[1] - b[1]) * gain, (raw[2] - b[2]) * gain)

    def to_dict(self) -> dict[str, object]:
        return {
            "bias_digits": list(self.bias_digits),
            "sensitivity_dps_per_digit": self.sensitivity_dps_per_digit,
            "samples": self.samples,
        }


def calibrate_from_samples(
    samples: Iterable[Sequence[int | float]], sensitivity_dps_per_digit: float
) -> GyroCalibration:
    sx = sy = sz = 0.0
    n = 0
    for s in samples:
        sx += s[0]
        sy += s[1]
        sz += s[2]
        n += 1
    if n == 0:
        raise ValueError("gyro calibration needs at least one sample")
    return GyroCalibration((sx / n, sy / n, sz / n), sensitivity_dps_per_digit, n)


def calibrate_gyro(
    read_raw: Callable[[], Sequence[int | float]],
    sensitivity_dps_per_digit: float,
    n: int = GYRO_CALIBRATION_SAMPLES,
    wait: Callable[[], None] | None = None,
) -> GyroCalibration:
    """Take ``n`` samples with ``read_raw``, calling ``wait`` between them (equal spacing)."""
    if n <= 0:
        raise ValueError(f"n must be positive, got {n}")

    def gen() -> Iterable[Sequence[int | float]]:
        for i in range(n):
            if i and wait is not None:
                wait()
            yield read_raw()

    return calibrate_from_samples(gen(), sensitivity_dps_per_digit)
