"""Motor controller (0x10) driver; also the executor's ``Drive``. Its rules (configuration,
GET_ENCODERS' plausibility) are ``host.drivers.rules.MotorRules``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from enum import IntFlag
from typing import ClassVar

from host.drivers.base import ModuleDriver
from host.drivers.rules import MotorRules
from host.drivers.values import DriveState as DriveState
from host.drivers.values import PidGains as PidGains
from host.drivers.values import gain_to_q88 as gain_to_q88
from host.drivers.values import q88_to_gain
from host.link import ProtocolClient
from host.motion.interfaces import EncoderReading
from host.plausibility import PLAUSIBLE, EncoderCheck
from protocol import DEFAULT_WATCHDOG_MS, ModuleId, MotorFault


class MotorController(ModuleDriver):
    EXPECTED_MODULE_ID: ClassVar[int] = ModuleId.MOTOR
    FAULTS: ClassVar[type[IntFlag] | None] = MotorFault

    def __init__(
        self,
        client: ProtocolClient,
        watchdog_ms: int = DEFAULT_WATCHDOG_MS,
        gains: Mapping[int, PidGains] | None = None,
    ) -> None:
        self.motor_rules = MotorRules(client.address, client.note_rejected, watchdog_ms, gains)
        super().__init__(client, self.motor_rules)

    @property
    def watchdog_ms(self) -> int:
        return self.motor_rules.watchdog_ms

    @property
    def gains(self) -> dict[int, PidGains]:
        """Wheel (0..3, 0xFF all) -> gains set after every boot; empty = firmware defaults."""
        return self.motor_rules.gains

    @property
    def encoder_check(self) -> EncoderCheck:
        return self.motor_rules.encoder_check

    # -- commands -------------------------------------------------------------------
    def set_speed(self, speeds_mm_s: Sequence[int]) -> None:
        self.ask("SET_SPEED", speeds_mm_s=[int(s) for s in speeds_mm_s])

    def set_duty(self, duties_permille: Sequence[int]) -> None:
        self.ask("SET_DUTY", duties_permille=[int(d) for d in duties_permille])

    def coast(self) -> None:
        self.ask("COAST")

    def brake(self) -> None:
        self.ask("BRAKE")

    def set_pid(self, wheel: int, gains: PidGains) -> None:
        self._run(self.motor_rules.set_pid(wheel, gains))

    def get_pid(self, wheel: int) -> PidGains:
        r = self.ask("GET_PID", wheel=wheel)
        return PidGains(q88_to_gain(r.kp), q88_to_gain(r.ki), q88_to_gain(r.kd))

    def set_watchdog(self, timeout_ms: int) -> None:
        self.ask("SET_WATCHDOG", timeout_ms=timeout_ms)

    def clear_faults(self) -> None:
        self.ask("CLEAR_FAULTS")

    def encoders(self) -> tuple[int, tuple[int, int, int, int]]:
        """Latch time and counts (``MotorRules.encoders``: a reading no wheel could produce is
        read again)."""
        rules = self.motor_rules
        if not rules.quiet():
            return self._run(rules.encoders())
        # the plan's usual path (ModuleDriver.ask): one plausible reading, the uptime not back
        t0 = self.clock.now()
        r = self._ask_quiet("GET_ENCODERS", {})
        t1 = self.clock.now()
        s, verdict = rules.encoder_reading(r, t0, t1)
        if verdict != PLAUSIBLE or not rules.quiet():
            return self._run(rules.encoders((r, s, verdict)))
        if rules.uptime_went_back(s.timestamp_ms, t1):
            self.check_reboot()
        return rules.encoders_taken(s)

    def read_encoders(self) -> EncoderReading:
        ts, counts = self.encoders()
        return EncoderReading(counts, ts, self.epoch)

    def speeds(self) -> list[int]:
        return list(self.ask("GET_SPEED").speeds_mm_s)

    def currents(self) -> list[int]:
        return list(self.ask("GET_CURRENT").currents_ma)

    def drive(self) -> DriveState:
        r = self.ask("GET_DRIVE")
        return DriveState(r.mode, r.alert, r.duties_permille, r.motor_supply_mv)
