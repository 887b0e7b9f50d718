"""Shared test helpers: example values and the one round-trip helper for declared structures."""

from __future__ import annotations

import math
from typing import Any

import protocol
from emulator.firmware.base import FirmwareModel
from emulator.interfaces import Truth
from protocol import Command, ErrorCode, Field, Module

G = 9.80665


def example_value(f: Field, pick: str = "hi") -> Any:
    """An in-range value of a field: its top ('hi') or bottom ('lo') allowed value."""
    if f.choices is not None:
        v = f.choices[-1] if pick == "hi" else f.choices[0]
    else:
        lo, hi = f.type_bounds
        lo = lo if f.lo is None else f.lo
        hi = hi if f.hi is None else f.hi
        v = hi if pick == "hi" else lo
    return [v] * f.count if f.is_array else v


def example_fields(fields: tuple[Field, ...], pick: str = "hi") -> dict[str, Any]:
    return {f.name: example_value(f, pick) for f in fields}


def roundtrip_command(cmd: Command, pick: str = "hi") -> None:
    """Build, encode, decode and compare a command's request and response."""
    req_values = example_fields(cmd.request, pick)
    raw_req = protocol.request(cmd.name, **req_values)
    assert len(raw_req) == cmd.request_frame_size
    assert protocol.decode_request(cmd.name, raw_req) == req_values
    code, data = protocol.decode_frame(raw_req)
    assert code == cmd.code
    # the construct declaration parses the same bytes to the same values
    assert dict(_strip(cmd.request_struct().parse(data))) == req_values

    resp_values = example_fields(cmd.response, pick)
    raw_resp = protocol.response(cmd.name, **resp_values)
    assert len(raw_resp) == cmd.response_frame_size
    padded = raw_resp + b"\xff" * 5
    assert protocol.parse_response(cmd.name, padded) == resp_values
    assert cmd.response_struct().build(resp_values) == raw_resp[2:-1]


def _strip(container: Any) -> dict[str, Any]:
    return {k: (list(v) if isinstance(v, list) else v) for k, v in container.items() if k != "_io"}


class TestModule(FirmwareModel):
    """Motor-shaped module whose commands answer zeros; SET_DUTY is refused when locked."""

    __test__ = False
    MODULE = Module.MOTOR
    BOOT_TIME_S = 0.050
    FW_VERSION = (2, 7)

    def __init__(self, clock, **kw):
        self.calls = []
        self.locked = False
        super().__init__(clock, **kw)

    def __getattr__(self, name):
        if not name.startswith("cmd_"):
            raise AttributeError(name)
        cmd = protocol.BY_NAME[name[4:].upper()]

        def handler(**fields):
            self.calls.append((cmd.name, fields))
            return {f.name: ([0] * f.count if f.is_array else 0) for f in cmd.response}

        return handler

    def cmd_set_duty(self, duties_permille):
        if self.locked:
            return ErrorCode.NOT_ALLOWED
        self.calls.append(("SET_DUTY", duties_permille))
        return None


def module_call(emu: Any, address: int, name: str, wait_s: float | None = None,
                **fields: Any) -> dict[str, Any]:
    """One command through the emulator's smbus2 facade: write, wait the ready time, read.

    Raises ``protocol.ProtocolError`` for an error answer, OSError for a NACK."""
    from smbus2 import i2c_msg

    cmd = protocol.command(name)
    emu.bus.i2c_rdwr(i2c_msg.write(address, protocol.request(name, **fields)))
    emu.clock.sleep(cmd.ready_time_s + 20e-6 if wait_s is None else wait_s)
    r = i2c_msg.read(address, max(cmd.response_frame_size, 4))
    emu.bus.i2c_rdwr(r)
    return protocol.parse_response(name, bytes(r))


class FakeTruth(Truth):
    """Settable ground truth (body frame), the seam the chips read."""

    def __init__(self, field: tuple[float, float, float] = (0.2, 0.0, -0.4)) -> None:
        self.force = (0.0, 0.0, G)
        self.rate = (0.0, 0.0, 0.0)
        self.field = field
        self.temp = 25.0
        self.probe = 30.0
        self.walls = [(math.inf, 0.0)] * 12
        self.sharp = [math.inf, math.inf]

    def specific_force_mps2(self) -> tuple[float, float, float]:
        return self.force

    def angular_rate_rad_s(self) -> tuple[float, float, float]:
        return self.rate

    def magnetic_field_gauss(self) -> tuple[float, float, float]:
        return self.field

    def temperature_c(self) -> float:
        return self.temp

    def probe_temperature_c(self) -> float:
        return self.probe

    def proximity_target(self, sensor_index: int) -> tuple[float, float]:
        return self.walls[sensor_index]

    def digital_proximity(self, index: int) -> float:
        return self.sharp[index]
