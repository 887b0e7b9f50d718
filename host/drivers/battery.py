"""AS1540 battery ADC at 0x48 (hardware.md section 2).

One conversion: write the command byte ``SD C2 C1 C0 PD1 PD0 x x`` and read two
bytes ``0000 D11..D8, D7..D0`` in the same I2C_RDWR (a 1-byte write followed by
a read, which the Pi's controller joins with a repeated START). Channel use
(A): CH0 cell-1 tap / 2, CH1 cell-2 tap / 4, CH2 pack / 6, CH3 logic line / 6.
"""

from __future__ import annotations

import errno
from dataclasses import dataclass

from host.link import Bus, NoAcknowledge
from host.link.messages import MessageCache
from host.robot_constants import (
    AS1540_CHANNEL_CODE,
    AS1540_DIVIDERS,
    AS1540_FULL_SCALE_CODES,
    AS1540_VREF_V,
    BATTERY_ADC_ADDRESS,
    CELL_FLOOR_V,
)

PD_REF_AND_ADC_ON = 0b11


def command_byte(channel: int, power_down: int = PD_REF_AND_ADC_ON) -> int:
    if channel not in AS1540_CHANNEL_CODE:
        raise ValueError(f"AS1540 has channels 0..3, got {channel!r}")
    return 0x80 | (AS1540_CHANNEL_CODE[channel] << 4) | ((power_down & 0b11) << 2)


def code_from_bytes(hi: int, lo: int) -> int:
    return ((hi & 0x0F) << 8) | lo


@dataclass(frozen=True)
class BatteryReading:
    cells_v: tuple[float, float, float]
    pack_v: float
    logic_v: float
    codes: tuple[int, int, int, int]

    @property
    def min_cell_v(self) -> float:
        return min(self.cells_v)

    @property
    def below_floor(self) -> bool:
        return self.min_cell_v < CELL_FLOOR_V

    @property
    def logic_on(self) -> bool:
        return self.logic_v > 1.0

    def to_dict(self) -> dict[str, object]:
        return {
            "cells_v": list(self.cells_v),
            "pack_v": self.pack_v,
            "logic_v": self.logic_v,
            "codes": list(self.codes),
            "below_floor": self.below_floor,
        }


class BatteryMonitor:
    def __init__(self, bus: Bus, address: int = BATTERY_ADC_ADDRESS, vref_v: float = AS1540_VREF_V) -> None:
        self.bus = bus
        self.address = address
        self.vref_v = vref_v
        # reused messages, as the link's: one write per channel's command byte, one read
        self._msgs = MessageCache(address)

    def read_code(self, channel: int) -> int:
        msgs = self._msgs
        w = msgs.write(bytes((command_byte(channel),)))
        r = msgs.read(2)
        try:
            self.bus.i2c_rdwr(w, r)
        except OSError as exc:
            if exc.errno in (errno.EREMOTEIO, errno.ENXIO):
                raise NoAcknowledge(self.address, f"AS1540 CH{channel}", "conversion") from None
            raise
        data = msgs.read_data(2)
        return code_from_bytes(data[0], data[1])

    def channel_v(self, channel: int) -> float:
        """Voltage at the divider's input (the tap), not at the ADC pin."""
        code = self.read_code(channel)
        return code * self.vref_v / AS1540_FULL_SCALE_CODES * AS1540_DIVIDERS[channel]

    def read(self) -> BatteryReading:
        codes = tuple(self.read_code(ch) for ch in range(4))
        lsb = self.vref_v / AS1540_FULL_SCALE_CODES
        tap1, tap2, pack, logic = (codes[ch] * lsb * AS1540_DIVIDERS[ch] for ch in range(4))
        return BatteryReading(
            (tap1, tap2 - tap1, pack - tap2), pack, logic, (codes[0], codes[1], codes[2], codes[3])
        )
