"""A recording's entries as plain data: what its producers hand its writer.

An entry is a tuple ``(kind, topic, t_ns, payload)``; the kinds are this
module's constants. The bus messages, hundreds a simulated second, travel to a
worker packed into one byte string per batch instead (``pack_wire`` /
``unpack_wire``): a tuple per message cost more to pickle than all the other
entries together.
"""

from __future__ import annotations

import struct
from typing import Final

from emulator.bus import MessageRecord

# an I2C message as it was on the wire: emulator.bus.MessageRecord's fields, as a tuple
# (start_ns, end_ns, addr, read, data, acked, repeated_start)
WireRecord = tuple[int, int, int, bool, bytes, bool, bool]
# a packed message: start_ns, end_ns, address, flags, length of the data; then the data
_WIRE_HEAD: Final = struct.Struct("<qqBBH")
_READ: Final = 1
_ACKED: Final = 2
_REPEATED_START: Final = 4
# (parent frame, child frame, x m, y m, yaw rad) of one transform
Transform = tuple[str, str, float, float, float]

JSON_CHANNEL: Final = 0  # payload: the topic's JSON schema (a dict)
FOXGLOVE_CHANNEL: Final = 1  # payload: the name of a foxglove.messages class ("PoseInFrame")
JSON: Final = 2  # payload: a message's JSON (bytes), encoded when it was fed
POSE: Final = 3  # payload: (frame, x m, y m, yaw rad), a foxglove.PoseInFrame
TRANSFORMS: Final = 4  # payload: a list of Transform, a foxglove.FrameTransforms
LOG_LINE: Final = 5  # payload: (name, message, warning), a foxglove.Log
FRAMES_CONFIG: Final = 6  # payload: frames.frames_config()'s, before any transaction
FRAMES: Final = 7  # payload: bus messages packed by pack_wire, in bus order


def pack_wire(out: bytearray, r: MessageRecord) -> None:
    """Appends one bus message to ``out``."""
    data = r.data
    flags = (_READ if r.read else 0) | (_ACKED if r.acked else 0) | (
        _REPEATED_START if r.repeated_start else 0)
    out += _WIRE_HEAD.pack(r.start_ns, r.end_ns, r.addr, flags, len(data))
    out += data


def unpack_wire(packed: bytes) -> list[WireRecord]:
    """The messages ``pack_wire`` packed, in order."""
    out: list[WireRecord] = []
    at, end, head = 0, len(packed), _WIRE_HEAD.size
    while at < end:
        start_ns, end_ns, addr, flags, n = _WIRE_HEAD.unpack_from(packed, at)
        at += head
        out.append((start_ns, end_ns, addr, bool(flags & _READ), packed[at:at + n],
                    bool(flags & _ACKED), bool(flags & _REPEATED_START)))
        at += n
    if at != end:
        raise ValueError(f"bus messages packed wrongly: {at - end} bytes past the end")
    return out
