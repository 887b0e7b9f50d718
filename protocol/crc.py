"""CRC-8/SMBUS, the version 2 frame check (protocol-v2.md section 1).

Polynomial x^8 + x^2 + x + 1 (0x07), initial value 0x00, no reflection, no final
XOR: the SMBus PEC. Catalogue check value: CRC of ASCII ``123456789`` is 0xF4.
"""

from __future__ import annotations

from typing import Final

POLY: Final = 0x07


def _table() -> tuple[int, ...]:
    out = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ POLY) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        out.append(crc)
    return tuple(out)


_TABLE: Final = _table()


def crc8_smbus(data: bytes, crc: int = 0) -> int:
    """CRC-8/SMBUS of ``data``; pass a previous result as ``crc`` to continue it."""
    for b in data:
        crc = _TABLE[crc ^ b]
    return crc


def address_byte(address: int, read: bool) -> int:
    """The address byte of the message that carries a frame: ``(address << 1) | R/W``."""
    return ((address << 1) | int(read)) & 0xFF
