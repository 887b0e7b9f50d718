"""Base of the chips that measure the world: LIS3DH, L3GD20, MAX21000, HMC5883L.

Each samples the Truth through its own error model (emulator/sensors/inertial.py)
on its own output-rate timer; only the register map and the data formats differ.

Demand-driven sampling (docs/sensors.md): a sample latched during
``read_status_deferred`` takes the Truth at its instant but leaves its error-model
value and its data registers to be computed when somebody reads them (any
register read or write of the chip, ``data_bytes``, a fault on its model). What
is computed then is bit for bit what latching it eagerly would have written.
"""

from __future__ import annotations

import math
import struct
from typing import ClassVar, Final

import numpy as np
from mypy_extensions import mypyc_attr

from emulator.chips.regmap import OdrTimer, RegisterChip
from emulator.clock import VirtualClock
from emulator.interfaces import Truth
from emulator.sensors.inertial import InertialModel
from emulator.sensors.params import InertialParams

TRUTH_FORCE: Final = 0  # truth_now's quantities: specific force (m/s^2), the accelerometers'
TRUTH_RATE: Final = 1   # angular rate (rad/s), the gyros'
# three 16-bit data registers in one store: the sample path writes six bytes per sample
_WORDS_LE = struct.Struct("<3H")
_WORDS_BE = struct.Struct(">3H")


def s16_word(value: float, lsb: float) -> int:
    """``value`` rounded to the nearest ``lsb`` and saturated to int16, as a register word
    (two's complement, 0..0xFFFF): ``quantise(value, lsb, -32768, 32767) & 0xFFFF``."""
    n = math.floor(value / lsb + 0.5)
    return (-32768 if n < -32768 else 32767 if n > 32767 else n) & 0xFFFF


def store_word(regs: bytearray, addr: int, big_endian: bool, word: int) -> None:
    """Registers ``addr``, ``addr + 1`` = one word (low byte first unless big-endian)."""
    if big_endian:
        regs[addr] = word >> 8
        regs[addr + 1] = word & 0xFF
    else:
        regs[addr] = word & 0xFF
        regs[addr + 1] = word >> 8


def store_words(regs: bytearray, addr: int, big_endian: bool, x: int, y: int, z: int) -> None:
    """Registers ``addr`` .. ``addr + 5`` = the words x, y, z (low byte first unless big-endian)."""
    (_WORDS_BE if big_endian else _WORDS_LE).pack_into(regs, addr, x, y, z)


@mypyc_attr(allow_interpreted_subclasses=True)  # a user's own sensor chip in Python
class MeasuringChip(RegisterChip):
    # the firmware's status + data burst read, served by ``status_burst``: (sub-address
    # byte, length, register pointer after it); (-1, 0, 0): none, the generic path
    STATUS_BURST: ClassVar[tuple[int, int, int]] = (-1, 0, 0)

    def __init__(self, clock: VirtualClock, truth: Truth, params: InertialParams,
                 rng: np.random.Generator, unit_rng: np.random.Generator | None = None) -> None:
        super().__init__()
        self.clock = clock
        self.truth = truth
        self.model = InertialModel(params, rng, unit_rng)
        self.timer = OdrTimer(clock)
        self._latched = 0
        self.samples = 0
        self._deferring = False   # inside read_status_deferred
        self._out_stale = False   # the latest sample's data registers are not written yet
        self._stale_temp_c = 0.0  # that sample's temperature (some chips report it)
        self._status_burst: tuple[int, int, int] = getattr(type(self), "STATUS_BURST")  # noqa: B009

    def reset(self) -> None:
        super().reset()
        self.timer.stop()
        self._latched = 0
        self._out_stale = False

    # -- the sample path of the chips -----------------------------------------------
    def truth_sample(self) -> tuple[float, float, float, float]:
        """The measured quantity in the model's unit (x, y, z) and the temperature, now."""
        raise NotImplementedError

    def truth_now(self, quantity: int) -> tuple[float, float, float, float]:
        """The Truth's ``quantity`` (TRUTH_FORCE or TRUTH_RATE) on x, y, z and the temperature,
        now."""
        t = self.truth
        x, y, z = t.specific_force_mps2() if quantity == TRUTH_FORCE else t.angular_rate_rad_s()
        return x, y, z, t.temperature_c()

    def write_out(self, m: tuple[float, float, float], temp_c: float) -> None:
        """Data registers from one measured sample (quantised in the current format)."""
        raise NotImplementedError

    def _latch_sample(self) -> None:
        self.samples += 1
        x, y, z, temp_c = self.truth_sample()
        if self._deferring:
            self.model.defer(x, y, z, temp_c, self.clock.now_ns())
            self._stale_temp_c = temp_c
            self._out_stale = True
        else:
            self.write_out(self.model.measure(x, y, z, temp_c, self.clock.now_ns()), temp_c)

    def materialize(self) -> None:
        """Write the data registers of a deferred sample (no-op when they are current)."""
        if self._out_stale:
            self._out_stale = False
            self.write_out(self.model.settle(), self._stale_temp_c)

    # -- demand-driven reads ---------------------------------------------------------
    def read_status_deferred(self, pointer: int, length: int) -> int:
        """A master's burst read of ``length`` bytes from sub-address byte ``pointer`` (pointer
        write, repeated START, read, STOP: every register effect of that transaction on a
        chip with ``RegisterChip``'s address and STOP handling), with the sample it latches
        deferred; returns the first byte read (the status register).

        The caller has made sure the chip acknowledges (attached and powered)."""
        self._deferring = True
        burst_pointer, burst_length, pointer_after = self._status_burst
        if pointer == burst_pointer and length == burst_length:
            status = self.status_burst()  # the firmware's read, without the byte copies
            self._ptr = pointer_after
            self._inc = True
        else:
            self._ptr, self._inc = self.decode_pointer(pointer)
            status = self.i2c_read(length)[0]
        self._writing_first = True
        self._deferring = False
        return status

    def status_burst(self) -> int:
        """The register effects of the ``STATUS_BURST`` read but the pointer's: the status
        byte it returns (data-ready flags consumed as reading every data byte does)."""
        raise NotImplementedError

    def data_bytes(self, first: int, count: int) -> bytes:
        """Registers ``first`` .. ``first + count - 1`` as they are now (deferred data written)."""
        self.materialize()
        return bytes(self.regs[first:first + count])

    def i2c_read(self, length: int) -> bytes:
        if self._out_stale and not self._deferring:
            self.materialize()
        return RegisterChip.i2c_read(self, length)

    def i2c_write(self, data: bytes) -> None:
        # a configuration write changes the format the deferred sample is written in
        if self._out_stale and (len(data) > 1 or not self._writing_first):
            self.materialize()
        RegisterChip.i2c_write(self, data)

    def reg(self, name: str) -> int:
        self.materialize()
        return RegisterChip.reg(self, name)
