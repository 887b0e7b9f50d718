"""The motor controller's test rig: its firmware on an I2C bus against fake wheels and supply.

The fakes stand in for the plant at the WheelIO / MotorSupply seam only: a
wheel is an encoder that turns at a set rate, an ADC channel that returns a set
code, and an ALERT line the test trips. Everything the host sees goes through
I2C frames on an I2CBus.
"""

from __future__ import annotations

import math
from typing import Any

import protocol
from emulator.bus import I2CBus
from emulator.clock import NS_PER_S, VirtualClock
from emulator.firmware.motor_controller import MotorControllerFirmware
from emulator.firmware.motor_params import MotorControllerParams
from emulator.interfaces import BridgeMode, MotorSupply, WheelIO

ADDR = 0x10
PERIOD_S = 0.010
MM_PER_COUNT = math.pi * 114.0 / 5760
PARAMS = MotorControllerParams()
FULL = 1 << PARAMS.adc_bits
ZERO = round(PARAMS.acs712_zero_v * PARAMS.acs712_divider / PARAMS.adc_vref_v * FULL)
CODES_PER_A = 0.185 * PARAMS.acs712_divider / PARAMS.adc_vref_v * FULL


class FakeWheel(WheelIO):
    """One wheel as the MCU's peripherals see it; the encoder integrates a set rate."""

    def __init__(self, clock: VirtualClock) -> None:
        self.clock = clock
        self.bridge: tuple[BridgeMode, int] = (BridgeMode.OFF, 0)
        self.writes = 0
        self._alert = False
        self.cause_persists = False
        self.adc_code = ZERO
        self.base_count = 0
        self._rate = 0.0  # counts per second
        self._pos = 0.0
        self._t = 0

    @property
    def alert(self) -> bool:
        return self._alert

    @alert.setter
    def alert(self, value: bool) -> None:  # the tests trip and release the bridge
        self._alert = value

    def set_bridge(self, mode: BridgeMode, duty_permille: int) -> None:
        assert 0 <= duty_permille <= 1000
        self.bridge = (mode, duty_permille)
        self.writes += 1

    def clear_alert(self) -> bool:
        if self.cause_persists:
            return False
        self.alert = False
        return True

    def read_current_adc(self) -> int:
        return self.adc_code

    def _advance(self) -> None:
        now = self.clock.now_ns()
        self._pos += self._rate * (now - self._t) / NS_PER_S
        self._t = now

    def set_rate(self, counts_per_s: float) -> None:
        self._advance()
        self._rate = counts_per_s

    def encoder_count(self) -> int:
        self._advance()
        return self.base_count + math.floor(self._pos + 1e-9)


class FakeSupply(MotorSupply):
    def __init__(self) -> None:
        self.v = 12.0

    def motor_supply_v(self) -> float:
        return self.v


class Rig:
    """A powered, booted motor controller on a 100 kHz bus."""

    def __init__(self, params: MotorControllerParams | None = None, base_count: int = 0) -> None:
        self.clock = VirtualClock()
        self.bus = I2CBus(self.clock, 100_000)
        self.wheels = [FakeWheel(self.clock) for _ in range(4)]
        for w in self.wheels:
            w.base_count = base_count
        self.supply = FakeSupply()
        self.fw = MotorControllerFirmware(self.clock, self.wheels, self.supply, params)
        self.bus.attach(ADDR, self.fw.slave)
        self.fw.power_on()
        self.clock.sleep(0.051)

    def raw(self, frame: bytes, read_len: int = 32) -> bytes:
        """Write a request frame, wait past the ready time, read the response."""
        self.bus.write(ADDR, frame)
        self.clock.sleep(60e-6)
        return self.bus.read(ADDR, read_len)

    def call(self, name: str, **fields: Any) -> dict[str, Any]:
        cmd = protocol.command(name)
        return protocol.parse_response(name, self.raw(protocol.request(name, **fields),
                                                      cmd.response_frame_size))

    def error(self, frame: bytes) -> int:
        resp = self.raw(frame, 4)
        assert resp[1] == 1 and resp[0] & 0x80, resp.hex()
        assert resp[3] == protocol.checksum(resp[:3])
        return resp[2]

    def status(self) -> dict[str, Any]:
        return self.call("GET_STATUS")

    def drive(self) -> dict[str, Any]:
        return self.call("GET_DRIVE")


def frame(code: int, data: bytes = b"") -> bytes:
    head = bytes((code, len(data))) + data
    return head + bytes((protocol.checksum(head),))
