"""TI TMP421 remote and local temperature sensor: the module's "sensor with an external probe".

Chosen because it is a common I2C part whose remote channel reads a diode
(a transistor in a probe on a cable) and whose local channel gives the board
temperature: exactly the GET_TEMPERATURE board/probe pair. Address 0x2A (its
A1/A0 strap for 0x2A; the other straps, 0x4C-0x4F, collide with the MAX4562s).

Registers (datasheet SBOS398 and the Linux tmp421 driver): temperatures as a
high byte (0x00 local, 0x01 remote; two's complement degC in the standard
range) and a low byte (0x10, 0x11; bits 7:4 = 1/16 degC, remote bit 0 OPEN
when the probe is disconnected, bit 1 PVLD once a conversion has completed).
The pointer does not auto-increment: every byte is addressed on its own.
"""

from __future__ import annotations

import numpy as np

from emulator.chips.regmap import OdrTimer, Reg, RegisterChip, RegMap
from emulator.clock import VirtualClock
from emulator.interfaces import Truth
from emulator.noise import NormalPool
from emulator.sensors.params import TemperatureParams

ADDRESS = 0x2A
MANUFACTURER_ID = 0x55
DEVICE_ID = 0x21

REGMAP = RegMap([
    Reg("LOCAL_TEMP_H", 0x00, 0x00, "ro"),
    Reg("REMOTE_TEMP_H", 0x01, 0x00, "ro"),
    Reg("STATUS", 0x08, 0x00, "ro", "BUSY b7"),
    Reg("CONFIG1", 0x09, 0x00, "rw", "SD b6 shutdown, RANGE b2 extended"),
    Reg("CONFIG2", 0x0A, 0x1C, "rw", "REN b3 remote enable, LEN b2 local enable, RC b4"),
    Reg("CONV_RATE", 0x0B, 0x07, "rw", "0..7: 0.0625 .. 8 conversions/s"),
    Reg("ONE_SHOT", 0x0F, 0x00, "wo", "write to start a conversion in shutdown"),
    Reg("LOCAL_TEMP_L", 0x10, 0x00, "ro", "bits 7:4 fraction"),
    Reg("REMOTE_TEMP_L", 0x11, 0x00, "ro", "bits 7:4 fraction, PVLD b1, OPEN b0"),
    Reg("N_FACTOR", 0x21, 0x00, "rw"),
    Reg("MANUFACTURER_ID", 0xFE, MANUFACTURER_ID, "ro"),
    Reg("DEVICE_ID", 0xFF, DEVICE_ID, "ro"),
])

CONVERSIONS_PER_S = (0.0625, 0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


def encode_temperature(t_c: float, extended: bool) -> tuple[int, int]:
    """(high, low) register bytes of a temperature, 1/16 degC resolution."""
    if extended:
        t_c += 64.0  # extended range: binary offset by 64
    n = int(t_c * 16.0 + (0.5 if t_c >= 0 else -0.5))
    lo_lim, hi_lim = (0, 255 * 16 + 15) if extended else (-128 * 16, 127 * 16 + 15)
    n = lo_lim if n < lo_lim else hi_lim if n > hi_lim else n
    raw = n & 0xFFF
    return raw >> 4, (raw & 0x0F) << 4


def decode_temperature(high: int, low: int, extended: bool = False) -> float:
    n = (high << 4) | (low >> 4)
    if extended:
        return n / 16.0 - 64.0
    if n & 0x800:
        n -= 0x1000
    return n / 16.0


class TMP421(RegisterChip):
    REGMAP = REGMAP

    def __init__(self, clock: VirtualClock, truth: Truth, params: TemperatureParams, rng: np.random.Generator) -> None:
        super().__init__()
        self.clock = clock
        self.truth = truth
        self.params = params
        self._pool = NormalPool(rng)
        self.timer = OdrTimer(clock)
        self._latched = 0
        self.timer.start(CONVERSIONS_PER_S[7])

    def reset(self) -> None:
        super().reset()
        self._latched = 0
        self.timer.start(CONVERSIONS_PER_S[7])

    def decode_pointer(self, byte: int) -> tuple[int, bool]:
        return byte, False

    def on_write(self, addr: int, value: int) -> None:
        if addr in (0x09, 0x0B):
            if self.regs[0x09] & 0x40:
                self.timer.stop()
            else:
                self.timer.start(CONVERSIONS_PER_S[self.regs[0x0B] & 7])
            self._latched = 0
        elif addr == 0x0F:
            self._convert()

    def before_read(self, first: int, count: int) -> None:
        if first in (0x00, 0x01, 0x10, 0x11):
            idx = self.timer.index()
            if idx > self._latched:
                self._latched = idx
                self._convert()

    def _convert(self) -> None:
        p = self.params
        ext = bool(self.regs[0x09] & 0x04)
        cfg2 = self.regs[0x0A]
        regs = self.regs
        if cfg2 & 0x04:
            t = self.truth.temperature_c() + p.local_offset_c + p.noise_c * self._pool.take()
            regs[0x00], regs[0x10] = encode_temperature(t, ext)
        if cfg2 & 0x08:
            if p.probe_connected:
                t = self.truth.probe_temperature_c() + p.remote_offset_c + p.noise_c * self._pool.take()
                hi, lo = encode_temperature(t, ext)
                regs[0x01], regs[0x11] = hi, lo | 0x02
            else:
                # an open diode reads full scale with the OPEN flag (datasheet 7.3.5)
                regs[0x01], regs[0x11] = (0xFF if ext else 0x7F), 0xF3
