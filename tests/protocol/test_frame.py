import pytest
from hypothesis import given
from hypothesis import strategies as st

import protocol
from protocol import BadChecksum, FrameError, LengthMismatch, ShortFrame


def test_checksum_example_of_the_spec():
    # protocol-v1.md section 2: frame 01 00 has CHK 1, request 01 00 01
    assert protocol.checksum(bytes([0x01, 0x00])) == 1
    assert protocol.encode_frame(0x01, b"") == bytes([0x01, 0x00, 0x01])


@pytest.mark.parametrize(
    "data, expected",
    [(b"", 0), (b"\xff", 8), (b"\x80\x01", 2), (b"\xff" * 31, 248)],
)
def test_checksum_is_popcount(data, expected):
    assert protocol.checksum(data) == expected


@given(data=st.binary(max_size=64))
def test_the_table_popcount_equals_the_big_int_one(data):
    from protocol.frame import popcount_by_table

    assert popcount_by_table(data) == int.from_bytes(data, "big").bit_count()


@given(code=st.integers(0, 255), data=st.binary(max_size=29))
def test_frame_round_trip_and_construct_agreement(code, data):
    raw = protocol.encode_frame(code, data)
    assert protocol.decode_frame(raw) == (code, data)
    parsed = protocol.FRAME.parse(raw)
    assert (parsed.body.value.code, parsed.body.value.data) == (code, data)
    assert protocol.FRAME.build({"body": {"value": {"code": code, "data": data}}}) == raw


@pytest.mark.parametrize(
    "raw, error",
    [
        (b"", ShortFrame),
        (b"\x01", ShortFrame),
        (b"\x01\x00", ShortFrame),
        (b"\x01\x01\x01", LengthMismatch),  # LEN 1 but no data byte
        (b"\x01\x00\x01\x00", LengthMismatch),  # one byte too many
        (b"\x01\x1e" + b"\x00" * 30 + b"\x05", LengthMismatch),  # LEN 30 > 29
        (b"\x01\x00\x02", BadChecksum),
        (b"\x10\x01\x00\x00", BadChecksum),
    ],
)
def test_decode_frame_rejects_malformed(raw, error):
    with pytest.raises(error):
        protocol.decode_frame(raw)
    assert issubclass(error, FrameError)


def test_bad_checksum_carries_both_values():
    with pytest.raises(BadChecksum) as info:
        protocol.decode_frame(b"\x01\x00\x07")
    assert (info.value.expected, info.value.actual) == (1, 7)


@pytest.mark.parametrize("code, data", [(256, b""), (-1, b""), (1, b"\x00" * 30)])
def test_encode_frame_rejects_what_no_frame_can_carry(code, data):
    with pytest.raises(ValueError):
        protocol.encode_frame(code, data)


def test_split_read_drops_padding():
    assert protocol.split_read(b"\x81\x01\x05\x03\xff\xff") == b"\x81\x01\x05\x03"
    with pytest.raises(LengthMismatch):
        protocol.split_read(b"\x20\x14\x00")
