"""The 2-bit errors CRC-8/SMBUS cannot see in a version 2 response, and what the host does.

CHK is the remainder of the codeword (address byte, CODE, LEN, DATA, CRC) by
g = x^8 + x^2 + x + 1 (protocol/crc.py). A 2-bit error is x^i (x^d + 1), d the bits'
distance; it passes iff g divides x^d + 1, i.e. iff d is a multiple of the order of g
(``poly_order``: 127, g = (x + 1) times a primitive degree-7 factor). The address byte is
never on the wire, so a pair is only reachable with both bits in CODE..CRC: a response of
``8 * (LEN + 3)`` wire bits has ``L - 127`` such pairs (and ``L - 254`` more at distance 254,
none in frames of at most 32 bytes). Each pair's first bit lies in the first ``L - 127``
wire bits - the fact the host's confirm read rests on.

What catches a pair (``BlindPair.caught_by``), decided by applying it to a real frame:

- ``STRUCTURE``: a CODE or LEN bit flips, and ``parse_response`` refuses the frame
  (another CODE, a wrong LEN, an error frame of the wrong size), so the host re-reads;
- ``CONFIRM``: both bits in data fields or the CRC; the host reads the response's
  first ``confirm_prefix_len`` bytes again (protocol-v1.md section 3.5: every read
  returns the same response until the next request) and takes the answer only when
  the prefix is the same (``host.link.confirm``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import protocol
from protocol.crc import POLY

STRUCTURE = "structure"  # parse_response refuses the frame (CODE or LEN hit)
CONFIRM = "confirm read"  # the confirm read of the prefix differs


def poly_order(poly: int = POLY, width: int = 8) -> int:
    """The least n > 0 with x^n = 1 modulo x^width + ``poly`` (the CRC's polynomial)."""
    top = 1 << width
    r, n = 1, 0
    while True:
        r <<= 1
        n += 1
        if r & top:
            r ^= top | poly
        if r == 1:
            return n
        if n > top * top:  # no order: g divisible by x (never for a CRC polynomial)
            raise ValueError(f"x has no order modulo 0x{top | poly:X}")


ORDER = poly_order()  # 127 for CRC-8/SMBUS


def bit_field(cmd: protocol.Command, bit: int) -> str:
    """The name of the response field that wire bit ``bit`` (MSB first from CODE) is in."""
    byte = bit // 8
    if byte == 0:
        return "CODE"
    if byte == 1:
        return "LEN"
    offset = 2
    for f in cmd.response:
        size = f.size // f.count
        if byte < offset + f.size:
            k = (byte - offset) // size
            in_field = (size * 8 - 1) - ((byte - offset) % size * 8 + bit % 8)
            name = f"{f.name}[{k}]" if f.is_array else f.name
            return f"{name} bit {in_field}"
        offset += f.size
    return f"CHK bit {7 - bit % 8}"


@dataclass(frozen=True)
class BlindPair:
    """One 2-bit error the CRC passes: wire bit positions (MSB first from CODE) and fields."""

    command: str
    bits: tuple[int, int]
    fields: tuple[str, str]
    caught_by: str


def sample_response(cmd: protocol.Command, address: int) -> bytes:
    """A version 2 response frame of ``cmd`` with every data byte 0x5A (neither all 0 nor 1)."""
    data = bytes([0x5A]) * cmd.response_size
    head = bytes((cmd.code, len(data))) + data
    return head + bytes((protocol.framing(2, address).response(head),))


def flip(frame: bytes, bits: tuple[int, ...]) -> bytes:
    """``frame`` with the wire bits ``bits`` (MSB first) inverted, as the fault injector does."""
    out = bytearray(frame)
    for b in bits:
        out[b // 8] ^= 0x80 >> (b % 8)
    return bytes(out)


@lru_cache(maxsize=64)
def blind_pairs(name: str) -> tuple[BlindPair, ...]:
    """Every CRC-undetectable 2-bit error of ``name``'s v2 response reachable on the wire."""
    cmd = protocol.command(name)
    address = _address_of(cmd)
    frame = sample_response(cmd, address)
    check = protocol.framing(2, address).response
    n_bits = len(frame) * 8
    out = []
    for d in range(ORDER, n_bits, ORDER):
        for i in range(n_bits - d):
            pair = (i, i + d)
            bad = flip(frame, pair)
            assert check(bad[:-1]) == bad[-1], "the CRC should pass this pair"
            try:
                protocol.parse_response(cmd, bad, check)
                caught = CONFIRM
            except protocol.FrameError:
                caught = STRUCTURE
            out.append(BlindPair(name, pair, (bit_field(cmd, i), bit_field(cmd, i + d)), caught))
    return tuple(out)


def confirm_prefix_len(name: str) -> int:
    """Bytes of ``name``'s response a confirm read covers: the first bit of every pair the
    frame's structure does not catch (0: none, no confirm read)."""
    firsts = [p.bits[0] for p in blind_pairs(name) if p.caught_by == CONFIRM]
    return max(firsts) // 8 + 1 if firsts else 0


def _address_of(cmd: protocol.Command) -> int:
    module = min(cmd.modules, key=lambda m: m.value)
    return int(protocol.MODULE_ADDRESS[module])


@lru_cache(maxsize=1)
def confirm_table() -> dict[int, int]:
    """CODE -> confirm prefix length, for every response that needs a confirm read."""
    return {c.code: n for c in protocol.COMMANDS if (n := confirm_prefix_len(c.name))}
