"""The bus's plain log of its messages, and the pcap records they become.

One log serves every consumer of a bus's messages in this process: the bus appends
each message to it as three plain values (``WireLog``), the least the robot's process
can do that keeps every byte; a pcap capture encodes them (``encode``) and a
recording's writer decodes them into frames (``decode``), in the writer's process when
there is one.

The pcap record is LINKTYPE_I2C_LINUX (209), timestamped in virtual time; Wireshark
and tshark read the format natively:

The record is pcap's, LINKTYPE_I2C_LINUX (209), timestamped in virtual time; Wireshark
and tshark read the format natively:

- the file header has the nanosecond magic (0xA1B23C4D), so virtual-time nanoseconds
  are kept exactly; time zero is the robot's boot;
- each record: the record header (seconds, nanoseconds, length twice), then the 5-byte
  LINKTYPE_I2C_LINUX pseudo-header (wiretap ``i2c_linux_file_hdr``): one byte bus
  number (bit 7 would mark an event record, never set here), then 32-bit big-endian
  flags; then the message: the address byte ``addr << 1 | R/W`` and the data bytes
  written or read (nothing after the address when it was not acknowledged).

Flags: bit 0 is Linux's ``I2C_M_RD``; this project adds two bits Wireshark shows as
part of the flags word: ``FLAG_NACK`` (the address byte was not acknowledged) and
``FLAG_REPEATED_START`` (the message began with a repeated START, not after a STOP).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Final

from emulator.clock import NS_PER_S

LINKTYPE_I2C_LINUX: Final = 209
PCAP_MAGIC_NS: Final = 0xA1B23C4D
SNAPLEN: Final = 65535

FLAG_RD: Final = 0x0000_0001  # I2C_M_RD
FLAG_NACK: Final = 0x0001_0000
FLAG_REPEATED_START: Final = 0x0002_0000

FILE_HEADER: Final = struct.Struct("<IHHiIII")
RECORD_HEADER: Final = struct.Struct("<IIII")
PSEUDO_HEADER: Final = struct.Struct(">BI")
PREFIX_BYTES: Final = PSEUDO_HEADER.size + 1  # the pseudo-header and the address byte
# a message as a tap or an observer sees it (``emulator.bus.MessageRecord``'s fields), as
# plain builtins: start ns, end ns, address, read, data, acknowledged, repeated START
WireRecord = tuple[int, int, int, bool, bytes, bool, bool]


def file_header() -> bytes:
    return FILE_HEADER.pack(PCAP_MAGIC_NS, 2, 4, 0, 0, SNAPLEN, LINKTYPE_I2C_LINUX)


def record_prefix(bus_number: int, addr: int, read: bool, acked: bool,
                  repeated_start: bool) -> bytes:
    """A record's pseudo-header and address byte: all of it but the time and the data."""
    flags = (FLAG_RD if read else 0) | (0 if acked else FLAG_NACK)
    if repeated_start:
        flags |= FLAG_REPEATED_START
    return PSEUDO_HEADER.pack(bus_number & 0x7F, flags) + bytes(((addr << 1) | int(read),))


def encode_record(rec: WireRecord, bus_number: int = 1) -> bytes:
    """One message's pcap record (a ``WireRecord`` or an ``emulator.bus.MessageRecord``),
    as ``WireLog`` writes it."""
    start_ns, _end_ns, addr, read, data, acked, repeated_start = rec
    payload = record_prefix(bus_number, addr, read, acked, repeated_start) + bytes(data)
    sec, nsec = divmod(start_ns, NS_PER_S)
    return RECORD_HEADER.pack(sec, nsec, len(payload), len(payload)) + payload


# what a WireLog holds, as ``take()`` hands it over: starts, marks, data
Logged = tuple[list[int], list[int], list[bytes]]
# a message's kind in a WireLog's marks: address, direction, ACK and repeated START
KIND_BITS: Final = 10
_KIND_MASK: Final = (1 << KIND_BITS) - 1


class WireLog:
    """A bus's messages in bus order, as the bus appends them (``I2CBus.add_wire_log``),
    each as it ends and after every tap: ``starts`` (its start, in ns after the end of the
    message before it in the log, the first one's after 0: a small int, often 0, where a
    time since boot is a long one to make and to marshal), ``marks`` (its wire time in
    ns, shifted left by ``KIND_BITS``, or'ed with its kind: address, direction, ACK,
    repeated START) and ``data`` (the bytes written or read): two ints and a reference,
    no object per message.

    A message is logged as it ends: when a device aborts a transaction with an exception
    (not a NACK), the messages before it are in the log, where a ``BusObserver`` sees
    none of the transaction.

    ``before(t_ns)``, if given, runs when a transaction's first message ended and before
    it is logged, with that end, when ``due`` was set (it is cleared) or the log holds
    ``limit`` messages or more: a consumer logs what happened since (a recording: the
    host's link events) or takes what the log holds."""

    def __init__(self, before: Callable[[int], None] | None = None, *,
                 limit: int = 1 << 62) -> None:
        self.starts: list[int] = []
        self.marks: list[int] = []
        self.data: list[bytes] = []
        self.before = before
        self.due = False
        self.limit = limit
        self._end_ns = 0  # the last message's end (0 after take(): each take stands alone)

    def __len__(self) -> int:
        """Messages held."""
        return len(self.starts)

    def message(self, first: bool, start_ns: int, end_ns: int, addr: int, read: bool,
                data: bytes, acked: bool, repeated_start: bool) -> None:
        """One message, as it ended (``first``: the first of its transaction)."""
        if first and self.before is not None and (self.due or len(self.starts) >= self.limit):
            self.due = False
            self.before(end_ns)
        self.starts.append(start_ns - self._end_ns)
        self._end_ns = end_ns
        self.marks.append(((end_ns - start_ns) << KIND_BITS) | (addr << 3) | (4 if read else 0)
                          | (2 if acked else 0) | (1 if repeated_start else 0))
        self.data.append(data)

    def take(self) -> Logged:
        """The messages so far (``starts``, ``marks``, ``data``); the log starts anew."""
        out = self.starts, self.marks, self.data
        self.starts, self.marks, self.data = [], [], []
        self._end_ns = 0
        return out

    def records(self) -> list[WireRecord]:
        """The messages held, decoded (``decode``), left in the log."""
        return decode((self.starts, self.marks, self.data))


def decode(logged: Logged) -> list[WireRecord]:
    """A ``WireLog``'s messages as plain records; ``ValueError`` for lists of different
    lengths."""
    starts, marks, data = logged
    if not len(starts) == len(marks) == len(data):
        raise ValueError(f"a wire log of {len(starts)} starts, {len(marks)} marks and "
                         f"{len(data)} data")
    out: list[WireRecord] = []
    end = 0
    for i in range(len(starts)):
        start = end + starts[i]
        mark = marks[i]
        end = start + (mark >> KIND_BITS)
        out.append((start, end, (mark & _KIND_MASK) >> 3, bool(mark & 4), data[i],
                    bool(mark & 2), bool(mark & 1)))
    return out


def encode(logged: Logged, bus_number: int = 1) -> bytes:
    """A ``WireLog``'s messages as pcap records (``encode_record``'s, one after the other),
    each message's prefix made once per kind of message."""
    starts, marks, data = logged
    out: list[bytes] = []
    prefixes: dict[int, bytes] = {}
    pack = RECORD_HEADER.pack
    end = 0
    for i in range(len(starts)):
        start = end + starts[i]
        mark = marks[i]
        end = start + (mark >> KIND_BITS)
        key = mark & _KIND_MASK
        prefix = prefixes.get(key)
        if prefix is None:
            prefix = prefixes[key] = record_prefix(bus_number, key >> 3, bool(key & 4),
                                                   bool(key & 2), bool(key & 1))
        payload = data[i]
        n = PREFIX_BYTES + len(payload)
        sec = start // NS_PER_S
        out.append(pack(sec, start - sec * NS_PER_S, n, n))
        out.append(prefix)
        out.append(payload)
    return b"".join(out)
