"""Typed helpers to build and parse frames of a named command."""

from __future__ import annotations

from typing import Any

from protocol.commands import Command, command
from protocol.errors import (
    ErrorCode,
    FieldRangeError,
    LengthMismatch,
    ProtocolError,
    UnexpectedResponse,
)
from protocol.frame import ERROR_FLAG, NO_CODE, decode_frame, encode_frame, split_read


def _cmd(key: str | int | Command) -> Command:
    return key if isinstance(key, Command) else command(key)


# (command, which) -> its field names; the link builds a request ~300 times a second
_FIELD_NAMES: dict[tuple[int, str], tuple[Command, frozenset[str]]] = {}


def _values(cmd: Command, fields: dict[str, Any], which: str) -> dict[str, Any]:
    entry = _FIELD_NAMES.get((id(cmd), which))
    if entry is None or entry[0] is not cmd:
        decl = cmd.request if which == "request" else cmd.response
        entry = _FIELD_NAMES[(id(cmd), which)] = (cmd, frozenset(f.name for f in decl))
    names = entry[1]
    if fields.keys() == names:  # the usual case: exactly the declared fields
        return fields
    unknown = set(fields) - names
    missing = names - set(fields)
    if unknown or missing:
        parts = []
        if unknown:
            parts.append(f"unknown field(s) {sorted(unknown)}")
        if missing:
            parts.append(f"missing field(s) {sorted(missing)}")
        raise TypeError(f"{cmd.name} {which}: " + ", ".join(parts))
    return fields


def request(key: str | int | Command, *, validate: bool = True, **fields: Any) -> bytes:
    """The whole request frame of a command, e.g. ``request("SET_SPEED", speeds_mm_s=[...])``.

    ``validate=False`` builds out-of-range values too (for conformance tests of BAD_VALUE).
    """
    cmd = _cmd(key)
    values = _values(cmd, fields, "request")
    if validate:
        bad = cmd.request_layout.first_out_of_range(values)
        if bad is not None:
            f, v = bad
            raise FieldRangeError(cmd.name, f.name, v, f.allowed_text())
    return encode_frame(cmd.code, cmd.request_layout.pack(values))


def decode_request(key: str | int | Command, raw: bytes) -> dict[str, Any]:
    """Fields of a request frame (checksum and sizes checked, ranges not)."""
    cmd = _cmd(key)
    code, data = decode_frame(raw)
    if code != cmd.code:
        raise UnexpectedResponse(f"frame code 0x{code:02X} is not {cmd.name}")
    if len(data) != cmd.request_size:
        raise LengthMismatch(f"{cmd.name} request has {cmd.request_size} data bytes, got {len(data)}")
    return cmd.request_layout.unpack(data)


def response(key: str | int | Command, **fields: Any) -> bytes:
    """The whole success response frame of a command."""
    cmd = _cmd(key)
    return encode_frame(cmd.code, cmd.response_layout.pack(_values(cmd, fields, "response")))


def error_response(code: int, error: ErrorCode) -> bytes:
    """Error answer: CODE | 0x80, LEN 1, the error byte."""
    return encode_frame((code | ERROR_FLAG) & 0xFF, bytes((int(error),)))


NO_REQUEST_RESPONSE = error_response(NO_CODE, ErrorCode.NO_REQUEST)


def parse_response(key: str | int | Command, raw: bytes) -> dict[str, Any]:
    """Decode what a read of the response returned (trailing 0xFF padding allowed).

    Raises ``ProtocolError`` for an error response of this command, a
    ``FrameError`` subclass for anything malformed or for another command's answer.
    """
    cmd = _cmd(key)
    code, data = decode_frame(split_read(raw))
    if code == (cmd.code | ERROR_FLAG) or (code == NO_CODE and len(data) == 1):
        if len(data) != 1:
            raise LengthMismatch(f"{cmd.name}: error response with {len(data)} data bytes")
        raise ProtocolError(cmd.name, data[0])
    if code != cmd.code:
        raise UnexpectedResponse(f"expected a {cmd.name} response, got CODE 0x{code:02X}")
    if len(data) != cmd.response_size:
        raise LengthMismatch(
            f"{cmd.name} response has {cmd.response_size} data bytes, got {len(data)}"
        )
    return cmd.response_layout.unpack(data)
