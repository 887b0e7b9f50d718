"""The protocol slave engine (section 3, 4, 7) on a test module with trivial handlers."""

import errno

import pytest
from smbus2 import i2c_msg

import protocol
from emulator.bus import I2CBus
from emulator.clock import VirtualClock
from emulator.firmware.base import FirmwareModel
from emulator.smbus import SMBus
from protocol import ErrorCode, Module, ResetCause
from tests.helpers import TestModule


@pytest.fixture
def rig():
    clock = VirtualClock()
    bus = I2CBus(clock)
    mod = TestModule(clock)
    bus.attach(0x10, mod.slave)
    mod.power_on(ResetCause.POWER_ON)
    clock.sleep(0.06)
    return clock, bus, SMBus(bus), mod


def xfer(smb, raw, n):
    w = i2c_msg.write(0x10, raw)
    r = i2c_msg.read(0x10, n)
    smb.i2c_rdwr(w, r)
    return bytes(r)


def test_no_request_before_the_first_request(rig):
    _, _, smb, _ = rig
    r = i2c_msg.read(0x10, 4)
    smb.i2c_rdwr(r)
    assert bytes(r) == bytes([0x80, 0x01, 0x07, 0x05]) == protocol.NO_REQUEST_RESPONSE


def test_identify_back_to_back_at_100khz(rig):
    _, _, smb, _ = rig
    resp = xfer(smb, protocol.request("IDENTIFY"), 9)
    assert protocol.parse_response("IDENTIFY", resp) == {
        "module": 0x4D, "protocol": 1, "fw_major": 2, "fw_minor": 7, "capabilities": 0
    }


def test_busy_at_400khz_then_success_after_ready_time(rig):
    clock, bus, smb, _ = rig
    bus.bitrate_hz = 400_000
    resp = xfer(smb, protocol.request("IDENTIFY"), 9)
    assert resp[:4] == protocol.error_response(0x01, ErrorCode.BUSY)
    clock.sleep(50e-6)
    r = i2c_msg.read(0x10, 9)
    smb.i2c_rdwr(r)
    assert protocol.parse_response("IDENTIFY", bytes(r))["module"] == 0x4D


def test_response_is_rereadable_and_padded(rig):
    _, _, smb, _ = rig
    first = xfer(smb, protocol.request("GET_SPEED"), 16)
    r = i2c_msg.read(0x10, 16)
    smb.i2c_rdwr(r)
    assert bytes(r) == first
    assert first[11:] == b"\xff" * 5


def test_probe_write_changes_nothing(rig):
    _, _, smb, mod = rig
    before = xfer(smb, protocol.request("GET_SPEED"), 11)
    smb.write_quick(0x10)
    r = i2c_msg.read(0x10, 11)
    smb.i2c_rdwr(r)
    assert bytes(r) == before
    assert mod.rx_frames == 1 and mod.rx_errors == 0


GOOD_DUTY = protocol.request("SET_DUTY", duties_permille=[0, 0, 0, 0])
ONE_BYTE_LONG_IDENTIFY = bytes([0x01, 0x01, 0x00, 0x02])  # LEN 1 is wrong for IDENTIFY


@pytest.mark.parametrize(
    "raw, code, error, counter",
    [
        (b"\x01", 0x80, ErrorCode.BAD_LENGTH, "bad_length"),
        (b"\x01\x00", 0x80, ErrorCode.BAD_LENGTH, "bad_length"),
        (b"\x11\x08\x00\x00", 0x11, ErrorCode.BAD_LENGTH, "bad_length"),
        (GOOD_DUTY + b"\x00", 0x11, ErrorCode.BAD_LENGTH, "bad_length"),
        (b"\x01\x00\x00", 0x01, ErrorCode.BAD_CHECKSUM, "bad_checksum"),
        (protocol.encode_frame(0x30, b"\x00"), 0x30, ErrorCode.UNKNOWN_COMMAND, "unknown_command"),
        (protocol.encode_frame(0x7F, b""), 0x7F, ErrorCode.UNKNOWN_COMMAND, "unknown_command"),
        (ONE_BYTE_LONG_IDENTIFY, 0x01, ErrorCode.BAD_LENGTH, "bad_length"),
        (protocol.request("SET_DUTY", validate=False, duties_permille=[0, 1001, 0, 0]),
         0x11, ErrorCode.BAD_VALUE, "bad_value"),
        (protocol.request("SET_PID", validate=False, wheel=4, kp=1, ki=1, kd=1),
         0x14, ErrorCode.BAD_VALUE, "bad_value"),
    ],
)
def test_validation_failures_in_spec_order(rig, raw, code, error, counter):
    _, _, smb, mod = rig
    resp = xfer(smb, raw, 6)
    assert resp[:4] == protocol.error_response(code, error)
    assert mod.calls == []  # a rejected request changes no state
    errors = protocol.parse_response("GET_ERRORS", xfer(smb, protocol.request("GET_ERRORS"), 11))
    assert errors[counter] == 1 and sum(errors.values()) == 1
    status = protocol.parse_response("GET_STATUS", xfer(smb, protocol.request("GET_STATUS"), 15))
    assert status["rx_errors"] == 1
    assert status["rx_frames"] == 2  # GET_ERRORS and this GET_STATUS


def test_not_allowed_from_the_handler(rig):
    _, _, smb, mod = rig
    mod.locked = True
    resp = xfer(smb, GOOD_DUTY, 4)
    assert resp == protocol.error_response(0x11, ErrorCode.NOT_ALLOWED)
    assert mod.rx_errors == 1 and mod.calls == []


def test_error_counters_saturate(rig):
    _, _, smb, mod = rig
    mod.error_counts["bad_checksum"] = 0xFFFE
    for _ in range(3):
        xfer(smb, b"\x01\x00\x00", 4)
    assert mod.error_counts["bad_checksum"] == 0xFFFF


def test_unpowered_and_booting_modules_nack():
    clock = VirtualClock()
    bus = I2CBus(clock)
    mod = TestModule(clock)
    bus.attach(0x10, mod.slave)
    smb = SMBus(bus)
    with pytest.raises(OSError) as info:
        smb.write_quick(0x10)
    assert info.value.errno == errno.EREMOTEIO
    mod.power_on(ResetCause.POWER_ON)
    clock.sleep(0.049)
    with pytest.raises(OSError):
        smb.write_quick(0x10)
    clock.sleep(0.002)
    smb.write_quick(0x10)


def test_uptime_and_power_loss_forgets_everything(rig):
    clock, _, smb, mod = rig
    clock.sleep(1.0)
    st = protocol.parse_response("GET_STATUS", xfer(smb, protocol.request("GET_STATUS"), 15))
    assert st["reset_cause"] == ResetCause.POWER_ON
    assert 1009 <= st["uptime_ms"] <= 1011
    mod.power_off()
    with pytest.raises(OSError):
        smb.write_quick(0x10)
    mod.power_on(2)
    clock.sleep(0.051)
    r = i2c_msg.read(0x10, 4)
    smb.i2c_rdwr(r)
    assert bytes(r) == protocol.NO_REQUEST_RESPONSE
    st = protocol.parse_response("GET_STATUS", xfer(smb, protocol.request("GET_STATUS"), 15))
    assert st["reset_cause"] == 2 and st["rx_frames"] == 1 and st["uptime_ms"] < 5


def test_reset_reboots_after_the_response_is_read(rig):
    clock, _, smb, mod = rig
    resp = xfer(smb, protocol.request("RESET"), 3)
    assert resp == b"\x04\x00\x01"
    with pytest.raises(OSError):
        smb.write_quick(0x10)
    clock.sleep(0.051)
    st = protocol.parse_response("GET_STATUS", xfer(smb, protocol.request("GET_STATUS"), 15))
    assert st["reset_cause"] == ResetCause.RESET_COMMAND


def test_reset_reboots_10ms_after_the_request_if_not_read(rig):
    clock, bus, smb, _ = rig
    bus.write(0x10, protocol.request("RESET"))
    clock.sleep(0.009)
    smb.write_quick(0x10)
    clock.sleep(0.002)
    with pytest.raises(OSError):
        smb.write_quick(0x10)


def test_slower_module_is_busy_for_longer(rig):
    clock, _, smb, mod = rig
    mod.set_ready_time_scale(10.0)  # 500 us
    resp = xfer(smb, protocol.request("IDENTIFY"), 9)
    assert resp[:4] == protocol.error_response(0x01, ErrorCode.BUSY)
    clock.sleep(500e-6)
    r = i2c_msg.read(0x10, 9)
    smb.i2c_rdwr(r)
    assert bytes(r)[0] == 0x01


def test_a_module_missing_a_handler_is_refused_at_construction():
    class Incomplete(FirmwareModel):
        MODULE = Module.SENSOR

    with pytest.raises(TypeError, match="cmd_get_imu"):
        Incomplete(VirtualClock())


def test_a_reset_cancels_a_one_shot_due_at_this_instant(rig):
    # the task list is pruned of one-shots that ran; one due now has not run yet
    clock, _, _, mod = rig
    fired = []
    for _ in range(70):
        mod.after(1.0, lambda: None)  # enough pending tasks that every after() prunes
    mod.after(0.0, lambda: fired.append("due now"))
    mod.after(1.0, lambda: None)  # prunes, while "due now" has not run
    mod.reboot(ResetCause.WATCHDOG)
    clock.sleep(0.01)
    assert fired == []
