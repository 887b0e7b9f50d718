"""Plausibility of GET_ENCODERS readings: defence in depth beyond the frame check.

Written once, without I/O: ``EncoderCheck`` judges a reading against the last one it
accepted, and the sync (``host.drivers.motor``) and async (``host.aio.drivers``) motor
drivers do the I/O its verdict asks for (read again, check for a reboot). A reading it
refuses is read again, counted (``implausible_rejected``) and reported to the link's
``on_rejected`` listeners, never used.

Rules, within one boot of the module (a reboot restarts timestamp and counts):

1. The latch timestamp moves with the host's clock. Between the earlier reading's
   request and the later one's answer the module's uptime advanced by the host time
   between them within ``UPTIME_RATE_TOLERANCE`` (2 %, an RC-clocked MCU; a crystal is
   50 ppm); a timestamp lags the request by up to one control period (10 ms on the
   robot, at most 100 ms in any build) plus the read; ``UPTIME_SLACK_MS`` (100 ms) covers
   both. So the timestamp advance lies in [host time between answer and request - 2 % -
   100 ms, host time between request and answer + 2 % + 100 ms]. A flip of timestamp
   bit 7 or higher (128 ms and more) breaks it.
2. No wheel turns faster than ``MAX_PLAUSIBLE_WHEEL_SPEED_MM_S`` (3 x the SET_SPEED limit;
   the gear motors' free speed at full charge is below 1.5 x): a count step beyond that
   speed times the timestamp advance (plus two control periods and two counts of
   quantisation) is a corrupted reading.
3. A timestamp behind the last one (the u32 wrap excepted) is a reboot or a corruption:
   the driver asks GET_STATUS (``WENT_BACK``).

The reference can itself be wrong (a corrupted reading a version 1 frame let through):
two readings in a row that agree with each other but not with it outvote it. (So the
same corruption in two fresh readings in a row would pass: random bus errors do not
repeat; a stuck bus line is a single-bit error, which both checks see.)
"""

from __future__ import annotations

from typing import ClassVar, Final

from host.frozen import FrozenValue
from host.robot_constants import MM_PER_COUNT
from host.uptime import (
    UPTIME_RATE_TOLERANCE,
    UPTIME_SLACK_MS,
    UPTIME_WRAP_MS,
    uptime_went_back,
)
from protocol import MAX_SPEED_MM_S

MAX_PLAUSIBLE_WHEEL_SPEED_MM_S: Final = 3 * MAX_SPEED_MM_S
ENCODER_SLACK_MS: Final = 20  # two control periods: counts and timestamp latch at the period
COUNT_SLACK: Final = 2  # the counts' quantisation, both readings
IMPLAUSIBLE_RETRIES: Final = 3  # fresh GET_ENCODERS reads after a refused one, before giving up

PLAUSIBLE: Final = 0
IMPLAUSIBLE: Final = 1
WENT_BACK: Final = 2  # the timestamp went back: a reboot, or a corrupted timestamp


class EncoderSample(FrozenValue):
    """One GET_ENCODERS answer, with the host times around its call."""

    FIELDS: ClassVar[tuple[str, ...]] = ("epoch", "timestamp_ms", "counts", "request_s", "answer_s")

    def __init__(self, epoch: int, timestamp_ms: int, counts: tuple[int, ...], request_s: float,
                 answer_s: float) -> None:
        self.epoch: Final = epoch
        self.timestamp_ms: Final = timestamp_ms
        self.counts: Final = counts
        self.request_s: Final = request_s  # host time before the call (the request is written after it)
        self.answer_s: Final = answer_s  # host time after the call (the answer was read before it)

    def with_epoch(self, epoch: int) -> EncoderSample:
        """This reading in module boot ``epoch`` (the driver's after any reboot check)."""
        if epoch == self.epoch:
            return self
        return EncoderSample(epoch, self.timestamp_ms, self.counts, self.request_s, self.answer_s)


def _wrap_i32(v: int) -> int:
    return (v + (1 << 31)) % (1 << 32) - (1 << 31)


def follows(prev: EncoderSample, new: EncoderSample) -> bool:
    """Whether ``new`` can be the same module's reading some time after ``prev`` (rules 1, 2)."""
    dts_ms = (new.timestamp_ms - prev.timestamp_ms) % UPTIME_WRAP_MS
    lo_ms = (new.request_s - prev.answer_s) * 1000.0 * (1.0 - UPTIME_RATE_TOLERANCE) - UPTIME_SLACK_MS
    hi_ms = (new.answer_s - prev.request_s) * 1000.0 * (1.0 + UPTIME_RATE_TOLERANCE) + UPTIME_SLACK_MS
    if not lo_ms <= dts_ms <= hi_ms:
        return False
    limit = MAX_PLAUSIBLE_WHEEL_SPEED_MM_S * (dts_ms + ENCODER_SLACK_MS) / 1000.0 / MM_PER_COUNT
    limit += COUNT_SLACK
    counts, before = new.counts, prev.counts
    if len(counts) != len(before):
        raise ValueError(f"{len(counts)} encoder counts against {len(before)}")
    for i in range(len(counts)):  # an index loop: zip(strict=True) is a Python call per tick
        if abs(_wrap_i32(counts[i] - before[i])) > limit:
            return False
    return True


class EncoderCheck:
    """The plausibility rules of one motor controller's readings (see the module doc)."""

    def __init__(self) -> None:
        self.last: EncoderSample | None = None  # the last reading taken
        self._refused: EncoderSample | None = None  # the reading refused just before

    def judge(self, new: EncoderSample) -> int:
        """``PLAUSIBLE``, ``IMPLAUSIBLE`` or ``WENT_BACK`` (the driver checks for a reboot)."""
        last = self.last
        if last is None or last.epoch != new.epoch:
            return PLAUSIBLE
        if uptime_went_back(new.timestamp_ms, last.timestamp_ms):
            return WENT_BACK
        if follows(last, new):
            return PLAUSIBLE
        refused, self._refused = self._refused, new
        if refused is not None and refused.epoch == new.epoch and follows(refused, new):
            return PLAUSIBLE  # two fresh readings agree: the reference was the corrupted one
        return IMPLAUSIBLE

    def accept(self, sample: EncoderSample) -> None:
        """``sample`` is the reading the driver returns (its epoch after any reboot check)."""
        self.last = sample
        self._refused = None
