"""ams AS1540 12-bit 4-channel I2C ADC, the robot's battery monitor (hardware.md section 2).

Protocol (D): the master writes one command byte ``SD C2 C1 C0 PD1 PD0 x x``; the chip
converts the selected channel; a read returns two bytes ``0000 D11..D8``, ``D7..D0``,
straight binary, LSB = Vref / 4096. Reading on without a new command repeats the
conversion of the same channel (ADS7828 behaviour, A). Address ``1001 0 A1 A0``.

Model choices (A): conversion is instantaneous at the command write and again at each
read's address byte; single-ended only (a differential command, SD = 0, converts as
if single-ended on the channel's pair's positive input); with the internal reference
off (PD1 = 0) and no external reference fitted on this board the result is full
scale; noise is gaussian, NOISE_LSB sigma.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from emulator.bus import I2CDevice
from emulator.params import param

BASE_ADDRESS = 0x48          # (D) 1001 0 A1 A0, A1 = A0 = 0 on this robot (T/A)
VREF_V = 2.5                 # (D) internal reference
BITS = 12                    # (D)
FULL_SCALE = (1 << BITS) - 1
NOISE_LSB = 0.5              # (A)


@dataclass(frozen=True, slots=True)
class Channel:
    index: int
    code: int                # C2 C1 C0 in the command byte
    divider: float           # input / pin voltage on this robot
    doc: str


# Single-ended channel codes follow the ADS7828 scheme (hardware.md section 2).
CHANNELS: tuple[Channel, ...] = (
    Channel(0, 0b000, 2.0, "cell 1 tap / 2"),
    Channel(1, 0b100, 4.0, "cell 2 tap / 4"),
    Channel(2, 0b001, 6.0, "pack / 6"),
    Channel(3, 0b101, 6.0, "switched logic line / 6 (near 0 during a cutoff)"),
)
CHANNEL_BY_CODE = {c.code: c for c in CHANNELS}

# Command byte fields (D).
CMD_SD = 0x80                # single-ended
CMD_CHANNEL_SHIFT = 4        # C2 C1 C0 at bits 6:4
CMD_PD_SHIFT = 2             # PD1 PD0 at bits 3:2
PD_POWER_DOWN = 0b00         # power down between conversions (reference off)
PD_REF_OFF_ADC_ON = 0b01
PD_REF_ON_ADC_OFF = 0b10
PD_REF_ON_ADC_ON = 0b11


def command_byte(channel: int, pd: int = PD_REF_ON_ADC_ON) -> int:
    """The command byte that converts channel ``channel`` single-ended."""
    return CMD_SD | (CHANNELS[channel].code << CMD_CHANNEL_SHIFT) | (pd << CMD_PD_SHIFT)


class AS1540(I2CDevice):
    def __init__(
        self,
        inputs_v: Callable[[], tuple[float, float, float, float]],
        rng: np.random.Generator,
        params: As1540Params | None = None,
        *,
        address: int = BASE_ADDRESS,
    ) -> None:
        p = params if params is not None else As1540Params()
        self._inputs_v = inputs_v
        self._rng = rng
        self.vref_v = p.vref_v
        self.dividers = p.dividers
        self.noise_lsb = p.noise_lsb
        self.address = address
        self._channel = 0
        self._pd = PD_POWER_DOWN
        self._result = 0
        self._out = b"\x00\x00"
        self._pos = 0
        self.conversions = 0

    def _convert(self) -> None:
        self.conversions += 1
        if not self._pd & 0b10:
            self._result = FULL_SCALE
            return
        pin_v = self._inputs_v()[self._channel] / self.dividers[self._channel]
        x = pin_v / self.vref_v * (1 << BITS)
        if self.noise_lsb:
            x += self.noise_lsb * float(self._rng.standard_normal())
        code = int(x)
        self._result = 0 if code < 0 else (FULL_SCALE if code > FULL_SCALE else code)

    def i2c_address(self, read: bool) -> bool:
        if read:
            self._convert()
            self._latch()
            self._pos = 0
        return True

    def _latch(self) -> None:
        self._out = bytes(((self._result >> 8) & 0x0F, self._result & 0xFF))

    def i2c_write(self, data: bytes) -> None:
        if not data:
            return
        cmd = data[-1]
        ch = CHANNEL_BY_CODE.get((cmd >> CMD_CHANNEL_SHIFT) & 0b111)
        # codes 010, 110, 011, 111 select CH4-CH7 on the 8-channel ADS7828; the
        # 4-channel part has no such inputs: read as channel 0 (A)
        self._channel = ch.index if ch is not None else 0
        self._pd = (cmd >> CMD_PD_SHIFT) & 0b11
        self._convert()

    def i2c_read(self, length: int) -> bytes:
        # the two result bytes repeat for longer reads (a new conversion each pair)
        out = bytearray()
        for _ in range(length):
            if self._pos and self._pos % 2 == 0:
                self._convert()
                self._latch()
            out.append(self._out[self._pos % 2])
            self._pos += 1
        return bytes(out)

    @staticmethod
    def code_to_input_v(code: int, channel: int, vref_v: float = VREF_V) -> float:
        """Nominal conversion a host uses: result code -> voltage before the divider."""
        return code * vref_v / (1 << BITS) * CHANNELS[channel].divider


@dataclass
class As1540Params:
    """Battery ADC at 0x48 (hardware.md section 2)."""

    vref_v: float = param(VREF_V, unit="V", gt=0.0, doc="internal reference, actual value")
    noise_lsb: float = param(NOISE_LSB, unit="LSB", min=0.0, doc="conversion noise sigma (A)")
    dividers: tuple[float, float, float, float] = param(
        tuple(c.divider for c in CHANNELS), unit="", min=1.0,
        doc="CH0..CH3 input dividers: cell 1 tap, cell 2 tap, pack, logic line")
