"""Rigs for the devnode tests: a bus with a protocol test module and a register device."""

from __future__ import annotations

import contextlib
import os
import shlex
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

import protocol
from emulator.bus import BusTap, I2CBus, I2CDevice, MessageRecord
from emulator.clock import VirtualClock
from emulator.firmware.base import FirmwareModel
from protocol import Module, ResetCause
from tests.devnode_check import umockdev_missing

ROBOT_EMU = [sys.executable, "-m", "emulator.cli"]
REPO = Path(__file__).resolve().parents[3]

MODULE_ADDR = 0x10
REG_ADDR = 0x48
BLOCK_REG = 0x20  # the register device answers an SMBus block read here
BLOCK = bytes([0xB0, 0xB1, 0xB2, 0xB3])


class ProtoModule(FirmwareModel):
    """A motor-shaped module whose module-specific commands answer zeros."""

    MODULE = Module.MOTOR
    BOOT_TIME_S = 0.050
    FW_VERSION = (2, 7)

    def __getattr__(self, name: str):
        if not name.startswith("cmd_"):
            raise AttributeError(name)
        cmd = protocol.BY_NAME[name[4:].upper()]

        def handler(**fields):
            return {f.name: ([0] * f.count if f.is_array else 0) for f in cmd.response}

        return handler


class RegisterDevice(I2CDevice):
    """A plain register chip: first written byte is the register pointer, auto-increment."""

    def __init__(self) -> None:
        self.regs = bytearray(range(256))
        self.regs[BLOCK_REG] = len(BLOCK)
        self.regs[BLOCK_REG + 1 : BLOCK_REG + 1 + len(BLOCK)] = BLOCK
        self.ptr = 0

    def i2c_write(self, data: bytes) -> None:
        self.ptr = data[0]
        for b in data[1:]:
            self.regs[self.ptr] = b
            self.ptr = (self.ptr + 1) & 0xFF

    def i2c_read(self, length: int) -> bytes:
        out = bytearray()
        for _ in range(length):
            out.append(self.regs[self.ptr])
            self.ptr = (self.ptr + 1) & 0xFF
        return bytes(out)


class Recorder(BusTap):
    def __init__(self) -> None:
        self.records: list[MessageRecord] = []

    def on_message(self, bus: I2CBus, record: MessageRecord) -> None:
        self.records.append(record)

    def wire(self) -> list[tuple[int, bool, bytes, bool]]:
        return [(r.addr, r.read, r.data, r.acked) for r in self.records]


def make_rig() -> tuple[VirtualClock, I2CBus, ProtoModule, RegisterDevice, Recorder]:
    clock = VirtualClock()
    bus = I2CBus(clock)
    mod = ProtoModule(clock)
    reg = RegisterDevice()
    bus.attach(MODULE_ADDR, mod.slave)
    bus.attach(REG_ADDR, reg)
    mod.power_on(ResetCause.POWER_ON)
    clock.sleep(0.06)
    rec = Recorder()
    bus.add_tap(rec)
    return clock, bus, mod, reg, rec


@pytest.fixture
def rig() -> tuple[VirtualClock, I2CBus, ProtoModule, RegisterDevice, Recorder]:
    return make_rig()


UMOCKDEV_MISSING = umockdev_missing()
needs_umockdev = pytest.mark.skipif(UMOCKDEV_MISSING is not None, reason=UMOCKDEV_MISSING or "")


def needs_binary(name: str) -> pytest.MarkDecorator:
    return pytest.mark.skipif(shutil.which(name) is None, reason=f"{name} not installed (.ci/run installs it)")


@pytest.fixture
def served(rig) -> Iterator:
    """The rig served as /dev/i2c-1 (umockdev); yields (ServedRobot, rig)."""
    if UMOCKDEV_MISSING:
        pytest.skip(UMOCKDEV_MISSING)
    from emulator.devnode.robot import ServedRobot

    clock, bus, *_ = rig
    robot = ServedRobot(bus, clock)
    with robot:
        yield robot, rig


@contextlib.contextmanager
def serving(tmp_path: Path, *args: str) -> Iterator[tuple[dict[str, str], Path]]:
    """``robot-emu serve ARGS`` for the block: yields the client environment (os.environ
    with the variables serve prints once it serves) and the file that holds its stderr.
    Waits for those printed lines, not for a time; SIGTERM at the end, which must exit 0."""
    stderr_path = tmp_path / "serve.stderr"
    with open(stderr_path, "w") as stderr:
        server = subprocess.Popen([*ROBOT_EMU, "serve", *args], stdout=subprocess.PIPE,
                                  stderr=stderr, text=True, cwd=REPO)
    assert server.stdout is not None
    try:
        printed = [server.stdout.readline() for _ in range(3)]  # blocks until serve prints
        assert all(line.startswith("export ") for line in printed), (
            f"serve printed {printed!r} instead of its environment; its stderr:\n"
            f"{stderr_path.read_text()}")
        env = dict(os.environ)
        for line in printed:
            key, _, value = line.removeprefix("export ").partition("=")
            env[key] = shlex.split(value)[0]
        yield env, stderr_path
    finally:
        server.send_signal(signal.SIGTERM)
        server.communicate()  # pytest-timeout guards a server that does not end
    assert server.returncode == 0, f"serve exited {server.returncode}; its stderr:\n{stderr_path.read_text()}"
