"""Sharp GP2Y0D340K digital distance sensor: an MCU input, not an I2C chip.

The output goes low while an object is within the detection distance (40 cm,
hardware.md section 4); the firmware reads the pin. A little hysteresis (A)
keeps a target right at the threshold from chattering.
"""

from __future__ import annotations

from emulator.interfaces import Truth
from emulator.sensors.params import DigitalProximityParams


class GP2Y0D340K:
    def __init__(self, truth: Truth, index: int, params: DigitalProximityParams) -> None:
        self.truth = truth
        self.index = index
        self.params = params
        self._detected = False

    def reset(self) -> None:
        self._detected = False

    def detected(self) -> bool:
        """True while an object is within range (the output pin is low)."""
        d = self.truth.digital_proximity(self.index)
        limit = self.params.detect_m + (self.params.hysteresis_m if self._detected else 0.0)
        self._detected = d <= limit
        return self._detected

    def output_level(self) -> bool:
        """The pin level: high (True) when nothing is detected."""
        return not self.detected()
