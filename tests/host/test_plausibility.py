"""host.plausibility: encoder readings no robot can produce are refused, true ones never;
the sync and async motor drivers apply the one rule set."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

import pytest

import protocol
from emulator.aio import run
from host.aio.drivers import AsyncMotorController
from host.drivers.motor import MotorController
from host.errors import RetriesExhausted
from host.link import ProtocolClient
from host.link.aio import AsyncProtocolClient
from host.link.crc_blind import CONFIRM, blind_pairs, flip
from host.plausibility import IMPLAUSIBLE, PLAUSIBLE, WENT_BACK, EncoderCheck, EncoderSample
from host.robot_constants import MM_PER_COUNT
from tests.host.scripted_bus import FakeClock, ScriptedBus, flips

MOTOR = protocol.MOTOR_ADDRESS


def _sample(ts_ms: int, counts: list[int], t_s: float, epoch: int = 0) -> EncoderSample:
    return EncoderSample(epoch, ts_ms, tuple(counts), t_s - 0.001, t_s)


def _answer_bits(ts_ms: int, counts: list[int]) -> bytes:
    return protocol.response("GET_ENCODERS", check=protocol.framing(2, MOTOR).response,
                             timestamp_ms=ts_ms, counts=counts)


def _judge_pair(bits: tuple[int, int], ts_ms: int) -> int:
    """Plausibility alone on one CRC-blind pair: a robot at 500 mm/s read every 10 ms."""
    check = EncoderCheck()
    check.accept(_sample(ts_ms - 10, [22000, 22000, 34000, 34000], ts_ms / 1000.0 - 0.0005))
    frame = flip(_answer_bits(ts_ms, [22080, 22080, 34080, 34080]), bits)
    got = protocol.parse_response("GET_ENCODERS", frame, protocol.framing(2, MOTOR).response)
    return check.judge(_sample(got["timestamp_ms"], got["counts"], ts_ms / 1000.0 + 0.0095))


@pytest.mark.parametrize("ts_ms", [38710, 1_000_000, 2_147_483_520, 127 * 1000])
def test_which_crc_blind_encoder_pairs_plausibility_alone_catches(ts_ms):
    missed = [p.fields for p in blind_pairs("GET_ENCODERS")
              if p.caught_by == CONFIRM and _judge_pair(p.bits, ts_ms) == PLAUSIBLE]
    # only timestamp bits 0-6 (up to 64 ms) with counts[3] bits 1-7 (up to 128 counts, 8 mm)
    # can look like a true reading: that is what the confirm read is for
    small = [(f"timestamp_ms bit {b}", f"counts[3] bit {b + 1}") for b in range(7)]
    assert missed and set(missed) <= set(small)


SPEEDS_MM_S = [0.0, 1000.0, -1000.0, 2900.0, 333.3]


@pytest.mark.parametrize("speed_mm_s", SPEEDS_MM_S)
@pytest.mark.parametrize("rate", [0.98, 1.0, 1.02])  # the module's clock against the host's
@pytest.mark.parametrize("start_ms", [1000, (1 << 32) - 3000])  # the u32 uptime wrap
def test_true_readings_are_never_refused(speed_mm_s, rate, start_ms):
    check = EncoderCheck()
    t = 100.0
    pos_counts = (1 << 31) - 50_000  # the i32 wrap of the counts, too
    gaps_s = [0.01] * 30 + [0.005, 0.2, 2.0, 0.011, 0.009, 0.5] * 5
    for gap in gaps_s:
        t += gap
        uptime = start_ms + (t - 100.0) * 1000.0 * rate
        latched = math.floor(uptime / 10.0) * 10  # the 10 ms control tick latched it
        moved = round(speed_mm_s * (latched - start_ms) / 1000.0 / MM_PER_COUNT)
        c = ((pos_counts + moved + (1 << 31)) % (1 << 32)) - (1 << 31)
        s = EncoderSample(0, latched % (1 << 32), (c, c, c, c), t - 0.0006, t)
        assert check.judge(s) == PLAUSIBLE, (gap, s)
        check.accept(s)


def test_a_timestamp_behind_the_last_is_a_reboot_question():
    check = EncoderCheck()
    check.accept(_sample(50_000, [0, 0, 0, 0], 50.0))
    assert check.judge(_sample(120, [0, 0, 0, 0], 50.2)) == WENT_BACK
    assert check.judge(_sample(120, [0, 0, 0, 0], 50.2, epoch=1)) == PLAUSIBLE  # after a reboot


def test_two_agreeing_readings_outvote_a_corrupted_reference():
    check = EncoderCheck()
    check.accept(_sample(10_000 + (1 << 20), [5, 5, 5, 5], 10.0))  # taken, but its timestamp was hit
    assert check.judge(_sample(10_010, [6, 6, 6, 6], 10.01)) == WENT_BACK
    assert check.judge(_sample(10_000 + (1 << 22), [0, 0, 0, 0], 10.02)) == IMPLAUSIBLE
    check = EncoderCheck()
    check.accept(_sample(10_000, [5, 5, 1 << 24, 5], 10.0))  # counts[2] hit
    assert check.judge(_sample(10_010, [6, 6, 6, 6], 10.01)) == IMPLAUSIBLE
    assert check.judge(_sample(10_020, [7, 7, 7, 7], 10.02)) == PLAUSIBLE


class _MovingMotor:
    """GET_ENCODERS of a robot at 500 mm/s, latched on the 10 ms tick of the module's uptime."""

    def __init__(self, now: Callable[[], float], version: int) -> None:
        self.now = now
        self.t0 = now() - 30.0  # booted 30 s ago
        self.check = protocol.framing(version, MOTOR).response

    def truth(self) -> dict:
        ts = math.floor((self.now() - self.t0) * 100.0) * 10
        c = round(500.0 * ts / 1000.0 / MM_PER_COUNT)
        return {"timestamp_ms": ts, "counts": [c, c, c + 7, c + 7]}

    def __call__(self, frame: bytes) -> bytes:
        assert frame[0] == protocol.command("GET_ENCODERS").code, frame
        self.last = self.truth()
        return protocol.response("GET_ENCODERS", check=self.check, **self.last)


def _popcount_blind(module: _MovingMotor, ts_bit: int = 30) -> Callable[[bytes], bytes]:
    """A timestamp bit 0->1 (bit 30: +12 days) with a 1->0 in counts[0]: the popcount passes it."""

    def hit(data: bytes) -> bytes:
        ones = [b for b in range(48, 80) if data[b // 8] & (0x80 >> (b % 8))]
        return flip(data, (47 - ts_bit, ones[-1]))

    return hit


def test_a_sequence_of_readings_each_hit_by_a_crc_blind_pair_is_read_true():
    clock = FakeClock()
    module = _MovingMotor(clock.now, 2)
    bus = ScriptedBus(clock, module)
    motor = MotorController(ProtocolClient(bus, MOTOR, clock, version=2))
    for pair in blind_pairs("GET_ENCODERS"):
        bus.corrupt = [flips(pair.bits)]
        ts, counts = motor.encoders()
        assert {"timestamp_ms": ts, "counts": list(counts)} == module.last, pair
        clock.sleep(0.01)
    assert motor.implausible == 0  # the link's confirm read caught them all first


def test_an_implausible_v1_reading_is_read_again_and_reported():
    clock = FakeClock()
    module = _MovingMotor(clock.now, 1)
    bus = ScriptedBus(clock, module)
    client = ProtocolClient(bus, MOTOR, clock, version=1)
    rejected: list[dict] = []
    client.on_rejected.append(lambda cmd, got, gave_up: rejected.append(got))
    motor = MotorController(client)
    motor.encoders()
    clock.sleep(0.01)
    bus.corrupt = [_popcount_blind(module)]
    ts, counts = motor.encoders()
    assert {"timestamp_ms": ts, "counts": list(counts)} == module.last
    assert motor.implausible == 1 and len(rejected) == 1 and rejected[0] != module.last


def test_readings_that_stay_implausible_are_never_used():
    clock = FakeClock()
    module = _MovingMotor(clock.now, 1)
    bus = ScriptedBus(clock, module)
    motor = MotorController(ProtocolClient(bus, MOTOR, clock, version=1))
    motor.encoders()
    bus.corrupt = [_popcount_blind(module, b) for b in (30, 29, 28, 27)]  # random hits differ
    clock.sleep(0.01)
    with pytest.raises(RetriesExhausted, match="no wheel"):
        motor.encoders()


def test_the_async_driver_applies_the_same_rules():
    async def main() -> tuple[int, dict, dict]:
        clock = FakeClock()  # the bus's; the async driver times readings by the loop
        # the module's uptime on the loop's (virtual) clock: no reading depends on how fast
        # the machine runs
        module = _MovingMotor(asyncio.get_running_loop().time, 1)
        bus = ScriptedBus(clock, module)
        motor = AsyncMotorController(AsyncProtocolClient(bus, MOTOR, version=1))
        await motor.read_encoders()
        await asyncio.sleep(0.01)
        bus.corrupt = [_popcount_blind(module)]
        r = await motor.read_encoders()
        return motor.implausible, {"timestamp_ms": r.timestamp_ms, "counts": list(r.counts)}, module.last

    implausible, got, truth = run(main())
    assert implausible == 1 and got == truth
