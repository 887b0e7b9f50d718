"""Bus capture as pcap, LINKTYPE_I2C_LINUX (209), timestamped in virtual time.

The records are those the bus's wire log builds (``emulator.wire``, where the format
is declared): one record per I2C message, Wireshark and tshark read them natively.
The record content depends only on virtual time and the bytes on the bus, so the same
scenario and seed give the same file, byte for byte.
"""

from __future__ import annotations

from pathlib import Path
from typing import BinaryIO, Final

from emulator.bus import I2CBus
from emulator.clock import NS_PER_S, Event
from emulator.wire import (
    FILE_HEADER,
    FLAG_NACK,
    FLAG_RD,
    FLAG_REPEATED_START,
    LINKTYPE_I2C_LINUX,
    PCAP_MAGIC_NS,
    PSEUDO_HEADER,
    RECORD_HEADER,
    SNAPLEN,
    WireLog,
    encode,
    encode_record,
    file_header,
)

__all__ = ["CHUNK_RECORDS", "DRAIN_EVERY_S", "FLAG_NACK", "FLAG_RD", "FLAG_REPEATED_START",
           "LINKTYPE_I2C_LINUX", "PCAP_MAGIC_NS", "SNAPLEN", "PcapCapture", "PcapWriter",
           "encode_record", "file_header", "read_pcap"]

# bus messages a capture without a clock holds before it writes them
CHUNK_RECORDS: Final = 4096
# how often a capture on a bus with a clock writes what it holds, in virtual time: a
# clock event that only reads (about 500 messages a simulated second for the square)
DRAIN_EVERY_S: Final = 1.0


class PcapWriter:
    """A pcap file being written: its header at once, then ``write(records, count)`` of
    pcap records (``emulator.wire.encode``'s of a wire log) in bus order, in the robot's
    process (``PcapCapture``) or in a recording's writer (``--capture`` beside ``--record``)."""

    def __init__(self, path: str | Path | BinaryIO) -> None:
        if isinstance(path, (str, Path)):  # noqa: UP038 - mypyc compiles this form
            self.path: str = str(path)
            try:
                self._file: BinaryIO = open(path, "wb")  # noqa: SIM115 - lives as long as the writer
            except OSError as e:
                raise OSError(f"cannot write the capture {path}: {e.strerror or e}") from None
            self._owns = True
        else:
            self.path = getattr(path, "name", "<stream>")
            self._file = path
            self._owns = False
        self.records = 0
        self._put(file_header())

    def _put(self, data: bytes | bytearray) -> None:
        try:
            self._file.write(data)
        except OSError as e:
            raise OSError(f"cannot write the capture {self.path}: {e.strerror or e}; "
                          "the file is incomplete") from None

    def write(self, records: bytes | bytearray, count: int) -> None:
        """``count`` messages' pcap records (``emulator.wire.encode``'s)."""
        if records:
            self._put(records)
            self.records += count

    def flush(self) -> None:
        if not self._file.closed:
            self._file.flush()

    def close(self) -> None:
        if self._owns and not self._file.closed:
            self._file.close()
        else:
            self.flush()


class PcapCapture:
    """Every message of a bus to a pcap file, in this process.

    The bus appends each message to the capture's wire log as the message ends
    (``I2CBus.add_wire_log``), as it does for a recording; the capture encodes them
    (``emulator.wire.encode``, compiled) and writes them to the file every
    ``DRAIN_EVERY_S`` of virtual time (a clock event; on a bus without a clock, every
    ``CHUNK_RECORDS`` messages), and at ``flush()`` (which also makes the file readable
    by another process while the robot runs) and ``close()``; ``drain_every_s`` and
    ``chunk_records`` say otherwise. Use as a context manager or call ``close()``.
    """

    def __init__(self, path: str | Path | BinaryIO, bus_number: int = 1, *,
                 drain_every_s: float = DRAIN_EVERY_S, chunk_records: int = CHUNK_RECORDS) -> None:
        self.writer = PcapWriter(path)
        self.bus_number = bus_number
        self.drain_every_s = drain_every_s
        self.chunk_records = chunk_records
        self.log = WireLog()
        self._bus: I2CBus | None = None
        self._event: Event | None = None

    @property
    def records(self) -> int:
        """Messages captured so far."""
        return self.writer.records + len(self.log)

    def attach(self, bus: I2CBus) -> PcapCapture:
        if bus.clock is not None:
            self._event = bus.clock.schedule_every(self.drain_every_s, self._drain)
        else:
            self.log.before = self._before
            self.log.limit = self.chunk_records
        bus.add_wire_log(self.log)
        self._bus = bus
        return self

    def _drain(self) -> None:
        n = len(self.log)
        if n:
            self.writer.write(encode(self.log.take(), self.bus_number), n)

    def _before(self, end_ns: int) -> None:
        if len(self.log) >= self.chunk_records:
            self._drain()

    def flush(self) -> None:
        self._drain()
        self.writer.flush()

    def close(self) -> None:
        if self._event is not None:
            self._event.cancel()
            self._event = None
        if self._bus is not None:
            self._bus.remove_wire_log(self.log)
            self._bus = None
        try:
            self._drain()
        finally:
            self.writer.close()

    def __enter__(self) -> PcapCapture:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_pcap(data: bytes) -> list[tuple[int, int, int, bytes]]:
    """Parse a capture written here: (timestamp ns, bus, flags, message) per record.

    For tests and scripts; raises ValueError for anything else.
    """
    if len(data) < FILE_HEADER.size:
        raise ValueError("not a pcap file: too short")
    magic, _maj, _min, _tz, _sig, _snap, linktype = FILE_HEADER.unpack_from(data)
    if magic != PCAP_MAGIC_NS or linktype != LINKTYPE_I2C_LINUX:
        raise ValueError(f"not a nanosecond LINKTYPE_I2C_LINUX pcap (magic 0x{magic:08X}, link {linktype})")
    out = []
    pos = FILE_HEADER.size
    while pos < len(data):
        sec, nsec, incl, _orig = RECORD_HEADER.unpack_from(data, pos)
        pos += RECORD_HEADER.size
        body = data[pos : pos + incl]
        if len(body) != incl or incl < PSEUDO_HEADER.size + 1:
            raise ValueError("truncated pcap record")
        bus, flags = PSEUDO_HEADER.unpack_from(body)
        out.append((sec * NS_PER_S + nsec, bus & 0x7F, flags, bytes(body[PSEUDO_HEADER.size :])))
        pos += incl
    return out
