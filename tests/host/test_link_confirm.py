"""Every 2-bit error CRC-8 cannot see, applied to real answers: the host never returns changed
data (the confirm read or the frame's structure refuses it, and the link reads again)."""

from __future__ import annotations

import pytest

import protocol
from host.errors import RetriesExhausted
from host.link import ProtocolClient
from host.link.crc_blind import CONFIRM, blind_pairs
from tests.host.scripted_bus import FakeClock, ScriptedBus, fields_of, flips

MOTOR, SENSOR = protocol.MOTOR_ADDRESS, protocol.SENSOR_ADDRESS

# realistic answers: a robot 38.7 s after boot driving forward, a proximity sweep near a wall
ANSWERS = {
    "GET_ENCODERS": (MOTOR, {"timestamp_ms": 38710, "counts": [22153, 22148, 34111, 34105]}),
    "GET_IMU": (SENSOR, {"seq": 3871, "accel": [-112, 48, 16480], "gyro": [3, -7, 812]}),
    "GET_PROXIMITY": (SENSOR, {"valid": 0x0FFF,
                               "counts": [2210, 2480, 2630, 2295, 2101, 2099, 2140, 2122, 2100,
                                          2300, 7410, 2101]}),
    "GET_AMBIENT": (SENSOR, {"valid": 0x0FFF, "counts": [41, 40, 44, 39, 12, 13, 15, 14, 13, 40,
                                                         41, 38]}),
}
CASES = [(name, p) for name in ANSWERS for p in blind_pairs(name)]


def _client(name: str) -> tuple[ProtocolClient, ScriptedBus, list[tuple[str, dict]]]:
    address, fields = ANSWERS[name]
    f = protocol.framing(2, address)
    answer = protocol.response(name, check=f.response, **fields)
    bus = ScriptedBus(FakeClock(), lambda frame: answer)
    client = ProtocolClient(bus, address, bus.clock, version=2)
    rejected: list[tuple[str, dict]] = []
    client.on_rejected.append(lambda cmd, got, gave_up: rejected.append((cmd, fields_of(got))))
    return client, bus, rejected


def _call(client: ProtocolClient, name: str) -> dict:
    return fields_of(client.call(name, unit=0) if name == "GET_IMU" else client.call(name))


@pytest.mark.parametrize(("name", "pair"), CASES, ids=[f"{n}-{p.fields[0]}-{p.fields[1]}" for n, p in CASES])
def test_an_undetectable_pair_never_reaches_the_caller(name, pair):
    client, bus, rejected = _client(name)
    bus.corrupt = [flips(pair.bits)]  # the first read of the answer is hit
    assert _call(client, name) == ANSWERS[name][1]
    assert len(bus.writes) == 1  # read again, never sent again
    if pair.caught_by == CONFIRM:
        assert [cmd for cmd, _ in rejected] == [name]  # passed the CRC, refused, reported
        assert rejected[0][1] != ANSWERS[name][1]
        assert client.stats.unconfirmed == 1
    else:
        assert rejected == [] and client.stats.rereads == 1


def test_a_clean_answer_costs_one_prefix_read():
    client, bus, rejected = _client("GET_ENCODERS")
    assert _call(client, "GET_ENCODERS") == ANSWERS["GET_ENCODERS"][1]
    assert bus.reads == [23, 8] and rejected == [] and client.stats.confirm_reads == 1


def test_a_hit_confirm_read_does_not_refuse_a_true_answer():
    client, bus, rejected = _client("GET_ENCODERS")
    bus.corrupt = [None, flips((20, 30))]  # the answer clean, its confirm read hit
    assert _call(client, "GET_ENCODERS") == ANSWERS["GET_ENCODERS"][1]
    assert bus.reads == [23, 8, 23] and rejected == [] and client.stats.unconfirmed == 0


def test_no_agreement_within_the_budget_gives_up_and_uses_nothing():
    client, bus, rejected = _client("GET_ENCODERS")
    pair = blind_pairs("GET_ENCODERS")[40].bits
    other = blind_pairs("GET_ENCODERS")[41].bits
    bus.corrupt = [flips(pair), None] + [flips(other), flips((3, 4)), flips((60, 99))]
    with pytest.raises(RetriesExhausted, match="agreed"):
        client.call("GET_ENCODERS")
    # both corrupted answers that passed the CRC were refused, none was used
    assert len(rejected) == 2


def test_version_1_answers_get_no_confirm_read():
    address, fields = ANSWERS["GET_ENCODERS"]
    answer = protocol.response("GET_ENCODERS", **fields)
    bus = ScriptedBus(FakeClock(), lambda frame: answer)
    client = ProtocolClient(bus, address, bus.clock, version=1)
    client.call("GET_ENCODERS")
    assert bus.reads == [23]
