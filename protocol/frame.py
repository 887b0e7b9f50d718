"""The frame of protocol-v1.md section 2: CODE u8, LEN u8, DATA[LEN], CHK u8.

``FRAME`` is the construct declaration (the normative shape, used by docs and by
anyone who wants construct's parse/build); ``encode_frame``/``decode_frame`` are
the hand-written hot path used by the emulator and the host, and a property
test keeps the two in agreement.

The frame's check (CHK) is computed in one place, ``FrameCheck``: every
function here takes it as ``check`` and defaults to version 1's popcount, so a
version 2 module (CRC-8 over the address byte and the frame) is a different
``check``, not a second copy of the framing rules.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final

from construct import Byte, Bytes, Checksum, RawCopy, Rebuild, Struct, len_, this

from protocol.errors import BadChecksum, LengthMismatch, ShortFrame

MAX_DATA: Final = 29  # 32-byte SMBus block minus CODE, LEN, CHK
HEADER: Final = 2
OVERHEAD: Final = 3
ERROR_FLAG: Final = 0x80
NO_CODE: Final = 0x80  # CODE of an error answer to a request too short to carry one
_BYTE: Final = tuple(bytes((i,)) for i in range(256))  # every one-byte bytes, built once
_POPCOUNT: Final = bytes(i.bit_count() for i in range(256))


FrameCheck = Callable[[bytes], int]
"""The CHK byte of a frame from the bytes before it (CODE, LEN, DATA)."""


def checksum(data: bytes) -> int:
    """Version 1's check: the number of 1 bits in ``data`` (at most 31 x 8 = 248, never wraps)."""
    return popcount_by_table(data)


def popcount_by_table(data: bytes) -> int:
    """``int.from_bytes(data, "big").bit_count()``, counted byte by byte from a table: the same
    number (tested), for a fifth of the instructions in the compiled build, where the big int
    cost 5 % of the default mission (every frame is checked; benchmarks/instructions.py)."""
    n = 0
    for i in range(len(data)):
        n += _POPCOUNT[data[i]]
    return n


def check_matches(raw: bytes, check: FrameCheck = checksum) -> bool:
    """Whether the last byte of ``raw`` is the check of the bytes before it."""
    return check(raw[:-1]) == raw[-1]


_BODY = Struct(
    "code" / Byte,
    "length" / Rebuild(Byte, len_(this.data)),
    "data" / Bytes(this.length),
)

def frame_struct(check: FrameCheck = checksum) -> Struct:
    """The construct declaration of a frame whose CHK is ``check``."""
    return Struct(
        "body" / RawCopy(_BODY),
        "chk" / Checksum(Byte, check, this.body.data),
    )


FRAME = frame_struct()


def encode_frame(code: int, data: bytes = b"", check: FrameCheck = checksum) -> bytes:
    if not 0 <= code <= 0xFF:
        raise ValueError(f"frame CODE must be a byte, got {code!r}")
    n = len(data)
    if n > MAX_DATA:
        raise ValueError(f"frame DATA is {n} bytes; at most {MAX_DATA}")
    if type(data) is not bytes:
        data = bytes(data)
    # every frame of the link is built here: one-byte pieces from a table, not bytes((...))
    head = _BYTE[code] + _BYTE[n] + data
    chk = check(head)
    return head + (_BYTE[chk] if 0 <= chk <= 0xFF else bytes((chk,)))


def decode_frame(raw: bytes, check: FrameCheck = checksum) -> tuple[int, bytes]:
    """Exactly one frame -> (code, data). Raises a FrameError subclass otherwise."""
    n = len(raw)
    if n < OVERHEAD:
        raise ShortFrame(f"frame of {n} bytes; a frame has at least {OVERHEAD}")
    length = raw[1]
    if length > MAX_DATA:
        raise LengthMismatch(f"LEN = {length}; at most {MAX_DATA}")
    if n != length + OVERHEAD:
        raise LengthMismatch(f"LEN = {length} needs {length + OVERHEAD} bytes, got {n}")
    expected = check(raw[:-1])
    if raw[-1] != expected:
        raise BadChecksum(
            f"CHK = {raw[-1]} but the check of the frame is {expected}", expected, raw[-1]
        )
    data = raw[2:-1]
    return raw[0], data if type(data) is bytes else bytes(data)


def split_read(raw: bytes) -> bytes:
    """The frame at the start of a read buffer, without the 0xFF padding after it."""
    if len(raw) < OVERHEAD:
        raise ShortFrame(f"read of {len(raw)} bytes; a frame has at least {OVERHEAD}")
    end = raw[1] + OVERHEAD
    if raw[1] > MAX_DATA or end > len(raw):
        raise LengthMismatch(f"LEN = {raw[1]} does not fit a read of {len(raw)} bytes")
    if end == len(raw) and type(raw) is bytes:  # the usual read: exactly the frame
        return raw
    return bytes(raw[:end])
