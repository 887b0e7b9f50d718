"""The sensor module's internal bus: its fast path and ``transfer_own`` agree with ``I2CBus``."""

from __future__ import annotations

import errno
from typing import Any

import pytest

from emulator.bus import BusTap, I2CBus, I2CDevice, I2CMessage
from emulator.clock import VirtualClock
from emulator.firmware.sensor_bus import BusMaster, InternalBus


class _Recorder(I2CDevice):
    """Logs every bus event; answers reads with a counter."""

    def __init__(self, log: list[tuple[Any, ...]], name: str, ack_read: bool = True) -> None:
        self.log, self.name, self.ack_read, self.n = log, name, ack_read, 0

    def i2c_address(self, read: bool) -> bool:
        self.log.append((self.name, "addr", read))
        return self.ack_read or not read

    def i2c_write(self, data: bytes) -> None:
        self.log.append((self.name, "write", data))

    def i2c_read(self, length: int) -> bytes:
        self.n += 1
        self.log.append((self.name, "read", length))
        return bytes([self.n]) * length

    def i2c_stop(self) -> None:
        self.log.append((self.name, "stop"))


@pytest.mark.parametrize("msgs", [
    [I2CMessage.write_msg(0x20, b"\x01"), I2CMessage.read_msg(0x20, 3)],               # repeated start
    [I2CMessage.write_msg(0x20, b"\x01\x02"), I2CMessage.read_msg(0x20, 2)],           # STOP between
    [I2CMessage.write_msg(0x20, b"\x05"), I2CMessage.read_msg(0x21, 1), I2CMessage.write_msg(0x20, b"")],
    [I2CMessage.write_msg(0x20, b"\x01"), I2CMessage.read_msg(0x22, 1)],               # NACK: no device
    [I2CMessage.write_msg(0x21, b"\x01"), I2CMessage.read_msg(0x21, 1)],               # NACK: read refused
])
def test_internal_bus_fast_path_matches_i2cbus(msgs: list[I2CMessage]) -> None:
    outcomes = []
    for cls in (I2CBus, InternalBus):
        log: list[tuple[Any, ...]] = []
        bus = cls(VirtualClock(), 100_000, advance_clock=False)
        bus.attach(0x20, _Recorder(log, "a"))
        # device b refuses reads in the last case only
        b_reads = not (len(msgs) == 2 and msgs[1].addr == 0x21)
        bus.attach(0x21, _Recorder(log, "b", ack_read=b_reads))
        try:
            result: Any = bus.transfer(msgs)
        except OSError as e:
            result = e.errno
        outcomes.append((result, bus.wire_time_ns, log))
    assert outcomes[0] == outcomes[1]


@pytest.mark.parametrize("msgs", [
    [I2CMessage.write_msg(0x20, b"\x01"), I2CMessage.read_msg(0x20, 3)],               # repeated start
    [I2CMessage.write_msg(0x20, b"\x05"), I2CMessage.read_msg(0x21, 1), I2CMessage.write_msg(0x20, b"")],
    [I2CMessage.write_msg(0x20, b"\x01"), I2CMessage.read_msg(0x22, 1)],               # NACK: no device
    [],
])
def test_internal_bus_transfer_own_matches_transfer(msgs: list[I2CMessage]) -> None:
    """The same run, but a NACK is None where ``transfer`` raises it."""
    outcomes = []
    for own in (False, True):
        log: list[tuple[Any, ...]] = []
        bus = InternalBus(VirtualClock(), 100_000, advance_clock=False)
        bus.attach(0x20, _Recorder(log, "a"))
        bus.attach(0x21, _Recorder(log, "b"))
        try:
            result: Any = bus.transfer_own(msgs) if own else bus.transfer(msgs)
        except OSError as e:
            assert e.errno == errno.EREMOTEIO
            result = None
        outcomes.append((result, bus.wire_time_ns, bus.transactions, log))
    assert outcomes[0] == outcomes[1]


@pytest.mark.parametrize("bitrate_hz", [100_000, 400_000])
@pytest.mark.parametrize("msgs", [
    [I2CMessage.write_msg(0x20, b"\xa7"), I2CMessage.read_msg(0x20, 7),
     I2CMessage.write_msg(0x21, b"\x22"), I2CMessage.read_msg(0x21, 7)],              # the IMU task's
    [I2CMessage.write_msg(0x20, b"\x81"), I2CMessage.write_msg(0x21, b"\x83"),
     I2CMessage.write_msg(0x20, b"\x80"), I2CMessage.read_msg(0x20, 11)],             # a sweep step's
    [I2CMessage.write_msg(0x20, b"\x01\x02"), I2CMessage.read_msg(0x20, 2)],           # STOP between
    [I2CMessage.write_msg(0x20, b"")],                                                 # quick write
])
def test_transaction_time_is_what_a_transfer_accounts(msgs: list[I2CMessage], bitrate_hz: int) -> None:
    """The demand-driven reads account the transaction's wire time without running it."""
    bus = InternalBus(VirtualClock(), bitrate_hz, advance_clock=False)
    bus.attach(0x20, _Recorder([], "a"))
    bus.attach(0x21, _Recorder([], "b"))
    expected = bus.transaction_time_ns(msgs)
    bus.transfer_own(msgs)
    assert bus.wire_time_ns == expected > 0
    bus.account_transaction(expected)
    assert (bus.wire_time_ns, bus.transactions) == (2 * expected, 2)


class _Refuser(_Recorder):
    def i2c_address(self, read: bool) -> bool:
        super().i2c_address(read)
        return False


@pytest.mark.parametrize("tapped", [False, True])
@pytest.mark.parametrize("count_error", [False, True])
def test_master_probe_counts_like_an_empty_write(count_error: bool, tapped: bool) -> None:
    """A probe of an acknowledged, a refused and an empty address, with and without a tap."""
    outcomes = []
    for probe in (False, True):
        clock = VirtualClock()
        bus = InternalBus(clock, 100_000, advance_clock=False)
        log: list[tuple[Any, ...]] = []
        bus.attach(0x20, _Recorder(log, "a"))
        bus.attach(0x21, _Refuser(log, "b"))
        if tapped:
            bus.add_tap(BusTap())
        master = BusMaster(bus, clock)
        clock.advance_ns(1_000_000)
        got = [(master.probe(a, count_error) if probe else master.write(a, b"", count_error))
               for a in (0x20, 0x21, 0x22, 0x20)]
        outcomes.append((got, master.errors, master.free_ns, bus.wire_time_ns, bus.transactions, log))
    assert outcomes[0] == outcomes[1]
    assert outcomes[0][0] == [True, False, False, True]
    assert outcomes[0][1] == (2 if count_error else 0)
