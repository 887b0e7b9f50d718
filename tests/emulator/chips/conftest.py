"""Shared fixtures of the chip tests: a clock, an internal bus that does not move it, a fake Truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from emulator.bus import I2CBus
from emulator.clock import VirtualClock

G = 9.80665


class FakeTruth:
    """Settable ground truth (body frame), the seam the chips read."""

    def __init__(self) -> None:
        self.force = (0.0, 0.0, G)
        self.rate = (0.0, 0.0, 0.0)
        self.field = (0.2, 0.0, -0.4)
        self.temp = 25.0
        self.probe = 30.0
        self.walls = [(math.inf, 0.0)] * 12
        self.sharp = [math.inf, math.inf]

    def specific_force_mps2(self) -> tuple[float, float, float]:
        return self.force

    def angular_rate_rad_s(self) -> tuple[float, float, float]:
        return self.rate

    def magnetic_field_gauss(self) -> tuple[float, float, float]:
        return self.field

    def temperature_c(self) -> float:
        return self.temp

    def probe_temperature_c(self) -> float:
        return self.probe

    def proximity_target(self, sensor_index: int) -> tuple[float, float]:
        return self.walls[sensor_index]

    def digital_proximity(self, index: int) -> float:
        return self.sharp[index]


class Rig:
    def __init__(self) -> None:
        self.clock = VirtualClock()
        self.bus = I2CBus(self.clock, 100_000, advance_clock=False, name="internal")
        self.truth = FakeTruth()
        self.rng = np.random.default_rng(1234)

    def read(self, addr: int, reg: int, n: int) -> bytes:
        return self.bus.write_read(addr, bytes((reg,)), n)

    def write(self, addr: int, reg: int, *data: int) -> None:
        self.bus.write(addr, bytes((reg, *data)))


@pytest.fixture
def rig() -> Rig:
    return Rig()


def s16le(b: bytes, i: int) -> int:
    return int.from_bytes(b[i:i + 2], "little", signed=True)


def s16be(b: bytes, i: int) -> int:
    return int.from_bytes(b[i:i + 2], "big", signed=True)
