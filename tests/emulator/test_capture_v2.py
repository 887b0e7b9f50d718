"""The dissector on version 2 traffic: the version per frame (learnt from IDENTIFY, or the
preference), CRC-8 checked, the discovery exchange shown as version 1."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from smbus2 import i2c_msg

import protocol
from emulator.capture import PcapCapture
from emulator.emulator import Emulator
from tests.emulator.test_capture import LUA, needs_tshark

MOTOR, SENSOR = protocol.MOTOR_ADDRESS, protocol.SENSOR_ADDRESS
pytestmark = pytest.mark.timeout(120)  # tshark runs as a process


def _tshark(path: Path, *args: str) -> list[list[str]]:
    out = subprocess.run(["tshark", "-X", f"lua_script:{LUA}", "-r", str(path), *args, "-T", "fields",
                          "-e", "i2c.addr", "-e", "robot_fil.version", "-e", "robot_fil.cmd",
                          "-e", "robot_fil.checksum_ok"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr  # pytest-timeout guards a hang
    return [line.split("\t") for line in out.stdout.splitlines()]


def _ok(text: str) -> bool:
    return text in ("True", "1")


@pytest.fixture(scope="module")
def mixed_capture(tmp_path_factory) -> Path:
    """Motor controller on v2, sensor module on v1: discovery, then each in its version, and one
    corrupted v2 request."""
    path = tmp_path_factory.mktemp("cap") / "v2.pcap"
    emu = Emulator({"motor_controller": {"protocol": 2}}, seed=1)
    v2 = protocol.framing(2, MOTOR)

    def xfer(addr: int, frame: bytes, n: int) -> None:
        emu.bus.i2c_rdwr(i2c_msg.write(addr, frame))
        emu.clock.sleep(0.002)
        emu.bus.i2c_rdwr(i2c_msg.read(addr, n))

    with PcapCapture(path).attach(emu.bus.i2c_bus):
        emu.clock.sleep(0.3)
        for addr in (MOTOR, SENSOR):
            xfer(addr, protocol.request("IDENTIFY"), 9)  # discovery: version 1 frames
        for _ in range(3):
            xfer(MOTOR, protocol.request("GET_ENCODERS", check=v2.request), 32)
            xfer(SENSOR, protocol.request("GET_IMU", unit=0), 32)
        bad = bytearray(protocol.request("GET_STATUS", check=v2.request))
        bad[-1] ^= 0x01
        xfer(MOTOR, bytes(bad), 4)
    return path


@needs_tshark
def test_each_frame_shows_its_version_and_a_good_crc(mixed_capture):
    rows = [r for r in _tshark(mixed_capture) if r[2]]
    motor = [r for r in rows if int(r[0], 16) == MOTOR]
    sensor = [r for r in rows if int(r[0], 16) == SENSOR]
    assert [r[1] for r in motor[:2]] == ["1", "1"] and motor[0][2] == "IDENTIFY"  # discovery
    assert all(r[1] == "2" for r in motor[2:])
    assert all(r[1] == "1" for r in sensor)
    assert all(_ok(r[3]) for r in rows[:-2])
    # the corrupted request fails the CRC; the module's CRC-framed BAD_CHECKSUM answer passes
    assert not _ok(motor[-2][3]) and _ok(motor[-1][3])


@needs_tshark
def test_the_preference_fixes_the_version(mixed_capture):
    rows = [r for r in _tshark(mixed_capture, "-o", "robot_fil.version:1 (popcount)") if r[2]]
    motor = [r for r in rows if int(r[0], 16) == MOTOR]
    assert all(r[1] == "1" for r in motor)
    assert not any(_ok(r[3]) for r in motor[2:])  # CRC frames fail the popcount
