"""Version discovery (protocol-v2.md section 2), a part of the link's rules (``host.link.rules``).

A host that does not know a module's version sends it a version 1 IDENTIFY; the answer
comes in version 1 even from a version 2 module, so only the popcount guards it, and the
popcount misses every 0->1 plus 1->0 pair of bits (328 of the 2556 2-bit errors of the motor
controller's answer change a field and pass). Hence two agreeing answers (docs/protocol.md,
"Defence in depth").
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import protocol
from host.errors import RetriesExhausted
from host.link.actions import Exchange

if TYPE_CHECKING:
    from host.link.rules import LinkRules

_IDENTIFY = protocol.command("IDENTIFY")


class WrongVersion(RetriesExhausted):
    """Every try of a request was answered BAD_CHECKSUM, or every answer failed the check:
    perhaps the frames are in the wrong version (the rules discover again before giving up)."""


def discover(rules: LinkRules, name: str, why: str) -> Exchange:
    """Version 1 IDENTIFYs (every module answers one in version 1); their ``protocol`` is kept.

    The answer is version 1 framed even from a version 2 module, so only the popcount
    guards it, and it misses every 0->1 plus 1->0 pair. The rules therefore take an
    answer only when a second exchange returns the same one (a rare exchange: at start
    and after every-request-BAD_CHECKSUM), and never one whose ``protocol`` and CRC8
    capability contradict each other. Ahead of command ``name``: its failure is
    ``name``'s, ``why`` says what came before."""
    frame = protocol.request(_IDENTIFY)
    read_len = _IDENTIFY.response_frame_size
    answers: list[dict[str, Any]] = []
    unreadable = 0
    for _ in range(rules.limits.max_rereads + 2):
        try:
            ident = yield from rules.transact(_IDENTIFY, frame, read_len, protocol.checksum)
        except WrongVersion as exc:
            # every module accepts a v1 IDENTIFY, but a v2 module answers a corrupted one
            # BAD_CHECKSUM in a CRC frame, which fails the popcount: ask once more
            # (IDENTIFY changes nothing); twice is a bad line
            unreadable += 1
            if unreadable >= 2:
                _unconfirmed(rules, answers)
                rules.stats.count("exhausted")
                raise RetriesExhausted(rules.address, name, f"{why}version discovery (v1 "
                                       f"IDENTIFY): {exc.reason}") from None
            continue
        except BaseException:
            _unconfirmed(rules, answers)
            raise
        version = ident["protocol"]
        crc8 = bool(ident["capabilities"] & protocol.Capability.CRC8)
        if version in protocol.PROTOCOL_VERSIONS and crc8 != (version >= 2):
            # an answer that contradicts itself got past the popcount: ask again
            rules.stats.unconfirmed += 1
            rules.note_rejected(_IDENTIFY.name, ident)
            continue
        if ident in answers:
            for other in answers:
                if other != ident:
                    rules.stats.unconfirmed += 1
                    rules.note_rejected(_IDENTIFY.name, other)
            rules.set_version(version)  # an unknown version, stated twice, raises here
            rules.stats.discoveries += 1
            return ident
        answers.append(ident)
    _unconfirmed(rules, answers)
    rules.stats.count("exhausted")
    raise RetriesExhausted(rules.address, name, f"{why}version discovery (v1 IDENTIFY): "
                           f"no two of {rules.limits.max_rereads + 2} answers agreed")


def _unconfirmed(rules: LinkRules, answers: list[dict[str, Any]]) -> None:
    for other in answers:  # a discovery that failed uses none of its answers
        rules.note_rejected(_IDENTIFY.name, other, gave_up=True)
