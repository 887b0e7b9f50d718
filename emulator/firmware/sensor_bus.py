"""The sensor module's internal I2C bus, and the firmware's driver of it (hardware.md section 4).

The internal bus does not move the virtual clock (firmware work runs inside
clock events); the driver accounts its wire time instead: each transaction
starts when the bus is free, so ``free_ns`` is when the last one is over and
the firmware's tasks schedule their next step from it (docs/sensors.md).
"""

from __future__ import annotations

from emulator.bus import BITS_BYTE, BITS_START, BITS_STOP, I2CBus, I2CDevice, I2CMessage
from emulator.clock import VirtualClock


class InternalBus(I2CBus):
    """The module's internal bus: an ``I2CBus`` that accounts wire time without moving the clock.

    With no taps attached (no capture, no fault injection on this bus) the
    firmware's transactions take ``I2CBus``'s untapped fast path, which is where
    the module's six chip reads every 10 ms go.
    """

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

    def transfer_own(self, msgs: list[I2CMessage]) -> list[bytes]:
        """``transfer`` for messages the firmware built itself: with no taps it skips the
        per-message argument checks (7-bit addresses, short lengths, no block reads by
        construction), which cost about as much as a chip read on the IMU task's twelve."""
        if self.taps or not msgs:
            return self.transfer(msgs)
        self.transactions += 1
        return self._transfer_untapped(msgs)

    def quick_write(self, addr: int) -> bool:
        """``transfer`` of one address-only write to ``addr`` (an SMBus quick write, the probe
        of an address), False where that raises the NACK: the same device calls, wire time
        and counts, without building and catching an exception (the proximity sweep probes
        an address nobody may answer at the start of every sweep)."""
        if self.taps or self.observed or self.advance_clock:
            try:
                self.transfer([I2CMessage(addr, False, b"", 0)])
            except OSError:
                return False
            return True
        self.transactions += 1
        try:
            dev = self.device(addr)
            if dev is None or not dev.i2c_address(False):
                return False
            dev.i2c_stop()
            return True
        finally:
            # START + address + ACK bit, then STOP, acknowledged or not (``_transfer_untapped``)
            self.wire_time_ns += (BITS_START + BITS_BYTE + BITS_STOP) * self.bit_time_ns

    def wire_time_of(self, msgs: list[I2CMessage]) -> int:
        """The wire time ``transfer`` accounts for ``msgs`` when every address is acknowledged
        (a write of one byte followed by a read is a repeated START, no STOP between)."""
        bit_ns = self.bit_time_ns
        wire = 0
        last = len(msgs) - 1
        for i, m in enumerate(msgs):
            wire += (BITS_START + BITS_BYTE + BITS_BYTE * m.length) * bit_ns
            if not (i != last and not m.read and m.length == 1 and msgs[i + 1].read):
                wire += BITS_STOP * bit_ns
        return wire

    def account_transaction(self, wire_ns: int) -> None:
        """Count a transaction the firmware ran on the chips directly (demand-driven reads:
        emulator/firmware/sensor_module.py) with the wire time it takes on this bus."""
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
            return bus.transfer_own(msgs)
        except OSError:
            if count_error:
                self.errors += 1
            return None
        finally:
            self.free_ns = max(self.free_ns, self.clock.now_ns()) + bus.wire_time_ns - w0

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
        bus = self.bus
        w0 = bus.wire_time_ns
        acked = bus.quick_write(addr)
        if not acked and count_error:
            self.errors += 1
        self.free_ns = max(self.free_ns, self.clock.now_ns()) + bus.wire_time_ns - w0
        return acked
