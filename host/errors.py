"""Exception hierarchy of the host software; every failure a user can see is a ``HostError``."""

from __future__ import annotations

from mypy_extensions import mypyc_attr

import protocol


@mypyc_attr(allow_interpreted_subclasses=True)  # the error classes of interpreted modules derive from it
class HostError(Exception):
    """Base of the host's own errors."""


class WrongModule(HostError):
    """The device at a module's address identified itself as another module."""

    def __init__(self, address: int, found: str, expected_id: int) -> None:
        super().__init__(f"device at 0x{address:02X} is a {found}, "
                         f"expected module id 0x{expected_id:02X}")
        self.address = address
        self.found = found
        self.expected_id = expected_id


class LinkError(HostError):
    """A bus transaction with a module failed (see host.link for the kinds)."""


class NoAcknowledge(LinkError):
    def __init__(self, address: int, command: str, during: str) -> None:
        super().__init__(
            f"no device acknowledged address 0x{address:02X} ({command}, {during}): "
            "module absent or unpowered"
        )
        self.address = address
        self.command = command


def error_label(code: int) -> str:
    try:
        return protocol.ErrorCode(code).name
    except ValueError:
        return f"0x{code:02X}"


class ModuleError(LinkError):
    def __init__(self, address: int, command: str, code: int) -> None:
        super().__init__(f"module 0x{address:02X} answered {command} with error {error_label(code)}")
        self.address = address
        self.command = command
        self.code = code


class RetriesExhausted(LinkError):
    def __init__(self, address: int, command: str, reason: str) -> None:
        super().__init__(f"module 0x{address:02X}, {command}: {reason}")
        self.address = address
        self.command = command
        self.reason = reason


class UnsupportedVersion(LinkError):
    def __init__(self, address: int, version: int) -> None:
        super().__init__(f"module 0x{address:02X} speaks protocol version {version}; "
                         f"this host speaks {', '.join(map(str, protocol.PROTOCOL_VERSIONS))}")
        self.address = address
        self.version = version
