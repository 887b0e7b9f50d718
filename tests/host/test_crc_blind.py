"""host.link.crc_blind: which 2-bit errors CRC-8/SMBUS passes in each v2 response, checked by brute force."""

from __future__ import annotations

import itertools

import pytest

import protocol
from host.link import crc_blind
from host.link.crc_blind import (
    CONFIRM,
    STRUCTURE,
    blind_pairs,
    confirm_prefix_len,
    flip,
    sample_response,
)


def test_the_order_of_the_smbus_polynomial_is_127():
    assert crc_blind.ORDER == 127
    assert crc_blind.poly_order(0x07) == 127
    # x^4 + x + 1 is primitive: order 2^4 - 1
    assert crc_blind.poly_order(0x3, width=4) == 15


@pytest.mark.parametrize("cmd", [c for c in protocol.COMMANDS if c.response_size], ids=lambda c: c.name)
def test_the_pairs_are_exactly_the_2_bit_errors_the_crc_passes(cmd):
    address = min(protocol.MODULE_ADDRESS[m] for m in cmd.modules)
    frame = sample_response(cmd, address)
    check = protocol.framing(2, address).response
    passing = {
        pair for pair in itertools.combinations(range(len(frame) * 8), 2)
        if (bad := flip(frame, pair))[-1] == check(bad[:-1])
    }
    assert passing == {p.bits for p in blind_pairs(cmd.name)}
    # protocol-v2.md: every 2-bit error in frames of up to 15 bytes with the address byte
    assert bool(passing) == (len(frame) + 1 > 15 + 1)


# (command, pairs, of them caught by the frame's structure, confirm-read prefix in bytes)
EXPECTED = [
    ("GET_ENCODERS", 57, 16, 8),
    ("GET_IMU", 9, 9, 0),
    ("GET_PROXIMITY", 105, 16, 14),
    ("GET_AMBIENT", 105, 16, 14),
    ("GET_STATUS", 0, 0, 0),
    ("GET_DRIVE", 0, 0, 0),
]


@pytest.mark.parametrize(("name", "n", "structural", "prefix"), EXPECTED)
def test_pairs_per_response_and_what_catches_them(name, n, structural, prefix):
    pairs = blind_pairs(name)
    assert len(pairs) == n
    assert sum(p.caught_by == STRUCTURE for p in pairs) == structural
    assert confirm_prefix_len(name) == prefix
    for p in pairs:
        # a CODE or LEN bit is what the structure catches, and only that
        hits_header = p.fields[0] in ("CODE", "LEN")
        assert (p.caught_by == STRUCTURE) == hits_header, p
        if p.caught_by == CONFIRM:
            assert p.bits[0] < 8 * prefix


def test_encoder_pairs_name_their_fields():
    by_bits = {p.bits: p.fields for p in blind_pairs("GET_ENCODERS")}
    assert by_bits[(16, 143)] == ("timestamp_ms bit 31", "counts[2] bit 0")
    assert by_bits[(40, 167)] == ("timestamp_ms bit 7", "counts[3] bit 8")  # +128 ms, +256 counts
    assert by_bits[(48, 175)] == ("counts[0] bit 31", "counts[3] bit 0")
    assert by_bits[(56, 183)] == ("counts[0] bit 23", "CHK bit 0")


def test_the_confirm_table_lists_the_responses_that_need_it():
    assert crc_blind.confirm_table() == {0x20: 8, 0x40: 14, 0x41: 14}
