"""Bus observers: the finished transaction once, the same records a tap sees, on the fast path."""

import pytest

from emulator.bus import BusObserver, BusTap, I2CBus, I2CDevice, I2CMessage, MessageRecord, WireLog
from emulator.clock import VirtualClock
from emulator.wire import encode, encode_record
from tests.emulator.test_bus import FAST_PATH_CASES, _TimedRecorder


class _Taps(BusTap):
    def __init__(self):
        self.records = []

    def on_message(self, bus, record):
        self.records.append(record)


class _Watch(BusObserver):
    def __init__(self):
        self.transactions = []

    def on_transaction(self, bus, records):
        self.transactions.append(list(records))


CASES = [*FAST_PATH_CASES,
         [I2CMessage.read_msg(0x20, 2), I2CMessage.write_msg(0x20, b"\x07"), I2CMessage.read_msg(0x20, 1),
          I2CMessage.write_msg(0x21, b"\x01\x02\x03")],                       # four, mixed
         [I2CMessage.write_msg(0x22, b"")]]                                    # a probe NACKed


def _bus(log, advance_clock, msgs, clock=True):
    clk = VirtualClock() if clock else None
    bus = I2CBus(clk, 100_000, advance_clock=advance_clock)
    c = clk or VirtualClock()
    bus.attach(0x20, _TimedRecorder(log, "a", c))
    refuse = len(msgs) == 2 and msgs[1].addr == 0x21 and msgs[1].read
    bus.attach(0x21, _TimedRecorder(log, "b", c, ack_read=not refuse))
    if clk is not None:
        clk.advance_ns(5_000)
    return bus


def _run(bus, msgs):
    for _ in range(2):  # twice: the second starts where the first left the clock
        try:
            bus.transfer(msgs)
        except OSError:
            pass


@pytest.mark.parametrize("clock", [True, False])
@pytest.mark.parametrize("advance_clock", [True, False])
@pytest.mark.parametrize("msgs", CASES)
def test_an_observer_sees_what_a_tap_sees_and_the_run_is_the_same(msgs, advance_clock, clock):
    """An observer on the fast path gets the records a tap gets on the general path (times,
    data, ACKs, repeated STARTs), one call per transaction, and devices see the same run."""
    tap_log, obs_log = [], []
    tapped = _bus(tap_log, advance_clock, msgs, clock)
    tap = tapped.add_tap(_Taps())
    observed = _bus(obs_log, advance_clock, msgs, clock)
    watch = observed.add_observer(_Watch())
    _run(tapped, msgs)
    _run(observed, msgs)
    assert obs_log == tap_log
    assert observed.wire_time_ns == tapped.wire_time_ns
    assert len(watch.transactions) == 2
    assert [r for t in watch.transactions for r in t] == tap.records
    for records in watch.transactions:  # a NACK ends the transaction
        assert all(r.acked for r in records[:-1])


@pytest.mark.parametrize("msgs", CASES)
def test_an_observer_beside_a_tap_gets_the_records_as_the_taps_left_them(msgs):
    log = []
    bus = _bus(log, True, msgs)

    class Corrupt(_Taps):
        def on_read(self, bus, addr, data):
            return bytes(b ^ 0xFF for b in data)

        def on_write(self, bus, addr, data):
            return data + b"\x00"

    tap = bus.add_tap(Corrupt())
    watch = bus.add_observer(_Watch())
    _run(bus, msgs)
    assert [r for t in watch.transactions for r in t] == tap.records
    bus.remove_observer(watch)
    _run(bus, msgs)
    assert len(watch.transactions) == 2


def test_an_smbus_block_read_is_observed_too():
    """A counted read takes the general path even without taps; the observer still sees it."""
    clock = VirtualClock()
    bus = I2CBus(clock)

    class Block(_TimedRecorder):
        def i2c_read(self, length):
            return b"\x02" if length == 1 else b"\x10\x11"[:length]

    bus.attach(0x20, Block([], "a", clock))
    watch = bus.add_observer(_Watch())
    out = bus.transfer([I2CMessage.write_msg(0x20, b"\x01"),
                        I2CMessage(0x20, True, b"", 3, recv_len=True)])
    assert out == [b"\x02\x10\x11"]
    (records,) = watch.transactions
    assert [(r.read, r.data, r.repeated_start) for r in records] == [
        (False, b"\x01", False), (True, b"\x02\x10\x11", True)]
    assert records[0].end_ns == records[1].start_ns and records[1].end_ns == clock.now_ns()


def _logged(bus, limit=0):
    """A wire log on ``bus`` and the times its ``before`` was called with (``limit`` 0:
    before every transaction)."""
    befores = []
    log = bus.add_wire_log(WireLog(before=befores.append, limit=limit))
    return log, befores


@pytest.mark.parametrize("clock", [True, False])
@pytest.mark.parametrize("advance_clock", [True, False])
@pytest.mark.parametrize("msgs", CASES)
def test_a_wire_log_keeps_what_an_observer_sees_as_plain_tuples(msgs, advance_clock, clock):
    """On the fast path: the observer's records, field for field, and ``before`` once per
    transaction with its first message's end; the devices see the same run."""
    obs_log, wire_log = [], []
    observed = _bus(obs_log, advance_clock, msgs, clock)
    watch = observed.add_observer(_Watch())
    logged = _bus(wire_log, advance_clock, msgs, clock)
    log, befores = _logged(logged)
    _run(observed, msgs)
    _run(logged, msgs)
    assert wire_log == obs_log and logged.wire_time_ns == observed.wire_time_ns
    records = log.records()
    assert all(type(w) is tuple for w in records)
    assert [MessageRecord(*w) for w in records] == [r for t in watch.transactions for r in t]
    assert encode(log.take()) == b"".join(encode_record(w) for w in records)
    assert befores == [t[0].end_ns for t in watch.transactions]
    assert len(log) == 0 and log.records() == []


@pytest.mark.parametrize("msgs", CASES)
def test_a_wire_log_beside_a_tap_and_an_observer_gets_the_same_records(msgs):
    """On the general path (a tap that alters the data), beside an observer."""
    bus = _bus([], True, msgs)

    class Corrupt(_Taps):
        def on_read(self, bus, addr, data):
            return bytes(b ^ 0xFF for b in data)

    tap = bus.add_tap(Corrupt())
    watch = bus.add_observer(_Watch())
    log, befores = _logged(bus)
    _run(bus, msgs)
    assert [MessageRecord(*w) for w in log.records()] == tap.records
    assert [r for t in watch.transactions for r in t] == tap.records
    assert len(befores) == 2
    log.take()
    bus.remove_wire_log(log)
    _run(bus, msgs)
    assert log.records() == [] and len(befores) == 2
    bus.remove_observer(watch)
    assert not bus.observed


@pytest.mark.parametrize("msgs", CASES)
def test_a_wire_log_calls_before_when_due_or_full(msgs):
    """``before`` runs at a transaction's first message only when asked for (``due``) or
    when the log holds ``limit`` messages; the messages are logged all the same."""
    bus = _bus([], True, msgs)
    log, befores = _logged(bus, limit=1 << 40)
    _run(bus, msgs)
    assert befores == [] and len(log) > 0
    log.due = True
    _run(bus, msgs)
    assert len(befores) == 1 and not log.due
    _run(bus, msgs)
    assert len(befores) == 1
    log.limit = len(log)
    _run(bus, msgs)
    assert len(befores) == 3  # both transactions: the log holds more than the limit


def test_a_wire_log_keeps_the_messages_before_a_device_aborts_and_an_observer_none():
    """A device that raises mid-transaction: what ended before is on the wire log (the
    capture shows it), the observer's transaction never finished."""
    bus = I2CBus(VirtualClock())

    class Broken(I2CDevice):
        def i2c_read(self, length):
            raise RuntimeError("the device model broke")

    bus.attach(0x20, Broken())
    watch = bus.add_observer(_Watch())
    log = bus.add_wire_log(WireLog())
    with pytest.raises(RuntimeError, match="broke"):
        bus.transfer([I2CMessage.write_msg(0x20, b"\x07"), I2CMessage.read_msg(0x20, 2)])
    assert [(r[2], r[3], r[4]) for r in log.records()] == [(0x20, False, b"\x07")]
    assert watch.transactions == []
