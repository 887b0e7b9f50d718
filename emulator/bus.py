"""Virtual I2C bus with Linux ``i2c_rdwr`` semantics and wire-time accounting.

A transaction is a list of messages. Between two messages the Raspberry Pi's BCM2835
issues a repeated START only when a 1-byte write is followed by a read; otherwise STOP
and a new START (hardware.md section 4). Devices see that sequence as
address/write/read/stop calls. Wire time per message (7-bit addressing, no clock
stretching): START 1 bit, address + ACK 9 bits, each data byte + ACK 9 bits, STOP 1 bit:
the rule is written once (``repeated_start``, ``message_bits``). A bus with a clock
advances it phase by phase, so a device sees the instant of its address byte's ACK and
firmware events run in between.

Every transaction runs through one loop, ``I2CBus._run``, which builds one record per
message when anything listens and hands it to the three kinds of listener: taps
(``BusTap``: see and may alter each message as it happens: fault injection), observers
(``BusObserver``: each finished transaction) and wire logs (``emulator.wire.WireLog``:
each message as three plain values, for a capture and a recording, without a record
object).
"""

from __future__ import annotations

import errno
import os
from collections.abc import Callable, Sequence
from typing import Any, Final, NamedTuple

from mypy_extensions import mypyc_attr

from emulator.clock import NS_PER_S, VirtualClock
from emulator.wire import WireLog, WireRecord

# i2c-dev limits (linux/i2c-dev.h, drivers/i2c/i2c-dev.c)
I2C_RDWR_IOCTL_MAX_MSGS: Final = 42
I2C_MSG_MAX_LEN: Final = 8192

BITS_START: Final = 1
BITS_BYTE: Final = 9  # 8 data bits + ACK
BITS_STOP: Final = 1
BITS_ADDRESS: Final = BITS_START + BITS_BYTE  # the phase every message begins with

BUS_SPEEDS_HZ = (100_000, 400_000)


def nack_error() -> OSError:
    return OSError(errno.EREMOTEIO, os.strerror(errno.EREMOTEIO))


@mypyc_attr(allow_interpreted_subclasses=True)  # users attach their own devices
class I2CDevice:
    """Base of everything that answers on a bus. Override what the device does.

    ``i2c_read`` may be called more than once within one read message (an SMBus
    block read fetches its count first); the bytes simply continue.
    """

    def i2c_address(self, read: bool) -> bool:
        """The address byte matched this device; return True to acknowledge it."""
        return True

    def i2c_write(self, data: bytes) -> None:
        """Bytes the master wrote in one message (after an acknowledged address); never
        empty: a write without data is an address probe, which calls ``i2c_address`` and
        ``i2c_stop`` only."""

    def i2c_read(self, length: int) -> bytes:
        """Return exactly ``length`` bytes for the master to read."""
        return b"\xff" * length

    def i2c_stop(self) -> None:
        """STOP condition, or the end of this device's part of a transaction."""


class I2CMessage:
    """One message of a transaction: a write of ``data`` or a read of ``length`` bytes.

    A plain class: a compiled dataclass runs an interpreted ``__init__``, and every host
    request and chip read makes one or two of these."""

    __slots__ = ("addr", "read", "data", "length", "recv_len")

    def __init__(self, addr: int, read: bool, data: bytes = b"", length: int = 0,
                 recv_len: bool = False) -> None:
        self.addr = addr
        self.read = read
        self.data = data
        self.length = length
        self.recv_len = recv_len  # SMBus block read: the first byte read gives the count

    def _fields(self) -> tuple[int, bool, bytes, int, bool]:
        return self.addr, self.read, self.data, self.length, self.recv_len

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, I2CMessage):
            return NotImplemented
        return self._fields() == other._fields()

    def __repr__(self) -> str:
        return (f"I2CMessage(addr={self.addr!r}, read={self.read!r}, data={self.data!r}, "
                f"length={self.length!r}, recv_len={self.recv_len!r})")

    @classmethod
    def write_msg(cls, addr: int, data: bytes) -> I2CMessage:
        return cls(addr, False, bytes(data), len(data))

    @classmethod
    def read_msg(cls, addr: int, length: int) -> I2CMessage:
        return cls(addr, True, b"", length)


# -- the wire-time rule ---------------------------------------------------------------
def repeated_start(msgs: list[I2CMessage], i: int) -> bool:
    """Whether message ``i`` ends in a repeated START, not a STOP: a 1-byte write, then a read."""
    m = msgs[i]
    return i + 1 < len(msgs) and not m.read and m.length == 1 and msgs[i + 1].read


def message_bits(nbytes: int, repeated: bool) -> int:
    """Bits of one acknowledged message of ``nbytes`` data bytes; a NACK: ``(0, False)``."""
    return BITS_ADDRESS + BITS_BYTE * nbytes + (0 if repeated else BITS_STOP)


def transaction_bits(msgs: list[I2CMessage]) -> int:
    """Bits of ``msgs`` when every address is acknowledged and every read gets its length."""
    return sum(message_bits(m.length if m.read else len(m.data), repeated_start(msgs, i))
               for i, m in enumerate(msgs))


# -- the record of a message, and who gets it --------------------------------------------
class MessageRecord(NamedTuple):
    """What happened on the wire for one message, as a tap, an observer or a capture sees it."""

    start_ns: int
    end_ns: int
    addr: int
    read: bool
    data: bytes  # bytes written by the master, or read by it
    acked: bool
    repeated_start: bool


_NOBODY: Final[list[WireRecord]] = []  # the records of a transaction nobody gets (never filled)

# the named tuple's own __new__ is Python code (collections' generated lambda), run even
# in the compiled build: twice as long as the C of tuple.__new__, once per observed message
_tuple_new: Final[Callable[..., Any]] = tuple.__new__


def as_message_record(w: WireRecord) -> MessageRecord:
    """``MessageRecord(*w)``, built in C (tests/emulator/recording/test_feed.py: equal)."""
    rec: MessageRecord = _tuple_new(MessageRecord, w)
    return rec


@mypyc_attr(allow_interpreted_subclasses=True)  # captures, recordings and users tap the bus
class BusTap:
    """Observer/filter of bus traffic. Every method has a pass-through default."""

    def on_address(self, bus: I2CBus, addr: int, read: bool, acked: bool) -> bool:
        return acked

    def on_write(self, bus: I2CBus, addr: int, data: bytes) -> bytes:
        return data

    def on_read(self, bus: I2CBus, addr: int, data: bytes) -> bytes:
        return data

    def on_message(self, bus: I2CBus, record: MessageRecord) -> None:
        pass


@mypyc_attr(allow_interpreted_subclasses=True)  # the recording and users observe the bus
class BusObserver:
    """Watcher of bus traffic: ``on_transaction`` once per finished transaction, its records
    as on the wire (after every tap) up to and including a NACKed message. A transaction a
    device aborts with an exception (not a NACK) is not observed."""

    def on_transaction(self, bus: I2CBus, records: list[MessageRecord]) -> None:
        pass


class I2CBus:
    """One I2C bus segment: devices by 7-bit address, master transactions, taps."""

    def __init__(
        self,
        clock: VirtualClock | None = None,
        bitrate_hz: int = 100_000,
        *,
        advance_clock: bool = True,
        name: str = "i2c",
    ) -> None:
        if bitrate_hz <= 0:
            raise ValueError(f"bus bitrate must be positive, got {bitrate_hz!r} Hz")
        self.clock = clock
        self.name = name
        self.advance_clock = advance_clock and clock is not None
        self.bitrate_hz = bitrate_hz
        self._devices: dict[int, I2CDevice] = {}
        self.taps: list[BusTap] = []
        self.observers: list[BusObserver] = []
        self.wire_logs: list[WireLog] = []
        # wire time spent on this bus: the sensor module's firmware paces itself by it
        self.wire_time_ns = 0
        self.transactions = 0

    # -- configuration ---------------------------------------------------------
    @property
    def bitrate_hz(self) -> int:
        return self._bitrate_hz

    @bitrate_hz.setter
    def bitrate_hz(self, value: int) -> None:
        self._bitrate_hz = value
        self._bit_ns = NS_PER_S // value

    @property
    def bit_time_ns(self) -> int:
        return self._bit_ns

    def attach(self, addr: int, device: I2CDevice) -> None:
        _check_addr(addr)
        if addr in self._devices:
            raise ValueError(f"{self.name}: address 0x{addr:02X} already taken")
        self._devices[addr] = device

    def detach(self, addr: int) -> None:
        self._devices.pop(addr, None)

    def device(self, addr: int) -> I2CDevice | None:
        return self._devices.get(addr)

    @property
    def addresses(self) -> list[int]:
        return sorted(self._devices)

    def add_tap(self, tap: BusTap) -> BusTap:
        self.taps.append(tap)
        return tap

    def remove_tap(self, tap: BusTap) -> None:
        self.taps.remove(tap)

    def add_observer(self, observer: BusObserver) -> BusObserver:
        self.observers.append(observer)
        return observer

    def remove_observer(self, observer: BusObserver) -> None:
        self.observers.remove(observer)

    def add_wire_log(self, log: WireLog) -> WireLog:
        self.wire_logs.append(log)
        return log

    def remove_wire_log(self, log: WireLog) -> None:
        self.wire_logs.remove(log)

    @property
    def observed(self) -> bool:
        """Whether anything records this bus's transactions (observers or wire logs)."""
        return bool(self.observers) or bool(self.wire_logs)

    # -- timing ----------------------------------------------------------------
    def message_time_ns(self, nbytes: int) -> int:
        """Wire time of one message with its own START and STOP."""
        return message_bits(nbytes, False) * self._bit_ns

    def transaction_time_ns(self, msgs: list[I2CMessage]) -> int:
        """The wire time ``transfer`` accounts for ``msgs`` when every address is acknowledged."""
        return transaction_bits(msgs) * self._bit_ns

    def _now_ns(self) -> int:
        """The bus's time: its clock (moved by it or not), or its own wire time without one."""
        return self.clock.now_ns() if self.clock is not None else self.wire_time_ns

    # -- transactions ----------------------------------------------------------
    def transfer(self, msgs: Sequence[I2CMessage]) -> list[bytes]:
        """One combined transaction: the bytes of each read message, in order. A NACK aborts
        it with STOP and raises ``OSError(EREMOTEIO)``, as i2c-bcm2835 does; messages before
        it have reached their devices."""
        return self.transfer_list(msgs if isinstance(msgs, list) else list(msgs))

    def transfer_list(self, msgs: list[I2CMessage]) -> list[bytes]:
        """``transfer`` of a list (the facade's and the firmware's form)."""
        n = len(msgs)
        if n == 0:
            return []
        if n > I2C_RDWR_IOCTL_MAX_MSGS:
            raise OSError(errno.EINVAL, f"{n} messages in one transaction (at most 42)")
        for m in msgs:
            _check_addr(m.addr)
            if m.length > I2C_MSG_MAX_LEN:
                raise OSError(errno.EINVAL, f"message of {m.length} bytes (at most 8192)")
        self.transactions += 1
        results = self._run(msgs)
        if results is None:
            raise nack_error()
        return results

    def _run(self, msgs: list[I2CMessage]) -> list[bytes] | None:
        """One transaction of checked messages: the bytes of each read, or None when an
        address got no ACK (the transaction then ended with STOP at that message)."""
        taps = self.taps
        logs = self.wire_logs
        named = bool(taps) or bool(self.observers)  # does anybody get MessageRecords
        keep = named or bool(logs)  # does anybody get the messages
        records: list[WireRecord] = [] if named else _NOBODY  # appended to only when named
        # the clock moves phase by phase (address + ACK, data, STOP), so that every device
        # call sees its instant and due events run in between; the wire time is added as
        # each message ends, by the rule ``transaction_time_ns`` states (``message_bits``)
        clock = self.clock if self.advance_clock else None
        bit_ns = self._bit_ns
        devices = self._devices
        results: list[bytes] = []
        active: I2CDevice | None = None
        repeated = False
        for i in range(len(msgs)):
            m = msgs[i]
            read = m.read
            rep_start = repeated
            t_ns = self._now_ns() if keep else 0  # a record's times: the bus's own clock
            if clock is not None:
                clock.advance_ns(BITS_ADDRESS * bit_ns)
            dev = devices.get(m.addr)
            if repeated and active is not None and active is not dev:
                active.i2c_stop()  # the old device lost the bus to another address
                active = None
            acked = dev is not None and dev.i2c_address(read)
            for tap in taps:
                acked = tap.on_address(self, m.addr, read, acked)
            if not acked or dev is None:
                if active is not None:
                    active.i2c_stop()
                if clock is not None:
                    clock.advance_ns(BITS_STOP * bit_ns)
                self.wire_time_ns += message_bits(0, False) * bit_ns
                if keep:
                    end_ns = self._now_ns()
                    if named:
                        self._keep(records, (t_ns, end_ns, m.addr, read, b"", False, rep_start))
                        self._notify(records)
                    for log in logs:
                        log.message(i == 0, t_ns, end_ns, m.addr, read, b"", False, rep_start)
                return None
            active = dev
            if read:
                if m.recv_len:
                    data = self._read_counted(dev, m.addr, clock)
                else:
                    data = dev.i2c_read(m.length) if m.length else b""
                for tap in taps:
                    data = tap.on_read(self, m.addr, data)
            else:
                data = m.data
                for tap in taps:
                    data = tap.on_write(self, m.addr, data)
            nbytes = len(data)
            if nbytes and clock is not None:  # a quick write (address probe) has no data phase
                clock.advance_ns(BITS_BYTE * nbytes * bit_ns)
            if read:
                results.append(data)
            elif nbytes:
                dev.i2c_write(data)
            repeated = not read and repeated_start(msgs, i)  # (a read never ends in one)
            if not repeated:
                if clock is not None:
                    clock.advance_ns(BITS_STOP * bit_ns)
                dev.i2c_stop()
                active = None
            self.wire_time_ns += message_bits(nbytes, repeated) * bit_ns
            if keep:
                end_ns = self._now_ns()
                if named:
                    self._keep(records, (t_ns, end_ns, m.addr, read, data, True, rep_start))
                for log in logs:
                    log.message(i == 0, t_ns, end_ns, m.addr, read, data, True, rep_start)
        if named:
            self._notify(records)
        return results

    def _keep(self, records: list[WireRecord], w: WireRecord) -> None:
        """A message's record, once it ended: to the taps now, to the others at the end."""
        records.append(w)
        if self.taps:
            rec = as_message_record(w)
            for tap in self.taps:
                tap.on_message(self, rec)

    def _notify(self, records: list[WireRecord]) -> None:
        """A finished transaction's records, to the observers."""
        if self.observers:
            named = [as_message_record(w) for w in records]
            for observer in self.observers:
                observer.on_transaction(self, named)

    def _read_counted(self, dev: I2CDevice, addr: int, clock: VirtualClock | None) -> bytes:
        first = dev.i2c_read(1)
        count = first[0]
        if not 1 <= count <= 32:
            dev.i2c_stop()
            if clock is not None:
                clock.advance_ns((BITS_BYTE + BITS_STOP) * self._bit_ns)
            self.wire_time_ns += message_bits(1, False) * self._bit_ns
            raise OSError(errno.EPROTO, f"SMBus block count {count} from 0x{addr:02X} not in 1..32")
        return first + dev.i2c_read(count)

    def write(self, addr: int, data: bytes) -> None:
        self.transfer([I2CMessage(addr, False, bytes(data), len(data))])

    def read(self, addr: int, length: int) -> bytes:
        return self.transfer([I2CMessage(addr, True, b"", length)])[0]

    def write_read(self, addr: int, data: bytes, length: int) -> bytes:
        return self.transfer(
            [I2CMessage(addr, False, bytes(data), len(data)), I2CMessage(addr, True, b"", length)]
        )[0]


def _check_addr(addr: int) -> None:
    if not 0 <= addr <= 0x7F:
        raise OSError(errno.EINVAL, f"I2C address 0x{addr:X} is not a 7-bit address")
