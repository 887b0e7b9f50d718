"""A test double of a firmware module: NACKs while unpowered or booting, records reset causes."""

from __future__ import annotations

from emulator.bus import I2CDevice
from emulator.clock import VirtualClock, seconds_to_ns


class FakeModule(I2CDevice):
    def __init__(self, clock: VirtualClock, address: int, boot_time_s: float) -> None:
        self.clock = clock
        self.address = address
        self.slave = self
        self.boot_ns = seconds_to_ns(boot_time_s)
        self.ready_at_ns: int | None = None
        self.causes: list[int] = []
        self.state: dict[str, int] = {}

    def power_on(self, reset_cause: int) -> None:
        self.causes.append(reset_cause)
        self.ready_at_ns = self.clock.now_ns() + self.boot_ns
        self.state = {"reset_cause": reset_cause}

    def power_off(self) -> None:
        self.ready_at_ns = None
        self.state = {}

    def i2c_address(self, read: bool) -> bool:
        return self.ready_at_ns is not None and self.clock.now_ns() >= self.ready_at_ns
