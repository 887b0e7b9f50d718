"""Error codes of the wire protocol (protocol-v1.md section 3) and the typed exceptions."""

from __future__ import annotations

from enum import IntEnum


class ErrorCode(IntEnum):
    BAD_CHECKSUM = 0x01
    BAD_LENGTH = 0x02
    UNKNOWN_COMMAND = 0x03
    BAD_VALUE = 0x04
    BUSY = 0x05
    NOT_ALLOWED = 0x06
    NO_REQUEST = 0x07


class FrameError(ValueError):
    """Bytes that are not a well-formed frame."""


class ShortFrame(FrameError):
    """Fewer than the 3 bytes every frame has (CODE, LEN, CHK)."""


class LengthMismatch(FrameError):
    """LEN disagrees with the number of bytes, or with the command's declared size."""


class BadChecksum(FrameError):
    """CHK is not the popcount of the bytes before it."""

    def __init__(self, message: str, expected: int, actual: int) -> None:
        super().__init__(message)
        self.expected = expected
        self.actual = actual


class UnexpectedResponse(FrameError):
    """A well-formed frame that answers some other command."""


class FieldRangeError(ValueError):
    """A field value outside its declared range (the module would answer BAD_VALUE)."""

    def __init__(self, command: str, field: str, value: object, allowed: str) -> None:
        super().__init__(f"{command}.{field} = {value!r} is out of range (allowed: {allowed})")
        self.command = command
        self.field = field
        self.value = value


class ProtocolError(Exception):
    """A module answered with an error response; ``code`` is the ErrorCode it sent."""

    def __init__(self, command: str, code: int) -> None:
        try:
            self.code: ErrorCode | int = ErrorCode(code)
            label = self.code.name
        except ValueError:
            self.code = code
            label = f"unknown error 0x{code:02X}"
        super().__init__(f"{command}: module answered {label}")
        self.command = command
