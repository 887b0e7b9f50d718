import errno

import pytest

from emulator.bus import BusTap, I2CBus, I2CDevice, I2CMessage
from emulator.clock import VirtualClock


class Recorder(I2CDevice):
    """Logs every bus event it sees, answers reads with a counter."""

    def __init__(self, clock=None):
        self.events = []
        self.clock = clock
        self.next_byte = 0

    def i2c_address(self, read):
        self.events.append(("addr", read) + ((self.clock.now_ns(),) if self.clock else ()))
        return True

    def i2c_write(self, data):
        self.events.append(("write", bytes(data)))

    def i2c_read(self, length):
        out = bytes((self.next_byte + i) & 0xFF for i in range(length))
        self.next_byte += length
        self.events.append(("read", length))
        return out

    def i2c_stop(self):
        self.events.append(("stop",))


def make_bus(bitrate_hz=100_000):
    clock = VirtualClock()
    bus = I2CBus(clock, bitrate_hz)
    dev = Recorder(clock)
    bus.attach(0x10, dev)
    return clock, bus, dev


def test_nack_on_an_empty_address():
    _, bus, _ = make_bus()
    with pytest.raises(OSError) as info:
        bus.write(0x22, b"\x01")
    assert info.value.errno == errno.EREMOTEIO


def test_nack_aborts_the_rest_of_the_transaction():
    _, bus, dev = make_bus()
    with pytest.raises(OSError):
        bus.transfer([I2CMessage.write_msg(0x10, b"\x01\x02"), I2CMessage.read_msg(0x33, 1),
                      I2CMessage.read_msg(0x10, 1)])
    assert dev.events == [("addr", False, 100_000), ("write", b"\x01\x02"), ("stop",)]


@pytest.mark.parametrize(
    "bitrate_hz, bit_ns", [(100_000, 10_000), (400_000, 2_500)]
)
def test_wire_time_of_a_write_read_transaction(bitrate_hz, bit_ns):
    clock, bus, _ = make_bus(bitrate_hz)
    bus.transfer([I2CMessage.write_msg(0x10, b"\x01\x00\x01"), I2CMessage.read_msg(0x10, 9)])
    # write: START + addr + 3 bytes + STOP = 1 + 36 + 1; read: 1 + 9 + 81 + 1
    assert clock.now_ns() == (38 + 92) * bit_ns
    assert bus.message_time_ns(3) == 38 * bit_ns


def test_device_sees_the_address_ack_instant():
    clock, bus, dev = make_bus()
    clock.sleep(0.001)
    bus.transfer([I2CMessage.write_msg(0x10, b"\x01\x00\x01"), I2CMessage.read_msg(0x10, 2)])
    addr_times = [e[2] for e in dev.events if e[0] == "addr"]
    # first address ack after START + address; the read's after write + STOP + START + address
    assert addr_times == [1_000_000 + 100_000, 1_000_000 + 380_000 + 100_000]


def test_repeated_start_only_for_one_byte_write_then_read():
    _, bus, dev = make_bus()
    bus.transfer([I2CMessage.write_msg(0x10, b"\x28"), I2CMessage.read_msg(0x10, 2)])
    assert [e[0] for e in dev.events] == ["addr", "write", "addr", "read", "stop"]
    dev.events.clear()
    bus.transfer([I2CMessage.write_msg(0x10, b"\x28\x00"), I2CMessage.read_msg(0x10, 2)])
    assert [e[0] for e in dev.events] == ["addr", "write", "stop", "addr", "read", "stop"]


def test_zero_length_write_is_a_probe():
    clock, bus, dev = make_bus()
    bus.write(0x10, b"")
    assert [e[0] for e in dev.events] == ["addr", "stop"]
    assert clock.now_ns() == 11 * 10_000


def test_more_than_42_messages_is_einval():
    _, bus, dev = make_bus()
    with pytest.raises(OSError) as info:
        bus.transfer([I2CMessage.read_msg(0x10, 1)] * 43)
    assert info.value.errno == errno.EINVAL
    assert dev.events == []


def test_address_out_of_range_is_einval():
    _, bus, _ = make_bus()
    with pytest.raises(OSError) as info:
        bus.read(0x80, 1)
    assert info.value.errno == errno.EINVAL


def test_taps_record_and_alter_traffic():
    _, bus, dev = make_bus()

    class FlipFirstReadBit(BusTap):
        def __init__(self):
            self.records = []

        def on_read(self, bus, addr, data):
            return bytes([data[0] ^ 0x01]) + data[1:]

        def on_write(self, bus, addr, data):
            return data + b"\xaa"

        def on_message(self, bus, record):
            self.records.append(record)

    tap = bus.add_tap(FlipFirstReadBit())
    out = bus.write_read(0x10, b"\x00\x00", 2)
    assert out == b"\x01\x01"
    assert ("write", b"\x00\x00\xaa") in dev.events
    assert [(r.read, r.data, r.acked) for r in tap.records] == [
        (False, b"\x00\x00\xaa", True), (True, b"\x01\x01", True)
    ]
    assert tap.records[0].end_ns <= tap.records[1].start_ns


def test_tap_can_force_a_nack():
    _, bus, _ = make_bus()

    class Nack(BusTap):
        def on_address(self, bus, addr, read, acked):
            return False

    bus.add_tap(Nack())
    with pytest.raises(OSError):
        bus.read(0x10, 1)


def test_bus_without_clock_advance_accounts_wire_time():
    clock = VirtualClock()
    bus = I2CBus(clock, 100_000, advance_clock=False)
    bus.attach(0x10, Recorder())
    bus.read(0x10, 6)
    assert clock.now_ns() == 0
    assert bus.wire_time_ns == (1 + 9 * 7 + 1) * 10_000


def test_attach_twice_is_an_error():
    _, bus, _ = make_bus()
    with pytest.raises(ValueError, match="0x10"):
        bus.attach(0x10, Recorder())
