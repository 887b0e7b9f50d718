"""Frames of either protocol version, built and checked the way the conformance checks need.

Version 1's CHK is the popcount (protocol-v1.md section 2); version 2's is
CRC-8/SMBUS over the message's address byte, CODE, LEN and DATA
(protocol-v2.md section 1). Unlike ``protocol.decode_frame`` these functions
report what is wrong as text, for the "seen" column of a check.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.frame import ERROR_FLAG, MAX_DATA, OVERHEAD
from protocol.framing import framing


def chk(version: int, address: int, read: bool, head: bytes) -> int:
    """The CHK byte of a frame whose CODE, LEN and DATA are ``head``."""
    f = framing(version, address)
    return (f.response if read else f.request)(head)


def encode(version: int, address: int, code: int, data: bytes = b"") -> bytes:
    """A request frame for ``address`` (a write message)."""
    head = bytes((code, len(data))) + bytes(data)
    return head + bytes((chk(version, address, False, head),))


def expected_response(version: int, address: int, code: int, data: bytes = b"") -> bytes:
    """The response frame a module at ``address`` answers (a read message)."""
    head = bytes((code, len(data))) + bytes(data)
    return head + bytes((chk(version, address, True, head),))


def error_frame(version: int, address: int, code: int, error: int) -> bytes:
    return expected_response(version, address, (code | ERROR_FLAG) & 0xFF, bytes((error,)))


@dataclass(frozen=True)
class Read:
    """What one read returned, split into the frame and what came after it."""

    raw: bytes
    code: int | None = None
    data: bytes = b""
    problem: str = ""  # empty when the frame is well formed with a correct CHK

    @property
    def ok(self) -> bool:
        return not self.problem

    @property
    def frame(self) -> bytes:
        return self.raw[: len(self.data) + OVERHEAD] if self.code is not None else b""

    @property
    def tail(self) -> bytes:
        return self.raw[len(self.frame):] if self.code is not None else b""

    @property
    def error(self) -> int | None:
        """The error byte of an error response, else None."""
        if self.ok and self.code is not None and self.code & ERROR_FLAG and len(self.data) == 1:
            return self.data[0]
        return None

    def text(self) -> str:
        return hexs(self.frame or self.raw) + (f" ({self.problem})" if self.problem else "")


def parse(version: int, address: int, raw: bytes) -> Read:
    """Split a read buffer into its frame; CHK checked for ``version``."""
    raw = bytes(raw)
    if len(raw) < OVERHEAD:
        return Read(raw, problem=f"read of {len(raw)} bytes is shorter than a frame")
    length = raw[1]
    if length > MAX_DATA:
        return Read(raw, problem=f"LEN = {length} exceeds {MAX_DATA}")
    end = length + OVERHEAD
    if end > len(raw):
        return Read(raw, problem=f"LEN = {length} does not fit the {len(raw)} bytes read")
    want = chk(version, address, True, raw[: end - 1])
    problem = "" if raw[end - 1] == want else f"CHK 0x{raw[end - 1]:02X}, v{version} gives 0x{want:02X}"
    return Read(raw, raw[0], raw[2 : end - 1], problem)


def hexs(data: bytes) -> str:
    return " ".join(f"{b:02X}" for b in data) if data else "(nothing)"


def a_response(name: str) -> str:
    """"an IDENTIFY response", "a GET_STATUS response": what a check expected to read."""
    return f"{'an' if name[:1] in 'AEIO' else 'a'} {name} response"
