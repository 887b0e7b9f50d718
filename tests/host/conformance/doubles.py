"""Emulated robots for the conformance tests: the real firmware models, or deliberately
non-conforming doubles of them (tests may import the emulator; the suite itself does not)."""

from __future__ import annotations

from typing import Any

import protocol
from emulator.bus import I2CDevice
from emulator.emulator import Emulator
from emulator.firmware.motor_controller import MotorControllerFirmware
from emulator.firmware.sensor_module import SensorModuleFirmware
from protocol import ErrorCode
from protocol.crc import address_byte, crc8_smbus
from protocol.frame import NO_CODE, checksum


def robot(seed: int = 0, motor: type[Any] = MotorControllerFirmware,
          sensor: type[Any] = SensorModuleFirmware) -> Emulator:
    """An emulated robot whose modules are ``motor`` and ``sensor`` (firmware classes)."""
    emu = Emulator(seed=seed, attach_firmware=False)
    sc = emu.scenario
    emu.attach_module("motor_controller",
                      motor(emu.clock, emu.wheels, emu.power, sc.motor_controller,
                            emu.rng("firmware.motor_controller")), "motor_logic_power")
    emu.attach_module("sensor_module",
                      sensor(emu.clock, emu.truth, sc.sensor_module,
                             emu.rng("firmware.sensor_module")), "sensor_power")
    return emu


class ZeroPadding(MotorControllerFirmware):
    """Pads reads past the response with 0x00 instead of 0xFF."""

    def _on_read(self, length: int) -> bytes:
        out = super()._on_read(length)
        resp = self._current_response()
        n = max(0, len(resp) - (self._read_pos - length))
        return out[:n] + b"\x00" * (len(out) - n)


class NoChecksumCheck(SensorModuleFirmware):
    """Executes frames whatever their CHK (skips validation step 2)."""

    def _execute(self, raw: bytes) -> tuple[int, bytes | ErrorCode]:
        if len(raw) >= 3 and raw[1] + 3 == len(raw):
            raw = protocol.encode_frame(raw[0], raw[2:-1])
        return super()._execute(raw)


class ExecutesBeforeRangeCheck(MotorControllerFirmware):
    """Runs SET_PID before checking the wheel's range: the rejected request changes the gains."""

    def cmd_set_pid(self, wheel: int, kp: int, ki: int, kd: int) -> None:
        for i in (range(4) if wheel not in range(4) else (wheel,)):
            self._gains[i] = (kp, ki, kd)
            self._pids[i].set_gains(kp, ki, kd)

    def _execute(self, raw: bytes) -> tuple[int, bytes | ErrorCode]:
        if len(raw) == 10 and raw[0] == 0x14 and raw[2] not in (0, 1, 2, 3, 0xFF):
            fields = protocol.command("SET_PID").request_layout.unpack(raw[2:-1])
            self.cmd_set_pid(**fields)  # type: ignore[arg-type]
        return super()._execute(raw)


class UncountedErrors(SensorModuleFirmware):
    """Rejects correctly but never counts rx_errors."""

    def _reject(self, code: int, error: ErrorCode) -> None:
        counts = dict(self.error_counts)
        super()._reject(code, error)
        self.rx_errors = (self.rx_errors - 1) & 0xFFFF
        self.error_counts = counts


class LongResetDelay(MotorControllerFirmware):
    """Reboots 50 ms after an unread RESET, not within 10 ms."""

    def cmd_reset(self) -> None:
        self._reset_on_read = True
        self.after(0.050, lambda: self.reboot(4))


class SlowBoot(SensorModuleFirmware):
    """Takes 300 ms to boot, not 200 ms."""

    def _start_boot(self, reset_cause: int) -> None:
        self.boot_time_s = 0.300
        super()._start_boot(reset_cause)


class NoRequestIsZeroes(SensorModuleFirmware):
    """Answers a read before any request with 0x80 0x00 0x00 (no NO_REQUEST error)."""

    def _current_response(self) -> bytes:
        if self._response is None:
            return bytes((NO_CODE, 0, 1))
        return super()._current_response()




class V2Slave(I2CDevice):
    """A version 2 module (protocol-v2.md) made from a version 1 firmware model: CRC-8 frames in
    and out, the version 1 IDENTIFY discovery, IDENTIFY reporting protocol 2 and CRC8.

    Stands in for the v2 firmware until it exists, so the v2 checks can be shown to pass and fail.
    ``lenient`` accepts popcount frames of every command (a deviation from section 2).
    """

    def __init__(self, fw: Any, *, lenient: bool = False) -> None:
        self.fw = fw
        self.lenient = lenient
        self._v1_answer = False
        self._pos = 0

    def i2c_address(self, read: bool) -> bool:
        if read:
            self._pos = 0
        return bool(self.fw.slave.i2c_address(read))

    def i2c_write(self, data: bytes) -> None:
        self._v1_answer = False
        if len(data) >= 3 and data[1] + 3 == len(data):
            head, chk = bytes(data[:-1]), data[-1]
            if crc8_smbus(bytes((address_byte(self.fw.address, False),)) + head) == chk:
                data = head + bytes((checksum(head),))
            elif checksum(head) == chk and (head[0] == 0x01 or self.lenient):
                self._v1_answer = True
            else:  # a CHK wrong in v2: let the v1 engine reject (and count) it
                data = head + bytes(((checksum(head) + 1) & 0xFF,))
        self.fw.slave.i2c_write(data)

    def i2c_read(self, length: int) -> bytes:
        self.fw.slave.i2c_read(length)  # the engine's own bookkeeping (RESET after a read)
        resp = self._reframe(self.fw._current_response())
        out = resp[self._pos : self._pos + length]
        self._pos += length
        return out + b"\xff" * (length - len(out))

    def i2c_stop(self) -> None:
        self.fw.slave.i2c_stop()

    def _reframe(self, v1: bytes) -> bytes:
        head = bytearray(v1[:-1])
        if head[0] == 0x01 and head[1] == 6:  # IDENTIFY: protocol 2, capabilities bit 0 (CRC8)
            head[3] = 2
            head[7] |= 0x01
        if self._v1_answer:
            return bytes(head) + bytes((checksum(bytes(head)),))
        return bytes(head) + bytes((crc8_smbus(bytes((address_byte(self.fw.address, True),)) + head),))


def v2_robot(seed: int = 0, *, lenient: bool = False, modules: tuple[str, ...] = ("motor_controller",
             "sensor_module")) -> Emulator:
    """The emulated robot with ``modules`` speaking version 2 (through ``V2Slave``)."""
    emu = robot(seed)
    for name in modules:
        fw = emu.modules[name]
        emu.i2c.detach(fw.address)
        emu.i2c.attach(fw.address, V2Slave(fw, lenient=lenient))
    return emu
