"""The confirm read: the link's guard against the 2-bit errors CRC-8 cannot see.

``host.link.crc_blind`` finds them: in a version 2 response of more than 15 bytes with the
address byte, two bits exactly 127 apart pass the CRC, and the first bit of every such
pair that the frame's structure does not catch lies in the response's first
``confirm_prefix_len`` bytes (8 of GET_ENCODERS' 23, 14 of GET_PROXIMITY's 29). A read
returns the same response from its first byte until the next request
(protocol-v1.md section 3.5), so the host reads that prefix once more: the same bytes,
and the answer is taken; other bytes, and the first answer or this read was hit. Then
whole responses are read (each one checked) until two reads agree on the prefix; the
answer they agree on is taken, any other answer that passed the check is reported
rejected (``LinkRules.note_rejected``). A true answer is never refused: every read of it
is the same.

Cost on the robot's 100 kHz bus: one 8-byte read per GET_ENCODERS, 83 bit times
(0.83 ms), against the 2.2 ms a second full read would cost.
"""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING, Any

import protocol
from host.errors import RetriesExhausted
from host.link.actions import READ, Exchange

if TYPE_CHECKING:
    from host.link.rules import LinkRules


def confirmed(
    rules: LinkRules, cmd: protocol.Command, result: dict[str, Any], read_len: int,
    prefix_len: int, check: protocol.FrameCheck,
) -> Exchange:
    """``result``, once a second read agrees with it on the first ``prefix_len`` bytes."""
    stats = rules.stats
    first = protocol.encode_response(cmd, result, check)[:prefix_len]
    stats.confirm_reads += 1
    raw = yield READ, prefix_len
    if raw[:prefix_len] == first:
        return result
    answers = {first: result}  # prefix -> an answer with it that passed the check
    seen = Counter((first, bytes(raw[:prefix_len])))
    for _ in range(rules.limits.max_rereads):
        stats.count("rereads")
        raw = yield READ, read_len
        try:
            answer = protocol.parse_response(cmd, raw, check)
        except (protocol.FrameError, protocol.ProtocolError):
            continue  # hit on the way back (a held answer is no error frame)
        prefix = bytes(raw[:prefix_len])
        answers.setdefault(prefix, answer)
        seen[prefix] += 1
        if seen[prefix] >= 2:
            for other, rejected in answers.items():
                if other != prefix:
                    stats.unconfirmed += 1
                    rules.note_rejected(cmd.name, rejected)
            return answers[prefix]
    for rejected in answers.values():  # none confirmed: none is used
        rules.note_rejected(cmd.name, rejected, gave_up=True)
    stats.count("exhausted")
    raise RetriesExhausted(rules.address, cmd.name,
                           f"no two reads of the answer agreed on its first {prefix_len} bytes")
