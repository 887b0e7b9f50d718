"""Motor-controller firmware model through the bus with raw frames: bad requests, latched
faults and the watchdog (the rig: motor_rig.py)."""

from __future__ import annotations

from typing import Any

import pytest

import protocol
from emulator.firmware.motor_params import DEFAULT_KP
from emulator.interfaces import BridgeMode
from protocol import DriveMode, ErrorCode, MotorFault
from tests.emulator.firmware.motor_rig import (
    CODES_PER_A,
    PERIOD_S,
    ZERO,
    Rig,
    frame,
)


@pytest.fixture
def rig() -> Rig:
    return Rig()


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
