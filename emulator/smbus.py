"""An ``smbus2.SMBus``-compatible facade over a virtual I2C bus.

Method names, arguments and results mirror smbus2 (and so the kernel's
i2c-dev calls), with the message sequences that Linux's SMBus emulation
(i2c_smbus_xfer_emulated) puts on an I2C-only controller such as the Pi's.
Host code written against ``smbus2.SMBus(1)`` runs on this unchanged.

One deliberate difference: a byte or word value out of range raises
ValueError here, where smbus2's ctypes fields would silently truncate it.
"""

from __future__ import annotations

import ctypes
import errno
from collections.abc import Sequence

from smbus2 import i2c_msg
from smbus2.smbus2 import I2C_M_RD, I2C_SMBUS_BLOCK_MAX

from emulator.bus import I2CBus, I2CMessage

I2C_M_TEN = 0x0010
I2C_M_RECV_LEN = 0x0400

# linux/i2c.h functionality bits the BCM2835 driver reports:
# I2C_FUNC_I2C | I2C_FUNC_SMBUS_EMUL (all SMBus transfers but PEC / host notify)
I2C_FUNC_I2C = 0x0000_0001
I2C_FUNC_SMBUS_EMUL = 0x0EFF_0008
BCM2835_FUNCS = I2C_FUNC_I2C | I2C_FUNC_SMBUS_EMUL


def _byte(name: str, value: int) -> int:
    if not 0 <= value <= 0xFF:
        raise ValueError(f"{name} must be 0..255, got {value!r}")
    return value


def _word(name: str, value: int) -> int:
    if not 0 <= value <= 0xFFFF:
        raise ValueError(f"{name} must be 0..65535, got {value!r}")
    return value


class SMBus:
    """Drop-in for ``smbus2.SMBus`` on an emulated bus."""

    def __init__(self, bus: I2CBus, force: bool = False) -> None:
        self._bus: I2CBus | None = bus
        self.force = force
        self.address: int | None = None
        self.fd: int | None = None  # no file descriptor: there is no kernel device
        self.funcs = BCM2835_FUNCS
        self.pec = 0

    # -- lifecycle -------------------------------------------------------------
    def __enter__(self) -> SMBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self, bus: I2CBus) -> None:
        self._bus = bus

    def close(self) -> None:
        self._bus = None
        self.address = None

    def enable_pec(self, enable: bool = True) -> None:
        raise OSError("SMBUS_PEC is not a feature")

    @property
    def i2c_bus(self) -> I2CBus:
        """The virtual bus underneath (taps, devices); host code never needs it."""
        if self._bus is None:
            raise OSError(errno.EBADF, "bus is closed")
        return self._bus

    def _xfer(self, addr: int, msgs: list[I2CMessage]) -> list[bytes]:
        bus = self.i2c_bus
        self.address = addr
        return bus.transfer(msgs)

    # -- SMBus transfers ---------------------------------------------------------
    def write_quick(self, i2c_addr: int, force: bool | None = None) -> None:
        self._xfer(i2c_addr, [I2CMessage(i2c_addr, False, b"", 0)])

    def read_byte(self, i2c_addr: int, force: bool | None = None) -> int:
        return self._xfer(i2c_addr, [I2CMessage(i2c_addr, True, b"", 1)])[0][0]

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None:
        data = bytes((_byte("value", value),))
        self._xfer(i2c_addr, [I2CMessage(i2c_addr, False, data, 1)])

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        return self._write_read(i2c_addr, register, 1)[0]

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None:
        self._write(i2c_addr, bytes((_byte("register", register), _byte("value", value))))

    def read_word_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        lo, hi = self._write_read(i2c_addr, register, 2)
        return lo | (hi << 8)  # SMBus words travel low byte first

    def write_word_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None:
        v = _word("value", value)
        self._write(i2c_addr, bytes((_byte("register", register), v & 0xFF, v >> 8)))

    def process_call(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> int:
        v = _word("value", value)
        out = self._xfer(
            i2c_addr,
            [
                I2CMessage(i2c_addr, False, bytes((_byte("register", register), v & 0xFF, v >> 8)), 3),
                I2CMessage(i2c_addr, True, b"", 2),
            ],
        )[0]
        return out[0] | (out[1] << 8)

    def read_block_data(self, i2c_addr: int, register: int, force: bool | None = None) -> list[int]:
        data = self._recv_len(i2c_addr, bytes((_byte("register", register),)))
        return list(data)

    def write_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        if len(data) > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"Data length cannot exceed {I2C_SMBUS_BLOCK_MAX} bytes")
        payload = bytes((_byte("register", register), len(data))) + bytes(data)
        self._write(i2c_addr, payload)

    def block_process_call(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> list[int]:
        if len(data) > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"Data length cannot exceed {I2C_SMBUS_BLOCK_MAX} bytes")
        payload = bytes((_byte("register", register), len(data))) + bytes(data)
        return list(self._recv_len(i2c_addr, payload))

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        if length > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"Desired block length over {I2C_SMBUS_BLOCK_MAX} bytes")
        if length < 0:
            raise ValueError(f"length must be 0..{I2C_SMBUS_BLOCK_MAX}, got {length!r}")
        return list(self._write_read(i2c_addr, register, length))

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        if len(data) > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"Data length cannot exceed {I2C_SMBUS_BLOCK_MAX} bytes")
        self._write(i2c_addr, bytes((_byte("register", register),)) + bytes(data))

    # -- plain I2C -------------------------------------------------------------
    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None:
        """Combined transaction; read messages' buffers are filled in place, as smbus2 does."""
        # every host request and response passes here: each ctypes field is read once
        msgs: list[I2CMessage] = []
        reads: list[tuple[i2c_msg, int]] = []
        for m in i2c_msgs:
            flags = m.flags
            length = m.len
            if flags & I2C_M_TEN:
                raise OSError(errno.EINVAL, "10-bit addresses are not supported")
            if flags & I2C_M_RD:
                msgs.append(I2CMessage(m.addr, True, b"", length))
                reads.append((m, length))
            else:
                msgs.append(I2CMessage(m.addr, False, ctypes.string_at(m.buf, length), length))
        results = self.i2c_bus.transfer(msgs)
        for (m, length), data in zip(reads, results, strict=True):
            if length:
                ctypes.memmove(m.buf, data, length)

    # -- helpers ---------------------------------------------------------------
    def _write(self, addr: int, data: bytes) -> None:
        self._xfer(addr, [I2CMessage(addr, False, data, len(data))])

    def _write_read(self, addr: int, register: int, length: int) -> bytes:
        reg = bytes((_byte("register", register),))
        return self._xfer(
            addr, [I2CMessage(addr, False, reg, 1), I2CMessage(addr, True, b"", length)]
        )[0]

    def _recv_len(self, addr: int, write: bytes) -> bytes:
        # I2C_M_RECV_LEN: the first byte read is the count of the bytes that follow
        msgs = [
            I2CMessage(addr, False, write, len(write)),
            I2CMessage(addr, True, b"", 1, recv_len=True),
        ]
        data = self._xfer(addr, msgs)[0]
        return data[1:]
