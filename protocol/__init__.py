"""The robot's module bus protocol, version 1 (shared by the emulator and the host)."""

from protocol.codec import (
    NO_REQUEST_RESPONSE,
    decode_request,
    error_response,
    parse_response,
    request,
    response,
)
from protocol.commands import (
    BY_CODE,
    BY_NAME,
    COMMANDS,
    DEFAULT_READY_TIME_S,
    MODULE_ADDRESS,
    MODULE_ID,
    PROTOCOL_VERSION,
    RESET_DELAY_S,
    Command,
    Module,
    command,
    commands_of,
)
from protocol.errors import (
    BadChecksum,
    ErrorCode,
    FieldRangeError,
    FrameError,
    LengthMismatch,
    ProtocolError,
    ShortFrame,
    UnexpectedResponse,
)
from protocol.fields import Field
from protocol.frame import FRAME, MAX_DATA, checksum, decode_frame, encode_frame, split_read

__all__ = [
    "BY_CODE", "BY_NAME", "COMMANDS", "DEFAULT_READY_TIME_S", "FRAME", "MAX_DATA",
    "MODULE_ADDRESS", "MODULE_ID", "NO_REQUEST_RESPONSE", "PROTOCOL_VERSION", "RESET_DELAY_S",
    "BadChecksum", "Command", "ErrorCode", "Field", "FieldRangeError", "FrameError",
    "LengthMismatch", "Module", "ProtocolError", "ShortFrame", "UnexpectedResponse",
    "checksum", "command", "commands_of", "decode_frame", "decode_request", "encode_frame",
    "error_response", "parse_response", "request", "response", "split_read",
]
