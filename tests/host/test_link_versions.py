"""The link's version handling (protocol-v2.md section 2): discovery by version 1 IDENTIFYs,
the version kept across module reboots, discovery again when every request is BAD_CHECKSUM."""

from __future__ import annotations

import pytest

import protocol
from emulator.bus import BusTap
from emulator.emulator import Emulator
from host.link import ProtocolClient

ADDR = protocol.MOTOR_ADDRESS


def robot(motor: int) -> Emulator:
    emu = Emulator({"motor_controller": {"protocol": motor}}, seed=0)
    emu.clock.sleep(0.3)  # both modules booted
    return emu


@pytest.mark.parametrize("version", [1, 2])
def test_discovery_is_two_agreeing_v1_identifies_then_frames_in_the_modules_version(version):
    emu = robot(version)
    sent: list[bytes] = []
    emu.i2c.add_tap(_Recorder(sent))
    client = ProtocolClient(emu.bus, ADDR, emu.clock)
    assert client.version is None
    client.call("GET_STATUS")
    assert client.version == version and client.stats.discoveries == 1
    # the discovery, in version 1: two answers that agree (only the popcount guards them)
    assert sent[:2] == [protocol.request("IDENTIFY")] * 2
    f = protocol.framing(version, ADDR)
    assert sent[2:] == [protocol.request("GET_STATUS", check=f.request)]
    assert client.stats.calls == client.stats.ok == 1


def test_the_version_survives_a_module_reboot():
    emu = robot(2)
    client = ProtocolClient(emu.bus, ADDR, emu.clock)
    client.call("IDENTIFY")
    client.call("RESET")
    emu.clock.sleep(0.2)
    assert client.call("GET_STATUS")["reset_cause"] == protocol.ResetCause.RESET_COMMAND
    assert client.stats.discoveries == 1 and client.version == 2


def test_a_wrong_version_is_found_again_when_every_request_is_bad_checksum():
    emu = robot(2)
    client = ProtocolClient(emu.bus, ADDR, emu.clock, version=1)  # told wrong (a swapped module)
    st = client.call("GET_STATUS")
    assert client.version == 2
    # its CRC-framed BAD_CHECKSUM answer fails the popcount: re-read until the rules suspect
    # the version, then the v1 IDENTIFYs and the request again in CRC frames
    assert client.stats.rediscoveries == 1 and client.stats.rereads == client.limits.max_rereads
    assert st["rx_errors"] == 1  # the popcount GET_STATUS, rejected unexecuted
    assert client.stats.exhausted == 0 and client.stats.ok == client.stats.calls == 1


class _Recorder(BusTap):
    """A bus tap that keeps the frames written to the motor controller."""

    def __init__(self, out: list[bytes]) -> None:
        self.out = out

    def on_write(self, bus: object, addr: int, data: bytes) -> bytes:
        if addr == ADDR:
            self.out.append(bytes(data))
        return data
