"""Which check a frame carries: protocol version 1 (popcount) or 2 (CRC-8), per module.

A module speaks one version, fixed by its build (protocol-v2.md section 2). Version
2's CHK is CRC-8/SMBUS over the address byte of the message that carries the frame,
then CODE, LEN and DATA, so a request (write) and a response (read) of the same
module have different checks. ``Framing`` holds both for one module address and
version; every encoder and decoder in ``protocol`` takes one of them as ``check``.

Discovery (section 2): a version 2 module also accepts an IDENTIFY whose CHK is
the version 1 popcount, and only IDENTIFY, and answers that one request in version
1. ``Framing.validate`` applies that rule, so the firmware and the fault oracle
decide it in one place.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Final

from protocol.codec import Request, check_request, error_response
from protocol.commands import Command
from protocol.crc import address_byte, crc8_smbus
from protocol.errors import ErrorCode, FrameError
from protocol.frame import NO_CODE, FrameCheck, check_matches, checksum, decode_frame, split_read
from protocol.values import PROTOCOL_VERSIONS, Capability

IDENTIFY_CODE: Final = 0x01  # the one command a version 2 module accepts in version 1 (discovery)


def crc_check(address: int, read: bool) -> FrameCheck:
    """Version 2's check of frames carried by a message to (write) or from (read) ``address``."""
    seed = crc8_smbus(bytes((address_byte(address, read),)))

    def check(head: bytes) -> int:
        return crc8_smbus(head, seed)

    return check


@dataclass(frozen=True)
class Framing:
    """The checks of one module's frames: ``request`` (written to it), ``response`` (read from it)."""

    version: int
    address: int
    request: FrameCheck = field(repr=False, compare=False)
    response: FrameCheck = field(repr=False, compare=False)

    @property
    def capabilities(self) -> int:
        """IDENTIFY ``capabilities`` of a module speaking this version."""
        return int(Capability.CRC8) if self.version >= 2 else 0

    @property
    def no_request(self) -> bytes:
        """The NO_REQUEST answer (CODE 0x80), framed in this version."""
        return _no_request(self)

    def validate(
        self, raw: bytes, commands: Mapping[int, Command]
    ) -> tuple[int, Request | ErrorCode, FrameCheck]:
        """``validate_request`` with this module's check and the discovery rule.

        Returns the CODE of the answer, the request or the error, and the check the
        answer is framed with: the module's own, but version 1's popcount for a
        version 2 module's popcount IDENTIFY (the frame whose CRC also matches is v2).
        """
        code, cmd, fields, answer_check = self.check_request(raw, commands)
        return code, cmd if isinstance(cmd, ErrorCode) else Request(cmd, fields), answer_check

    def check_request(
        self, raw: bytes, commands: Mapping[int, Command]
    ) -> tuple[int, Command | ErrorCode, dict[str, Any], FrameCheck]:
        """``validate`` as ``check_request`` gives it: the command or the error, and the
        fields apart (the slave engine's form: no ``Request`` built per request)."""
        if (
            self.version >= 2
            and len(raw) >= 3
            and raw[0] == IDENTIFY_CODE
            and len(raw) == raw[1] + 3
            and not check_matches(raw, self.request)
            and check_matches(raw, checksum)
        ):
            code, cmd, fields = check_request(raw, commands, checksum)
            return code, cmd, fields, checksum
        code, cmd, fields = check_request(raw, commands, self.request)
        return code, cmd, fields, self.response

    def request_check_passes(self, raw: bytes) -> bool:
        """Whether a module of this framing gets past rules 1-2 (length, CHK) with ``raw``."""
        _, result, _, _ = self.check_request(raw, _NO_COMMANDS)
        return result is ErrorCode.UNKNOWN_COMMAND  # every CODE is unknown to no commands

    def response_check_passes(self, buf: bytes) -> bool:
        """Whether the frame at the start of a read buffer is well formed with a correct CHK.

        The host's first test of what it read; what the frame then says (CODE, size) is
        the command's business (``parse_response``).
        """
        try:
            decode_frame(split_read(buf), self.response)
        except FrameError:
            return False
        return True


_NO_COMMANDS: dict[int, Command] = {}


@lru_cache(maxsize=64)
def _no_request(f: Framing) -> bytes:
    return error_response(NO_CODE, ErrorCode.NO_REQUEST, f.response)


@lru_cache(maxsize=64)
def framing(version: int, address: int) -> Framing:
    """The ``Framing`` of a module at ``address`` speaking ``version`` (1 or 2)."""
    if version == 1:
        return Framing(1, address, checksum, checksum)
    if version == 2:
        return Framing(2, address, crc_check(address, False), crc_check(address, True))
    raise ValueError(f"protocol version must be one of {PROTOCOL_VERSIONS}, got {version!r}")
