"""The sensor module's internal I2C bus, and the firmware's driver of it (hardware.md section 4).

The internal bus does not move the virtual clock (firmware work runs inside
clock events); the driver accounts its wire time instead: each transaction
starts when the bus is free, so ``free_ns`` is when the last one is over and
the firmware's tasks schedule their next step from it (docs/sensors.md).
"""

from __future__ import annotations

from emulator.bus import I2CBus, I2CDevice, I2CMessage
from emulator.clock import VirtualClock


class InternalBus(I2CBus):
    """The module's internal bus: an ``I2CBus`` whose firmware learns of a NACK as a return
    value (it counts the error and goes on), and which knows when its devices changed."""

    def __init__(self, clock: VirtualClock | None = None, bitrate_hz: int = 100_000, *,
                 advance_clock: bool = True, name: str = "i2c") -> None:
        super().__init__(clock, bitrate_hz, advance_clock=advance_clock, name=name)
        self.generation = 0  # moves on at every attach/detach: who is where may have changed

    def attach(self, addr: int, device: I2CDevice) -> None:
        super().attach(addr, device)
        self.generation += 1

    def detach(self, addr: int) -> None:
        super().detach(addr)
        self.generation += 1

    def transfer_own(self, msgs: list[I2CMessage]) -> list[bytes] | None:
        """``transfer`` of messages the firmware built itself (7-bit addresses, short
        lengths by construction, so unchecked); None where ``transfer`` raises the NACK."""
        if not msgs:
            return []
        self.transactions += 1
        return self._run(msgs)

    def account_transaction(self, wire_ns: int) -> None:
        """Count a transaction the firmware ran on the chips directly (demand-driven reads:
        emulator/firmware/sensor_module.py); ``wire_ns``: its ``transaction_time_ns``, which
        the caller keeps for the messages it repeats."""
        self.transactions += 1
        self.wire_time_ns += wire_ns


class BusMaster:
    """The MCU's I2C master driver: transactions, NACK handling, wire-time and error accounting.

    State of the running firmware: a new one at every boot.
    """

    def __init__(self, bus: InternalBus, clock: VirtualClock) -> None:
        self.bus = bus
        self.clock = clock
        self.errors = 0  # INTERNAL_BUS_ERROR since boot: NACKs and corrupt reads
        self.free_ns = 0  # when the last transaction's wire time is over
        self._read_msgs: dict[tuple[int, int, int], list[I2CMessage]] = {}

    def transfer(self, msgs: list[I2CMessage], count_error: bool = True) -> list[bytes] | None:
        """One transaction on the internal bus, its wire time accounted; None on NACK."""
        bus = self.bus
        w0 = bus.wire_time_ns
        try:
            res = bus.transfer_own(msgs)
        except OSError:  # a device's own error (a block read's bad count): as a NACK
            res = None
        if res is None and count_error:
            self.errors += 1
        self.free_ns = max(self.free_ns, self.clock.now_ns()) + bus.wire_time_ns - w0
        return res

    def read(self, addr: int, reg: int, n: int, count_error: bool = True) -> bytes | None:
        # the messages of a register read, built once per (address, register, length): the
        # tasks repeat the same few reads (the bus does not modify messages)
        key = (addr, reg, n)
        msgs = self._read_msgs.get(key)
        if msgs is None:
            msgs = [I2CMessage(addr, False, bytes((reg,)), 1), I2CMessage(addr, True, b"", n)]
            self._read_msgs[key] = msgs
        res = self.transfer(msgs, count_error)
        return None if res is None else res[0]

    def write(self, addr: int, data: bytes, count_error: bool = True) -> bool:
        return self.transfer([I2CMessage(addr, False, data, len(data))], count_error) is not None

    def probe(self, addr: int, count_error: bool = True) -> bool:
        """``write(addr, b"", count_error)``: whether anybody acknowledges ``addr``."""
        return self.write(addr, b"", count_error)
