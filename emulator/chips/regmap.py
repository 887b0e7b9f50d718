"""Register maps declared as data, and the register-file I2C device the chips share.

Each chip declares its registers as a table of ``Reg`` rows (name, address,
reset value, access, doc). ``RegisterChip`` implements the common I2C
register protocol on top of it: the first byte of a write message is the
register pointer, further bytes are written from there on, and a read
message returns bytes from the pointer on. How the pointer moves after each
byte (bit-7 auto-increment of the ST parts, always-burst of MAX21000,
HMC5883L's 0x08 -> 0x03 wrap) is the one thing chips override, together with
hooks that refresh computed registers before a read and react to writes.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from mypy_extensions import mypyc_attr

from emulator.bus import I2CDevice
from emulator.clock import VirtualClock

# access kinds: "rw" read/write, "ro" read-only (writes ignored),
# "wo" write-only (reads return 0), "rc" read-only and cleared by the chip when read
ACCESS_KINDS = frozenset({"rw", "ro", "wo", "rc"})


@dataclass(frozen=True, slots=True)
class Reg:
    """One register of a chip's map."""

    name: str
    addr: int
    reset: int = 0x00
    access: str = "rw"
    doc: str = ""

    def __post_init__(self) -> None:
        if not 0 <= self.addr <= 0xFF:
            raise ValueError(f"{self.name}: address 0x{self.addr:X} outside 0x00-0xFF")
        if not 0 <= self.reset <= 0xFF:
            raise ValueError(f"{self.name}: reset value 0x{self.reset:X} is not a byte")
        if self.access not in ACCESS_KINDS:
            raise ValueError(f"{self.name}: access {self.access!r} not one of {sorted(ACCESS_KINDS)}")


class RegMap:
    """A chip's register table: lookup by name and address, reset image, access masks."""

    def __init__(self, regs: Iterable[Reg]) -> None:
        self.regs: tuple[Reg, ...] = tuple(regs)
        self.by_name: dict[str, Reg] = {}
        self.by_addr: dict[int, Reg] = {}
        for r in self.regs:
            if r.name in self.by_name:
                raise ValueError(f"register name {r.name} declared twice")
            if r.addr in self.by_addr:
                raise ValueError(f"register address 0x{r.addr:02X} declared twice")
            self.by_name[r.name] = r
            self.by_addr[r.addr] = r
        # byte-indexed flags, so the per-byte paths are a list lookup
        self.writable = [False] * 256
        self.readable = [False] * 256
        for r in self.regs:
            self.writable[r.addr] = r.access in ("rw", "wo")
            self.readable[r.addr] = r.access != "wo"
        self.has_write_only = any(r.access == "wo" for r in self.regs)

    def addr(self, name: str) -> int:
        return self.by_name[name].addr

    def reset_image(self) -> bytearray:
        img = bytearray(256)
        for r in self.regs:
            img[r.addr] = r.reset
        return img

    def __iter__(self) -> Iterator[Reg]:
        return iter(self.regs)

    def __len__(self) -> int:
        return len(self.regs)


@mypyc_attr(allow_interpreted_subclasses=True)  # users model their own chips in Python
class RegisterChip(I2CDevice):
    """A register-file slave. Subclasses set ``REGMAP`` and override the hooks.

    Reserved addresses read 0 and ignore writes, which is what the datasheets
    promise at best; a firmware that touches them is wrong anyway.
    """

    REGMAP: ClassVar[RegMap] = RegMap(())
    # addresses [LINEAR_START, LINEAR_END) where an incrementing pointer just adds 1;
    # a chip whose pointer wraps or jumps inside that region must narrow it
    LINEAR_START: ClassVar[int] = 0
    LINEAR_END: ClassVar[int] = 0

    def __init__(self) -> None:
        # the class variables, read dynamically (getattr on the type) so that compiled code
        # sees an interpreted subclass's values, kept as the instance attributes used below
        cls = type(self)
        self.regmap: RegMap = getattr(cls, "REGMAP")  # noqa: B009
        self._linear_start: int = getattr(cls, "LINEAR_START")  # noqa: B009
        self._linear_end: int = getattr(cls, "LINEAR_END")  # noqa: B009
        self.regs = self.regmap.reset_image()
        self._ptr = 0
        self._inc = True
        self._writing_first = True
        self.powered = True

    # -- chip behaviour hooks ----------------------------------------------------
    def decode_pointer(self, byte: int) -> tuple[int, bool]:
        """(register address, auto-increment) from the sub-address byte of a write."""
        return byte, True

    def next_pointer(self, ptr: int, inc: bool) -> int:
        return (ptr + 1) & 0xFF if inc else ptr

    def before_read(self, first: int, count: int) -> None:
        """Refresh computed registers (data, status) before ``count`` bytes from ``first``."""

    def after_read(self, addrs: Sequence[int]) -> None:
        """Clear-on-read effects of the bytes just read."""

    def accept_write(self, addr: int) -> bool:
        """False drops a write to a writable register (a hidden bank, a locked state)."""
        return True

    def on_write(self, addr: int, value: int) -> None:
        """A byte written to a writable register (already stored)."""

    def reset(self) -> None:
        """Power-on reset: registers to their reset values."""
        self.regs = self.regmap.reset_image()
        self._ptr = 0
        self._inc = True
        self._writing_first = True

    # -- I2C slave ----------------------------------------------------------------
    def i2c_address(self, read: bool) -> bool:
        if not read:
            self._writing_first = True
        return self.powered

    def i2c_write(self, data: bytes) -> None:
        if not data:
            return
        i = 0
        if self._writing_first:
            self._ptr, self._inc = self.decode_pointer(data[0])
            self._writing_first = False
            if len(data) == 1:
                return  # a register pointer alone: what every firmware read starts with
            i = 1
        writable = self.regmap.writable
        regs = self.regs
        ptr, inc = self._ptr, self._inc
        for b in data[i:]:
            if writable[ptr] and self.accept_write(ptr):
                regs[ptr] = b
                self.on_write(ptr, b)
            ptr = self.next_pointer(ptr, inc)
        self._ptr = ptr

    def i2c_read(self, length: int) -> bytes:
        ptr, inc = self._ptr, self._inc
        if inc and ptr + length <= self._linear_end and ptr >= self._linear_start:
            # fast path: a burst inside the plain +1 region is a slice of the file
            self.before_read(ptr, length)
            end = ptr + length
            out = bytes(self.regs[ptr:end])
            if self.regmap.has_write_only:
                readable = self.regmap.readable
                out = bytes(b if readable[ptr + i] else 0 for i, b in enumerate(out))
            # inside the region the pointer just moves on (skips a call per read)
            self._ptr = end if end < self._linear_end else self.next_pointer(end - 1, True)
            self.after_read(range(ptr, end))
            return out
        addrs = []
        for _ in range(length):
            addrs.append(ptr)
            ptr = self.next_pointer(ptr, inc)
        self.before_read(self._ptr, length)
        regs = self.regs
        readable = self.regmap.readable
        out = bytes(regs[a] if readable[a] else 0 for a in addrs)
        self._ptr = ptr
        self.after_read(addrs)
        return out

    def i2c_stop(self) -> None:
        self._writing_first = True

    # -- helpers for tests and the firmware's view ---------------------------------
    def reg(self, name: str) -> int:
        return self.regs[self.regmap.addr(name)]


def child_rng(rng: np.random.Generator, name: str) -> np.random.Generator:
    """A generator for one named part, derived from ``rng``'s seed and the name only.

    Deriving by name (not by spawn order) keeps a chip's random stream the same
    when other chips are added or removed from a scenario.
    """
    ss = rng.bit_generator.seed_seq
    if not isinstance(ss, np.random.SeedSequence):
        raise TypeError("child_rng needs a Generator seeded from a SeedSequence")
    key = zlib.crc32(name.encode())
    child = np.random.SeedSequence(entropy=ss.entropy, spawn_key=(*ss.spawn_key, key))
    return np.random.default_rng(child)


class OdrTimer:
    """Output-data-rate ticks of a chip, counted from the moment it was started.

    Chips sample lazily: when the firmware reads, the chip asks how many ODR
    periods have passed and latches one new sample if any did. That keeps the
    work at one sample per firmware read while data-ready still follows the
    clock exactly (first sample one period after the chip was enabled).
    """

    __slots__ = ("clock", "t0_ns", "period_ns")

    def __init__(self, clock: VirtualClock) -> None:
        # typed: every chip read asks the time (an ``Any`` clock is a Python method call)
        self.clock = clock
        self.t0_ns = 0
        self.period_ns = 0

    def start(self, rate_hz: float) -> None:
        self.t0_ns = self.clock.now_ns()
        self.period_ns = round(1e9 / rate_hz) if rate_hz > 0 else 0

    def stop(self) -> None:
        self.period_ns = 0

    @property
    def running(self) -> bool:
        return self.period_ns > 0

    def index(self) -> int:
        """Samples completed since start (0 while stopped or before the first)."""
        if not self.period_ns:
            return 0
        return (self.clock.now_ns() - self.t0_ns) // self.period_ns
