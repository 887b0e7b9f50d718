"""Motor-controller firmware model against fake wheels, through the bus with raw frames.

The fakes stand in for the plant at the WheelIO / MotorSupply seam only: a
wheel is an encoder that turns at a set rate, an ADC channel that returns a set
code, and an ALERT line the test trips. Everything the host sees goes through
I2C frames on an I2CBus.
"""

from __future__ import annotations

import math
from typing import Any

import pytest

import protocol
from emulator.bus import I2CBus
from emulator.clock import NS_PER_S, VirtualClock
from emulator.firmware.motor_controller import MotorControllerFirmware
from emulator.firmware.motor_params import (
    DEFAULT_KD,
    DEFAULT_KI,
    DEFAULT_KP,
    MotorControllerParams,
)
from emulator.interfaces import BridgeMode, MotorSupply, WheelIO
from protocol import DriveMode, ErrorCode, MotorFault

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


@pytest.fixture
def rig() -> Rig:
    return Rig()


def frame(code: int, data: bytes = b"") -> bytes:
    head = bytes((code, len(data))) + data
    return head + bytes((protocol.checksum(head),))


# -- happy paths of every command ----------------------------------------------------

def test_identify_says_motor_controller_protocol_1(rig: Rig) -> None:
    # raw bytes on the wire: 01 00 01 -> 01 06 4D 01 01 00 00 00 CHK
    resp = rig.raw(bytes([0x01, 0x00, 0x01]), 9)
    assert resp[:8] == bytes([0x01, 0x06, 0x4D, 0x01, 0x01, 0x00, 0x00, 0x00])
    assert resp[8] == protocol.checksum(resp[:8])


def test_status_after_power_on(rig: Rig) -> None:
    st = rig.status()
    assert st["reset_cause"] == 1
    assert st["state"] == DriveMode.COAST
    assert st["faults"] == 0
    assert st["rx_frames"] == 1 and st["rx_errors"] == 0
    assert 0 <= st["uptime_ms"] <= 2


def test_get_errors_counts_rejected_frames(rig: Rig) -> None:
    rig.error(frame(0x10, bytes(7)))  # BAD_LENGTH
    rig.error(b"\x01\x00\x00")  # BAD_CHECKSUM
    rig.error(frame(0x30, b"\x00"))  # UNKNOWN_COMMAND (a sensor-module command)
    rig.error(protocol.request("GET_PID", validate=False, wheel=9))  # BAD_VALUE
    assert rig.call("GET_ERRORS") == {
        "bad_checksum": 1, "bad_length": 1, "unknown_command": 1, "bad_value": 1}


@pytest.mark.parametrize(("name", "fields", "mode", "bridges"), [
    ("SET_SPEED", {"speeds_mm_s": [0, 0, 0, 0]}, DriveMode.SPEED, None),
    ("SET_DUTY", {"duties_permille": [250, -250, 1000, -1000]}, DriveMode.DUTY,
     [(BridgeMode.FORWARD, 250), (BridgeMode.REVERSE, 250),
      (BridgeMode.FORWARD, 1000), (BridgeMode.REVERSE, 1000)]),
    ("COAST", {}, DriveMode.COAST, [(BridgeMode.OFF, 0)] * 4),
    ("BRAKE", {}, DriveMode.BRAKE, [(BridgeMode.BRAKE, 0)] * 4),
])
def test_mode_commands_set_mode_and_bridges(rig: Rig, name: str, fields: dict[str, Any],
                                            mode: DriveMode, bridges: list[Any] | None) -> None:
    rig.call("SET_DUTY", duties_permille=[100, 100, 100, 100])  # start from something else
    assert rig.call(name, **fields) == {}
    d = rig.drive()
    assert d["mode"] == mode
    assert rig.status()["state"] == mode
    if bridges is not None:
        # applied immediately, before any control tick
        assert [w.bridge for w in rig.wheels] == bridges
    if name == "SET_DUTY":
        assert d["duties_permille"] == [250, -250, 1000, -1000]
    elif name != "SET_SPEED":
        assert d["duties_permille"] == [0, 0, 0, 0]


def test_set_speed_runs_the_pid_and_drives_the_bridges(rig: Rig) -> None:
    rig.call("SET_SPEED", speeds_mm_s=[200, -200, 100, 0])
    rig.clock.sleep(PERIOD_S)
    # wheels do not move: first step = kp * e + ki * e * T, in per mille (Q8.8)
    def first(e: int) -> int:
        v = (DEFAULT_KP * e + DEFAULT_KI * e * 10_000 // 1_000_000) / 256
        return int(v)
    d = rig.drive()
    assert d["duties_permille"] == [first(200), -first(200), first(100), 0]
    assert rig.wheels[0].bridge == (BridgeMode.FORWARD, first(200))
    assert rig.wheels[1].bridge == (BridgeMode.REVERSE, first(200))
    # the integral keeps growing while the wheel does not follow
    rig.clock.sleep(10 * PERIOD_S)
    assert rig.drive()["duties_permille"][0] > first(200)


def test_coast_clears_the_pid_state(rig: Rig) -> None:
    rig.call("SET_PID", wheel=0xFF, kp=256, ki=2560, kd=0)  # stays below saturation here
    rig.call("SET_SPEED", speeds_mm_s=[300, 300, 300, 300])
    rig.clock.sleep(0.2)
    wound = rig.drive()["duties_permille"][0]
    rig.call("COAST")
    rig.call("SET_SPEED", speeds_mm_s=[300, 300, 300, 300])
    rig.clock.sleep(PERIOD_S)
    assert wound > 800
    assert rig.drive()["duties_permille"][0] == 300 + 30  # a fresh first step


@pytest.mark.parametrize(("wheel", "changed"), [(0, [0]), (3, [3]), (0xFF, [0, 1, 2, 3])])
def test_set_pid_then_get_pid(rig: Rig, wheel: int, changed: list[int]) -> None:
    assert rig.call("SET_PID", wheel=wheel, kp=0x0123, ki=0xFFFF, kd=0) == {}
    for i in range(4):
        want = (0x0123, 0xFFFF, 0) if i in changed else (DEFAULT_KP, DEFAULT_KI, DEFAULT_KD)
        got = rig.call("GET_PID", wheel=i)
        assert (got["kp"], got["ki"], got["kd"]) == want


def test_set_pid_gains_act_on_the_loop(rig: Rig) -> None:
    rig.call("SET_PID", wheel=2, kp=256, ki=0, kd=0)  # 1 per mille per mm/s, P only
    rig.call("SET_SPEED", speeds_mm_s=[0, 0, 321, 0])
    rig.clock.sleep(3 * PERIOD_S)
    assert rig.drive()["duties_permille"][2] == 321


def test_set_watchdog_and_clear_faults_happy_path(rig: Rig) -> None:
    assert rig.call("SET_WATCHDOG", timeout_ms=1234) == {}
    assert rig.call("CLEAR_FAULTS") == {}
    assert rig.status()["faults"] == 0


@pytest.mark.parametrize("counts_per_period", [0, 1, 2, 7, 32, 80, 145, -1, -32, -145])
def test_get_speed_is_count_difference_over_one_period(rig: Rig, counts_per_period: int) -> None:
    for w in rig.wheels:
        w.set_rate(counts_per_period / PERIOD_S)
    rig.clock.sleep(0.1)
    expected = round(counts_per_period * MM_PER_COUNT / PERIOD_S)
    assert rig.call("GET_SPEED")["speeds_mm_s"] == [expected] * 4


def test_low_speed_measurement_is_quantised_to_one_count_per_period(rig: Rig) -> None:
    # 20 mm/s is 3.2 counts per period: the firmware sees only whole counts
    rig.wheels[0].set_rate(20 / MM_PER_COUNT)
    rig.clock.sleep(0.05)  # past the first, partial period
    seen = set()
    for _ in range(40):
        rig.clock.sleep(PERIOD_S)
        seen.add(rig.call("GET_SPEED")["speeds_mm_s"][0])
    quantum = MM_PER_COUNT / PERIOD_S
    assert seen == {round(3 * quantum), round(4 * quantum)}


def test_get_encoders_latches_counts_and_time(rig: Rig) -> None:
    rates = [1000, -2000, 0, 5760]
    for w, r in zip(rig.wheels, rates, strict=True):
        w.set_rate(r)
    rig.clock.sleep(1.004)  # clock 1.055 s = uptime 1005 ms: latest latch at 1000 ms
    enc = rig.call("GET_ENCODERS")
    assert enc["timestamp_ms"] == 1000
    # counts start from zero at boot, whatever the hardware counter held
    # the wheels turned from 0.051 s to the latch at 1.050 s
    assert enc["counts"] == [math.floor(r * 0.999 + 1e-9) for r in rates]


def test_encoder_counts_wrap_as_i32() -> None:
    rig2 = Rig(base_count=-12345)  # hardware counter value at boot does not matter
    for w in rig2.wheels:
        w.set_rate(2_000_000)  # counts per second
    rig2.clock.sleep(1100.0)  # 2.2e9 counts: past 2^31
    enc = rig2.call("GET_ENCODERS")
    # latch instant on the clock: boot ended at 0.050 s; the wheels started at 0.051 s
    t = enc["timestamp_ms"] / 1000 + 0.050 - 0.051
    true = round(2_000_000 * t)
    assert true > 2**31
    assert enc["counts"][0] == true - 2**32
    # the speed across the wrap is still right (int32 difference)
    assert rig2.call("GET_SPEED")["speeds_mm_s"][0] == _sat(round(20_000 * MM_PER_COUNT / PERIOD_S))


def _sat(x: int) -> int:
    return max(-32768, min(32767, x))


@pytest.mark.parametrize("amps", [0.0, 0.5, -0.5, 1.234, -2.0, 4.9])
def test_get_current_converts_the_adc_code(rig: Rig, amps: float) -> None:
    for w in rig.wheels:
        w.adc_code = ZERO + round(amps * CODES_PER_A)
    rig.clock.sleep(PERIOD_S)
    got = rig.call("GET_CURRENT")["currents_ma"]
    assert all(abs(g - amps * 1000) <= 7 for g in got), got  # one code is 6.5 mA


def test_current_zero_is_calibrated_at_boot() -> None:
    # an ACS712 whose zero sits 1 % of Vcc high: at boot (bridges off, no current)
    # the firmware takes that as its zero, so it reads 0 mA, not 270 mA
    r = Rig.__new__(Rig)
    r.clock = VirtualClock()
    r.bus = I2CBus(r.clock)
    r.wheels = [FakeWheel(r.clock) for _ in range(4)]
    offset = round(0.05 * PARAMS.acs712_divider / PARAMS.adc_vref_v * FULL)
    for w in r.wheels:
        w.adc_code = ZERO + offset
    r.supply = FakeSupply()
    r.fw = MotorControllerFirmware(r.clock, r.wheels, r.supply, None)
    r.bus.attach(ADDR, r.fw.slave)
    r.fw.power_on()
    r.clock.sleep(0.07)
    assert r.call("GET_CURRENT")["currents_ma"] == [0, 0, 0, 0]
    r.wheels[1].adc_code = ZERO + offset + round(CODES_PER_A)
    r.clock.sleep(PERIOD_S)
    assert abs(r.call("GET_CURRENT")["currents_ma"][1] - 1000) <= 7


@pytest.mark.parametrize(("volts", "mv", "low"), [
    (12.6, 12600, False), (10.0, 10000, False), (9.99, 9990, True), (0.0, 0, True)])
def test_motor_supply_reported_and_low_flag(rig: Rig, volts: float, mv: int, low: bool) -> None:
    rig.supply.v = volts
    rig.clock.sleep(PERIOD_S)
    assert rig.drive()["motor_supply_mv"] == mv
    assert bool(rig.status()["faults"] & MotorFault.MOTOR_SUPPLY_LOW) is low


def test_speed_mode_holds_still_while_the_motor_line_is_low(rig: Rig) -> None:
    rig.call("SET_PID", wheel=0xFF, kp=256, ki=256, kd=0)  # 1 per mille per mm/s, per mm
    rig.supply.v = 0.0
    rig.call("SET_SPEED", speeds_mm_s=[500, 500, 500, 500])
    rig.clock.sleep(0.3)
    assert rig.drive()["duties_permille"] == [0, 0, 0, 0]
    rig.supply.v = 12.0
    rig.clock.sleep(PERIOD_S * 1.5)
    # no wound-up integrator: one or two fresh steps (500 + 5 per tick), where 0.3 s
    # of integrating would have added 150
    assert rig.drive()["duties_permille"][0] in (505, 510)


def test_get_drive_reports_alert_bits(rig: Rig) -> None:
    rig.wheels[1].alert = True
    rig.wheels[3].alert = True
    assert rig.drive()["alert"] == 0b1010


# -- errors -------------------------------------------------------------------------------

BAD_VALUE_REQUESTS = [
    ("SET_SPEED", {"speeds_mm_s": [0, 0, 0, 1001]}),
    ("SET_SPEED", {"speeds_mm_s": [-1001, 0, 0, 0]}),
    ("SET_SPEED", {"speeds_mm_s": [32767, 0, 0, 0]}),
    ("SET_DUTY", {"duties_permille": [0, 1001, 0, 0]}),
    ("SET_DUTY", {"duties_permille": [0, 0, -32768, 0]}),
    ("SET_PID", {"wheel": 4, "kp": 1, "ki": 1, "kd": 1}),
    ("SET_PID", {"wheel": 0xFE, "kp": 1, "ki": 1, "kd": 1}),
    ("GET_PID", {"wheel": 4}),
    ("GET_PID", {"wheel": 0xFF}),
]


@pytest.mark.parametrize(("name", "fields"), BAD_VALUE_REQUESTS)
def test_out_of_range_fields_are_bad_value_and_change_nothing(rig: Rig, name: str,
                                                              fields: dict[str, Any]) -> None:
    rig.call("SET_DUTY", duties_permille=[10, 10, 10, 10])
    before = [w.bridge for w in rig.wheels]
    code = protocol.command(name).code
    resp = rig.raw(protocol.request(name, validate=False, **fields), 4)
    assert resp == bytes([code | 0x80, 1, ErrorCode.BAD_VALUE,
                          protocol.checksum(bytes([code | 0x80, 1, ErrorCode.BAD_VALUE]))])
    assert [w.bridge for w in rig.wheels] == before
    assert rig.drive()["mode"] == DriveMode.DUTY
    assert all(rig.call("GET_PID", wheel=i)["kp"] == DEFAULT_KP for i in range(4))


@pytest.mark.parametrize("name", [c.name for c in protocol.commands_of(protocol.Module.MOTOR).values()])
def test_wrong_len_for_every_command_is_bad_length(rig: Rig, name: str) -> None:
    cmd = protocol.command(name)
    assert rig.error(frame(cmd.code, bytes(cmd.request_size + 1))) == ErrorCode.BAD_LENGTH
    if cmd.request_size:
        assert rig.error(frame(cmd.code, bytes(cmd.request_size - 1))) == ErrorCode.BAD_LENGTH


@pytest.mark.parametrize(("raw", "error"), [
    (b"\x10", ErrorCode.BAD_LENGTH),
    (b"\x12\x00\x03", ErrorCode.BAD_CHECKSUM),
    (frame(0x30, b"\x00"), ErrorCode.UNKNOWN_COMMAND),
    (frame(0x18), ErrorCode.UNKNOWN_COMMAND),
])
def test_malformed_frames(rig: Rig, raw: bytes, error: ErrorCode) -> None:
    assert rig.error(raw) == error


def _trip_alert(rig: Rig, wheel: int = 2, persists: bool = False) -> None:
    rig.wheels[wheel].alert = True
    rig.wheels[wheel].cause_persists = persists
    rig.clock.sleep(PERIOD_S)


@pytest.mark.parametrize(("name", "fields"), [
    ("SET_SPEED", {"speeds_mm_s": [100, 100, 100, 100]}),
    ("SET_DUTY", {"duties_permille": [100, 100, 100, 100]}),
])
def test_latched_alert_makes_drive_commands_not_allowed(rig: Rig, name: str,
                                                        fields: dict[str, Any]) -> None:
    _trip_alert(rig)
    rig.wheels[2].alert = False  # the bridge released by itself: the firmware latch stays
    rx = rig.status()["rx_errors"]
    assert rig.error(protocol.request(name, **fields)) == ErrorCode.NOT_ALLOWED
    assert rig.status()["rx_errors"] == rx + 1
    assert rig.drive()["mode"] == DriveMode.COAST
    assert all(w.bridge == (BridgeMode.OFF, 0) for w in rig.wheels)
    # after CLEAR_FAULTS the command works again
    assert rig.call("CLEAR_FAULTS") == {}
    assert rig.call(name, **fields) == {}


def test_clear_faults_not_allowed_while_the_alert_cause_persists(rig: Rig) -> None:
    _trip_alert(rig, persists=True)
    assert rig.error(frame(0x17)) == ErrorCode.NOT_ALLOWED
    assert rig.status()["faults"] & MotorFault.BRIDGE_ALERT
    rig.wheels[2].cause_persists = False  # cooled down
    assert rig.call("CLEAR_FAULTS") == {}
    assert rig.status()["faults"] == 0
    assert not rig.wheels[2].alert


def test_alert_while_driving_coasts_and_latches(rig: Rig) -> None:
    rig.call("SET_SPEED", speeds_mm_s=[200, 200, 200, 200])
    rig.clock.sleep(0.1)
    _trip_alert(rig, wheel=1)
    st = rig.status()
    assert st["faults"] & MotorFault.BRIDGE_ALERT
    assert st["state"] == DriveMode.COAST
    d = rig.drive()
    assert d["alert"] == 0b0010
    assert d["duties_permille"] == [0, 0, 0, 0]
    assert all(w.bridge == (BridgeMode.OFF, 0) for w in rig.wheels)


def test_overcurrent_latches_and_clear_fails_while_it_persists(rig: Rig) -> None:
    rig.call("SET_DUTY", duties_permille=[900, 0, 0, 0])
    # a short start-up peak does not trip the filtered threshold
    rig.wheels[0].adc_code = ZERO + round(4.0 * CODES_PER_A)
    rig.clock.sleep(2 * PERIOD_S)
    rig.wheels[0].adc_code = ZERO + round(1.0 * CODES_PER_A)
    rig.clock.sleep(0.2)
    assert not rig.status()["faults"] & MotorFault.OVERCURRENT
    rig.wheels[0].adc_code = ZERO + round(4.0 * CODES_PER_A)  # sustained 4 A > 3 A
    rig.clock.sleep(0.3)
    assert rig.status()["faults"] & MotorFault.OVERCURRENT
    assert rig.error(frame(0x17)) == ErrorCode.NOT_ALLOWED
    rig.wheels[0].adc_code = ZERO
    rig.clock.sleep(0.5)
    assert rig.call("CLEAR_FAULTS") == {}
    assert rig.status()["faults"] == 0


# -- watchdog -------------------------------------------------------------------------------

@pytest.mark.parametrize(("name", "fields"), [
    ("SET_SPEED", {"speeds_mm_s": [100, 100, 100, 100]}),
    ("SET_DUTY", {"duties_permille": [300, 300, 300, 300]}),
])
def test_watchdog_coasts_500_ms_after_the_last_accepted_request(rig: Rig, name: str,
                                                                fields: dict[str, Any]) -> None:
    rig.call(name, **fields)
    t0 = rig.clock.now()
    rig.clock.sleep(0.499 - (rig.clock.now() - t0))
    assert rig.fw.mode != DriveMode.COAST  # look inside: a request would feed the watchdog
    rig.clock.sleep(0.002)
    st = rig.status()
    assert st["state"] == DriveMode.COAST
    assert st["faults"] & MotorFault.WATCHDOG
    assert all(w.bridge == (BridgeMode.OFF, 0) for w in rig.wheels)
    # the next drive command clears it
    rig.call(name, **fields)
    assert not rig.status()["faults"] & MotorFault.WATCHDOG


@pytest.mark.parametrize("feed", ["GET_STATUS", "GET_SPEED", "GET_ENCODERS", "IDENTIFY"])
def test_any_accepted_request_feeds_the_watchdog(rig: Rig, feed: str) -> None:
    rig.call("SET_DUTY", duties_permille=[300, 300, 300, 300])
    for _ in range(10):
        rig.clock.sleep(0.3)
        rig.call(feed)
    assert rig.fw.mode == DriveMode.DUTY
    assert not rig.fw.faults() & MotorFault.WATCHDOG


def test_rejected_requests_do_not_feed_the_watchdog(rig: Rig) -> None:
    rig.call("SET_DUTY", duties_permille=[300, 300, 300, 300])
    for _ in range(3):
        rig.clock.sleep(0.2)
        rig.error(b"\x02\x00\x00")  # bad checksum
    assert rig.fw.mode == DriveMode.COAST
    assert rig.fw.faults() & MotorFault.WATCHDOG


@pytest.mark.parametrize(("timeout_ms", "silence_s", "trips"), [
    (0, 5.0, False), (100, 0.095, False), (100, 0.105, True), (2000, 1.9, False),
    (2000, 2.01, True), (65535, 65.0, False)])
def test_set_watchdog_timeout(rig: Rig, timeout_ms: int, silence_s: float, trips: bool) -> None:
    rig.call("SET_WATCHDOG", timeout_ms=timeout_ms)
    rig.call("SET_SPEED", speeds_mm_s=[50, 50, 50, 50])
    rig.clock.sleep(silence_s)
    assert bool(rig.fw.faults() & MotorFault.WATCHDOG) is trips
    assert (rig.fw.mode == DriveMode.COAST) is trips


@pytest.mark.parametrize("name", ["COAST", "BRAKE"])
def test_watchdog_does_not_act_outside_speed_and_duty(rig: Rig, name: str) -> None:
    rig.call("SET_DUTY", duties_permille=[300, 300, 300, 300])
    rig.call(name)
    rig.clock.sleep(2.0)
    assert rig.status()["faults"] == 0
    assert rig.fw.mode == (DriveMode.COAST if name == "COAST" else DriveMode.BRAKE)


# -- ready time, power, reset ---------------------------------------------------------------

def test_read_before_ready_time_is_busy(rig: Rig) -> None:
    rig.bus.bitrate_hz = 400_000
    # write and read back to back: at 400 kHz the read starts ~25 us after STOP
    resp = rig.bus.write_read(ADDR, protocol.request("GET_SPEED"), 11)
    assert resp[:4] == bytes([0xA1, 0x01, ErrorCode.BUSY, protocol.checksum(b"\xa1\x01\x05")])
    rig.clock.sleep(50e-6)
    assert protocol.parse_response("GET_SPEED", rig.bus.read(ADDR, 11))


def test_back_to_back_at_100_khz_gets_the_answer(rig: Rig) -> None:
    resp = rig.bus.transfer([
        protocol_msg(protocol.request("IDENTIFY")), read_msg(9)])[0]
    assert protocol.parse_response("IDENTIFY", resp)["module"] == 0x4D


def protocol_msg(data: bytes) -> Any:
    from emulator.bus import I2CMessage
    return I2CMessage.write_msg(ADDR, data)


def read_msg(n: int) -> Any:
    from emulator.bus import I2CMessage
    return I2CMessage.read_msg(ADDR, n)


def _dirty(rig: Rig) -> None:
    rig.call("SET_PID", wheel=0xFF, kp=1, ki=2, kd=3)
    rig.call("SET_WATCHDOG", timeout_ms=0)
    rig.call("SET_DUTY", duties_permille=[500, 500, 500, 500])
    for w in rig.wheels:
        w.set_rate(1000)
    rig.clock.sleep(0.5)


def _assert_fresh(rig: Rig, reset_cause: int) -> None:
    st = rig.status()
    assert st["reset_cause"] == reset_cause
    assert st["state"] == DriveMode.COAST
    assert st["faults"] == 0
    assert all(w.bridge == (BridgeMode.OFF, 0) for w in rig.wheels)
    assert rig.call("GET_PID", wheel=2) == {"kp": DEFAULT_KP, "ki": DEFAULT_KI, "kd": DEFAULT_KD}
    # encoders count from zero again
    assert all(abs(c) <= 20 for c in rig.call("GET_ENCODERS")["counts"])
    # and the default watchdog is back
    rig.call("SET_DUTY", duties_permille=[100, 100, 100, 100])
    rig.clock.sleep(0.55)
    assert rig.fw.mode == DriveMode.COAST


def test_reset_command_wipes_state(rig: Rig) -> None:
    _dirty(rig)
    assert rig.call("RESET") == {}
    with pytest.raises(OSError):
        rig.call("GET_STATUS")  # rebooting: address not acknowledged
    rig.clock.sleep(0.051)
    _assert_fresh(rig, reset_cause=4)


@pytest.mark.parametrize("cause", [1, 2])
def test_power_loss_wipes_state_and_coasts(rig: Rig, cause: int) -> None:
    _dirty(rig)
    rig.fw.power_off()
    assert all(w.bridge == (BridgeMode.OFF, 0) for w in rig.wheels)
    with pytest.raises(OSError):
        rig.call("GET_STATUS")
    rig.fw.power_on(cause)
    rig.clock.sleep(0.049)
    with pytest.raises(OSError):  # still booting: 50 ms
        rig.call("GET_STATUS")
    rig.clock.sleep(0.002)
    _assert_fresh(rig, reset_cause=cause)


def test_boot_and_ready_time_from_params() -> None:
    r = Rig(MotorControllerParams(boot_time_s=0.02, ready_time_scale=4.0))
    assert r.fw.boot_time_s == 0.02
    r.bus.write(ADDR, protocol.request("GET_SPEED"))
    # the read's START + address come 110 us after the STOP: past 50 us, not past 200 us
    assert r.bus.read(ADDR, 4)[2] == ErrorCode.BUSY
    r.clock.sleep(200e-6)
    assert protocol.parse_response("GET_SPEED", r.bus.read(ADDR, 11))


def test_scenario_control_period_is_used() -> None:
    r = Rig(MotorControllerParams(control_period_s=0.005))
    r.wheels[0].set_rate(10 / 0.005)  # 10 counts per 5 ms period
    r.clock.sleep(0.0123)
    assert r.call("GET_ENCODERS")["timestamp_ms"] == 10
    assert r.call("GET_SPEED")["speeds_mm_s"][0] == round(10 * MM_PER_COUNT / 0.005)


def test_control_tick_writes_bridges_only_on_change(rig: Rig) -> None:
    rig.call("SET_DUTY", duties_permille=[100, 100, 100, 100])
    writes = [w.writes for w in rig.wheels]
    rig.clock.sleep(0.4)  # 40 ticks, within the watchdog timeout
    rig.call("GET_STATUS")
    assert [w.writes for w in rig.wheels] == writes


def test_fault_bits_are_distinct() -> None:
    bits = [MotorFault.BRIDGE_ALERT, MotorFault.WATCHDOG, MotorFault.MOTOR_SUPPLY_LOW, MotorFault.OVERCURRENT]
    assert bits == [1, 2, 4, 8]
