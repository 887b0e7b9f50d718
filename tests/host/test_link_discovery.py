"""Discovery's version 1 IDENTIFY answers, guarded only by the popcount: every 2-bit error the
popcount passes, in either of the first two answers, leaves the host's identity unchanged."""

from __future__ import annotations

import itertools

import pytest

import protocol
from host.errors import RetriesExhausted
from host.link import ProtocolClient
from tests.host.scripted_bus import FakeClock, ScriptedBus, fields_of, flips

ADDR = protocol.MOTOR_ADDRESS
TRUE = {"module": 0x4D, "protocol": 2, "fw_major": 1, "fw_minor": 0, "capabilities": 1}


def _module(frame: bytes) -> bytes:
    if frame == protocol.request("IDENTIFY"):  # the discovery: answered in version 1
        return protocol.response("IDENTIFY", **TRUE)
    return protocol.response("GET_STATUS", check=protocol.framing(2, ADDR).response,
                             uptime_ms=5000, reset_cause=1, state=0, faults=0, rx_frames=3,
                             rx_errors=0)


def _undetected_pairs() -> list[tuple[int, int]]:
    frame = protocol.response("IDENTIFY", **TRUE)
    out = []
    for pair in itertools.combinations(range(len(frame) * 8), 2):
        try:
            got = protocol.parse_response("IDENTIFY", flips(pair)(frame))
        except protocol.FrameError:
            continue
        if got != TRUE:
            out.append(pair)
    return out


PAIRS = _undetected_pairs()


def test_the_popcount_passes_many_changed_identify_answers():
    # DATA 4D 02 01 00 00 01 has 7 ones and 41 zeros: 7 x 41 pairs of a 0->1 and a 1->0 flip;
    # CHK 10 (0b1010) becomes 11 with its bit 0, so a 0->1 in DATA with it: 41 more
    assert len(PAIRS) == 7 * 41 + 41


@pytest.mark.parametrize("position", [0, 1])
def test_no_undetected_pair_changes_the_identity(position):
    for pair in PAIRS:
        bus = ScriptedBus(FakeClock(), _module)
        bus.corrupt = [None] * position + [flips(pair)]
        client = ProtocolClient(bus, ADDR, bus.clock)
        rejected: list[dict] = []
        client.on_rejected.append(lambda cmd, got, gave_up, out=rejected: out.append(fields_of(got)))
        assert client.call("IDENTIFY") == TRUE, pair
        assert client.version == 2 and len(rejected) == 1 and rejected[0] != TRUE, pair


def test_a_clean_discovery_is_two_identify_exchanges():
    bus = ScriptedBus(FakeClock(), _module)
    client = ProtocolClient(bus, ADDR, bus.clock)
    client.call("GET_STATUS")
    assert bus.writes[:2] == [protocol.request("IDENTIFY")] * 2 and len(bus.writes) == 3
    assert client.stats.discoveries == 1 and client.stats.unconfirmed == 0


def test_answers_that_never_agree_give_up_without_a_version():
    bus = ScriptedBus(FakeClock(), _module)
    bus.corrupt = [flips(PAIRS[i]) for i in range(0, 60, 10)]
    client = ProtocolClient(bus, ADDR, bus.clock)
    with pytest.raises(RetriesExhausted, match="no two"):
        client.call("IDENTIFY")
    assert client.version is None
