"""The motor controller MCU's ADC (Kinetis L MKL15Z32VLH4, 16-bit SAR).

Chosen configuration (A): single-ended 12-bit mode, reference VREFH = VDDA = 3.3 V.
The ACS712 output (0..5 V) reaches the 3.3 V ADC through a 10k/20k divider (ratio 2/3)
(A: the thesis does not show the circuit; without one the sensor would exceed the
ADC's input range above +4.3 A). Full scale of the current channel: 4.95 V sensor
output, i.e. about +-13 A; resolution 1.21 mV of sensor output, 6.5 mA.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from emulator.params import param
from emulator.plant.acs712 import SENSITIVITY_V_PER_A, ZERO_CURRENT_V

ADC_BITS = 12                 # (A) of the KL15's 8/10/12/16-bit single-ended modes
ADC_VREF_V = 3.3              # (A) VREFH tied to VDDA
ADC_MAX_CODE = (1 << ADC_BITS) - 1
CURRENT_DIVIDER: Final = 2.0 / 3.0  # (A) 10k over 20k; Final: read per current reading


class KinetisADC:
    __slots__ = ("bits", "vref_v", "max_code", "_scale")

    def __init__(self, params: McuAdcParams | None = None) -> None:
        p = params if params is not None else McuAdcParams()
        self.bits = p.bits
        self.vref_v = p.vref_v
        self.max_code = (1 << p.bits) - 1
        self._scale = (1 << p.bits) / p.vref_v

    def convert(self, input_v: float) -> int:
        code = int(input_v * self._scale)
        if code < 0:
            return 0
        return self.max_code if code > self.max_code else code


def current_from_code(code: int, *, bits: int = ADC_BITS, vref_v: float = ADC_VREF_V) -> float:
    """Nominal conversion the firmware uses: ADC code of the current channel -> amperes."""
    sensor_v = (code + 0.5) * vref_v / (1 << bits) / CURRENT_DIVIDER
    return (sensor_v - ZERO_CURRENT_V) / SENSITIVITY_V_PER_A


@dataclass
class McuAdcParams:
    """Motor controller MCU's ADC (Kinetis L), current channels."""

    bits: int = param(ADC_BITS, unit="bit", choices=(8, 10, 12, 16), doc="single-ended resolution (A)")
    vref_v: float = param(ADC_VREF_V, unit="V", gt=0.0, doc="VREFH (A)")
