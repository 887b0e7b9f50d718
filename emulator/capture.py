"""Bus capture as pcap, LINKTYPE_I2C_LINUX (209), timestamped in virtual time.

Wireshark and tshark read the format natively. Each I2C message is one
record:

- pcap file header with the nanosecond magic (0xA1B23C4D), so virtual-time
  nanoseconds are kept exactly; time zero is the robot's boot;
- the 5-byte LINKTYPE_I2C_LINUX pseudo-header (wiretap ``i2c_linux_file_hdr``):
  one byte bus number (bit 7 would mark an event record, never set here),
  then 32-bit big-endian flags;
- the message: the address byte ``addr << 1 | R/W`` then the data bytes
  written or read (nothing after the address when it was not acknowledged).

Flags: bit 0 is Linux's ``I2C_M_RD``; this project adds two bits Wireshark
shows as part of the flags word: ``FLAG_NACK`` (the address byte was not
acknowledged) and ``FLAG_REPEATED_START`` (the message began with a repeated
START, not after a STOP).

The record content depends only on virtual time and the bytes on the bus, so
the same scenario and seed give the same file, byte for byte.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO

from emulator.bus import BusTap, I2CBus, MessageRecord
from emulator.clock import NS_PER_S

LINKTYPE_I2C_LINUX = 209
PCAP_MAGIC_NS = 0xA1B23C4D
SNAPLEN = 65535

FLAG_RD = 0x0000_0001  # I2C_M_RD
FLAG_NACK = 0x0001_0000
FLAG_REPEATED_START = 0x0002_0000

_FILE_HEADER = struct.Struct("<IHHiIII")
_RECORD_HEADER = struct.Struct("<IIII")
_PSEUDO_HEADER = struct.Struct(">BI")


def file_header() -> bytes:
    return _FILE_HEADER.pack(PCAP_MAGIC_NS, 2, 4, 0, 0, SNAPLEN, LINKTYPE_I2C_LINUX)


def encode_record(rec: MessageRecord, bus_number: int = 1) -> bytes:
    """One pcap record (record header + pseudo-header + message) for a bus message."""
    flags = (FLAG_RD if rec.read else 0) | (0 if rec.acked else FLAG_NACK)
    if rec.repeated_start:
        flags |= FLAG_REPEATED_START
    payload = (
        _PSEUDO_HEADER.pack(bus_number & 0x7F, flags)
        + bytes(((rec.addr << 1) | int(rec.read),))
        + bytes(rec.data)
    )
    sec, nsec = divmod(rec.start_ns, NS_PER_S)
    return _RECORD_HEADER.pack(sec, nsec, len(payload), len(payload)) + payload


class PcapCapture(BusTap):
    """A bus tap that appends every message to a pcap file.

    Use as a context manager or call ``close()``; ``flush()`` makes the file
    readable by another process while the robot runs.
    """

    def __init__(self, path: str | Path | BinaryIO, bus_number: int = 1) -> None:
        if isinstance(path, str | Path):
            self._file: BinaryIO = open(path, "wb")  # noqa: SIM115 - lives as long as the tap
            self._owns = True
        else:
            self._file = path
            self._owns = False
        self.bus_number = bus_number
        self.records = 0
        self._bus: I2CBus | None = None
        self._file.write(file_header())

    def attach(self, bus: I2CBus) -> PcapCapture:
        bus.add_tap(self)
        self._bus = bus
        return self

    def on_message(self, bus: I2CBus, record: MessageRecord) -> None:
        self._file.write(encode_record(record, self.bus_number))
        self.records += 1

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        if self._bus is not None:
            self._bus.remove_tap(self)
            self._bus = None
        if self._owns and not self._file.closed:
            self._file.close()
        elif not self._file.closed:
            self._file.flush()

    def __enter__(self) -> PcapCapture:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_pcap(data: bytes) -> list[tuple[int, int, int, bytes]]:
    """Parse a capture written here: (timestamp ns, bus, flags, message) per record.

    For tests and scripts; raises ValueError for anything else.
    """
    if len(data) < _FILE_HEADER.size:
        raise ValueError("not a pcap file: too short")
    magic, _maj, _min, _tz, _sig, _snap, linktype = _FILE_HEADER.unpack_from(data)
    if magic != PCAP_MAGIC_NS or linktype != LINKTYPE_I2C_LINUX:
        raise ValueError(f"not a nanosecond LINKTYPE_I2C_LINUX pcap (magic 0x{magic:08X}, link {linktype})")
    out = []
    pos = _FILE_HEADER.size
    while pos < len(data):
        sec, nsec, incl, _orig = _RECORD_HEADER.unpack_from(data, pos)
        pos += _RECORD_HEADER.size
        body = data[pos : pos + incl]
        if len(body) != incl or incl < _PSEUDO_HEADER.size + 1:
            raise ValueError("truncated pcap record")
        bus, flags = _PSEUDO_HEADER.unpack_from(body)
        out.append((sec * NS_PER_S + nsec, bus & 0x7F, flags, bytes(body[_PSEUDO_HEADER.size :])))
        pos += incl
    return out
