"""Motor controller (0x10) driver; also the executor's ``Drive``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import IntFlag
from typing import ClassVar, Final

from host.drivers.base import ModuleDriver
from host.errors import RetriesExhausted
from host.link import ProtocolClient
from host.motion.interfaces import EncoderReading
from host.plausibility import (
    IMPLAUSIBLE_RETRIES,
    PLAUSIBLE,
    WENT_BACK,
    EncoderCheck,
    EncoderSample,
)
from protocol import (
    DEFAULT_WATCHDOG_MS,
    DriveMode,
    ModuleId,
    MotorFault,
    command,
    value_name,
)

_ENCODERS: Final = command("GET_ENCODERS")

# DEFAULT_WATCHDOG_MS is the spec's boot default; the host sets it explicitly so a
# reboot cannot change it.


def gain_to_q88(gain: float) -> int:
    if not 0.0 <= gain < 256.0:
        raise ValueError(f"gain {gain!r} does not fit unsigned Q8.8 (0 <= gain < 256)")
    return int(round(gain * 256.0))


def q88_to_gain(raw: int) -> float:
    return raw / 256.0


@dataclass(frozen=True)
class PidGains:
    kp: float
    ki: float
    kd: float


@dataclass(frozen=True)
class DriveState:
    mode: int
    alert: int
    duties_permille: tuple[int, ...]
    motor_supply_mv: int

    @property
    def mode_name(self) -> str:
        return value_name(DriveMode, self.mode)


class MotorController(ModuleDriver):
    EXPECTED_MODULE_ID: ClassVar[int] = ModuleId.MOTOR
    FAULTS: ClassVar[type[IntFlag] | None] = MotorFault

    def __init__(
        self,
        client: ProtocolClient,
        watchdog_ms: int = DEFAULT_WATCHDOG_MS,
        gains: Mapping[int, PidGains] | None = None,
    ) -> None:
        super().__init__(client)
        self.encoder_check = EncoderCheck()
        self.watchdog_ms = watchdog_ms
        self.gains = dict(gains or {})  # wheel (0..3, 0xFF all) -> gains; empty = firmware defaults

    def initialise(self) -> None:
        self.set_watchdog(self.watchdog_ms)
        for wheel, g in self.gains.items():
            self.set_pid(wheel, g)

    # -- commands -------------------------------------------------------------------
    def set_speed(self, speeds_mm_s: Sequence[int]) -> None:
        self.call("SET_SPEED", speeds_mm_s=[int(s) for s in speeds_mm_s])

    def set_duty(self, duties_permille: Sequence[int]) -> None:
        self.call("SET_DUTY", duties_permille=[int(d) for d in duties_permille])

    def coast(self) -> None:
        self.call("COAST")

    def brake(self) -> None:
        self.call("BRAKE")

    def set_pid(self, wheel: int, gains: PidGains) -> None:
        self.call(
            "SET_PID",
            wheel=wheel,
            kp=gain_to_q88(gains.kp),
            ki=gain_to_q88(gains.ki),
            kd=gain_to_q88(gains.kd),
        )

    def get_pid(self, wheel: int) -> PidGains:
        r = self.call("GET_PID", wheel=wheel)
        return PidGains(q88_to_gain(r["kp"]), q88_to_gain(r["ki"]), q88_to_gain(r["kd"]))

    def set_watchdog(self, timeout_ms: int) -> None:
        self.call("SET_WATCHDOG", timeout_ms=timeout_ms)

    def clear_faults(self) -> None:
        self.call("CLEAR_FAULTS")

    def encoders(self) -> tuple[int, tuple[int, int, int, int]]:
        """Latch time and counts; a reading no wheel could produce (``host.plausibility``) is
        read again, up to ``IMPLAUSIBLE_RETRIES`` times, then ``RetriesExhausted``."""
        for _ in range(IMPLAUSIBLE_RETRIES + 1):
            t0 = self.clock.now()
            # timestamp_ms, counts 0..3: the response's values in order (no dict per tick)
            v = self.call_values("GET_ENCODERS")
            s = EncoderSample(self.epoch, v[0], (v[1], v[2], v[3], v[4]), t0, self.clock.now())
            verdict = self.encoder_check.judge(s)
            if verdict == WENT_BACK:  # a reboot restarts timestamp and counts; else it was hit
                verdict = PLAUSIBLE if self.check_reboot() else verdict
            if verdict == PLAUSIBLE:
                break
            self.implausible += 1  # a corruption the frame check missed: ask again
            self.client.note_rejected("GET_ENCODERS", _ENCODERS.response_layout.from_values(v))
        else:
            raise RetriesExhausted(self.client.address, "GET_ENCODERS",
                                   f"{IMPLAUSIBLE_RETRIES + 1} readings no wheel could produce")
        self.observe_uptime(s.timestamp_ms)
        self.encoder_check.accept(s.with_epoch(self.epoch))  # the epoch after any reboot
        c = s.counts
        return s.timestamp_ms, (c[0], c[1], c[2], c[3])

    def read_encoders(self) -> EncoderReading:
        ts, counts = self.encoders()
        return EncoderReading(counts, ts, self.epoch)

    def speeds(self) -> list[int]:
        return list(self.call("GET_SPEED")["speeds_mm_s"])

    def currents(self) -> list[int]:
        return list(self.call("GET_CURRENT")["currents_ma"])

    def drive(self) -> DriveState:
        r = self.call("GET_DRIVE")
        return DriveState(r["mode"], r["alert"], tuple(r["duties_permille"]), r["motor_supply_mv"])
