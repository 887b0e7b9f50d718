import errno

import pytest
from smbus2 import i2c_msg

from emulator.bus import I2CBus, I2CDevice
from emulator.clock import VirtualClock
from emulator.smbus import SMBus


class RegisterFile(I2CDevice):
    """256 registers with an auto-incrementing pointer set by the first written byte."""

    def __init__(self):
        self.regs = bytearray(range(256))
        self.ptr = 0
        self.first = True
        self.writes = []

    def i2c_address(self, read):
        self.first = not read
        return True

    def i2c_write(self, data):
        self.writes.append(bytes(data))
        self.ptr = data[0]
        for b in data[1:]:
            self.regs[self.ptr] = b
            self.ptr = (self.ptr + 1) & 0xFF

    def i2c_read(self, length):
        out = bytes(self.regs[(self.ptr + i) & 0xFF] for i in range(length))
        self.ptr = (self.ptr + length) & 0xFF
        return out


@pytest.fixture
def rig():
    bus = I2CBus(VirtualClock())
    dev = RegisterFile()
    bus.attach(0x20, dev)
    return SMBus(bus), dev


def test_byte_data_and_word_data_little_endian(rig):
    smb, dev = rig
    smb.write_byte_data(0x20, 0x10, 0xAB)
    assert smb.read_byte_data(0x20, 0x10) == 0xAB
    smb.write_word_data(0x20, 0x30, 0x1234)
    assert dev.regs[0x30:0x32] == b"\x34\x12"
    assert smb.read_word_data(0x20, 0x30) == 0x1234


def test_receive_and_send_byte(rig):
    smb, dev = rig
    smb.write_byte(0x20, 0x40)
    assert dev.ptr == 0x40
    assert smb.read_byte(0x20) == 0x40


def test_i2c_block_data(rig):
    smb, dev = rig
    smb.write_i2c_block_data(0x20, 0x50, [1, 2, 3])
    assert dev.writes[-1] == b"\x50\x01\x02\x03"
    assert smb.read_i2c_block_data(0x20, 0x50, 3) == [1, 2, 3]


def test_smbus_block_read_uses_the_count_byte(rig):
    smb, dev = rig
    dev.regs[0x60:0x64] = b"\x03\x0a\x0b\x0c"
    assert smb.read_block_data(0x20, 0x60) == [0x0A, 0x0B, 0x0C]
    smb.write_block_data(0x20, 0x70, [9, 8])
    assert dev.writes[-1] == b"\x70\x02\x09\x08"


def test_i2c_rdwr_fills_read_buffers_in_place(rig):
    smb, dev = rig
    w = i2c_msg.write(0x20, [0x05])
    r = i2c_msg.read(0x20, 4)
    smb.i2c_rdwr(w, r)
    assert list(r) == [5, 6, 7, 8]
    assert bytes(r) == b"\x05\x06\x07\x08"


def test_reused_messages_see_their_current_fields_and_buffers(rig):
    """The host reuses its i2c_msg objects; one changed in between is used as it is now."""
    smb, dev = rig
    w = i2c_msg.write(0x20, [0x05])
    r = i2c_msg.read(0x20, 4)
    smb.i2c_rdwr(w, r)
    w.buf = i2c_msg.write(0x20, [0x10, 0xAA]).buf  # a new buffer, longer
    w.len = 2
    smb.i2c_rdwr(w)
    assert dev.writes[-1] == b"\x10\xaa" and dev.regs[0x10] == 0xAA
    fresh = i2c_msg.read(0x20, 6)
    r.buf, r.len = fresh.buf, 6
    smb.i2c_rdwr(i2c_msg.write(0x20, [0x20]), r)
    assert bytes(r) == bytes(range(0x20, 0x26)) and bytes(fresh) == bytes(r)
    r.len = 2  # shorter than its buffer: only those bytes change
    smb.i2c_rdwr(i2c_msg.write(0x20, [0x30]), r)
    assert bytes(fresh) == b"\x30\x31" + bytes(range(0x22, 0x26))


class _Short(RegisterFile):
    """Answers every read one byte short (what a misbehaving model might do)."""

    def i2c_read(self, length):
        return super().i2c_read(length)[:-1]


def _reads_and_writes(kind):
    """A transaction as the host builds it: i2c_msg objects, some read."""
    if kind == "write":
        return [i2c_msg.write(0x20, [0x40, 1, 2, 3])]
    if kind == "write-read":
        return [i2c_msg.write(0x20, [0x05]), i2c_msg.read(0x20, 4)]
    if kind == "reads":
        return [i2c_msg.read(0x20, 3), i2c_msg.read(0x20, 0), i2c_msg.read(0x20, 5)]
    if kind == "probe":
        return [i2c_msg.write(0x20, [])]
    raise AssertionError(kind)


@pytest.mark.parametrize("device", [RegisterFile, _Short])
@pytest.mark.parametrize("kind", ["write", "write-read", "reads", "probe"])
def test_message_views_are_the_ctypes_path(kind, device):
    """``i2c_rdwr`` reads and fills the messages through views of their memory: the same
    bytes reach the bus and the same bytes land in the buffers as through ctypes' fields,
    for a reused message too."""
    outcomes = []
    for views in (True, False):
        bus = I2CBus(VirtualClock())
        dev = device()
        bus.attach(0x20, dev)
        smb = SMBus(bus)
        msgs = _reads_and_writes(kind)
        for _ in range(2):  # the second time through the views the first one made
            if views:
                smb.i2c_rdwr(*msgs)
            else:
                smb._i2c_rdwr_ctypes(msgs)
        outcomes.append((dev.writes, [bytes(m) for m in msgs], bus.wire_time_ns))
    assert outcomes[0] == outcomes[1]


def test_write_quick_probes(rig):
    smb, dev = rig
    smb.write_quick(0x20)
    assert dev.writes == []
    with pytest.raises(OSError) as info:
        smb.write_quick(0x21)
    assert info.value.errno == errno.EREMOTEIO


@pytest.mark.parametrize(
    "call",
    [
        lambda s: s.read_i2c_block_data(0x20, 0, 33),
        lambda s: s.write_i2c_block_data(0x20, 0, [0] * 33),
        lambda s: s.write_block_data(0x20, 0, [0] * 33),
        lambda s: s.write_byte_data(0x20, 0, 256),
        lambda s: s.write_byte_data(0x20, 300, 0),
        lambda s: s.write_word_data(0x20, 0, 0x10000),
    ],
)
def test_bad_arguments_raise_value_error(rig, call):
    smb, dev = rig
    with pytest.raises(ValueError):
        call(smb)
    assert dev.writes == []


def test_context_manager_closes(rig):
    smb, _ = rig
    with smb as s:
        assert s.read_byte_data(0x20, 1) == 1
    with pytest.raises(OSError):
        smb.read_byte_data(0x20, 1)


def test_facade_has_the_smbus2_interface():
    import smbus2

    names = [
        "i2c_rdwr", "read_byte", "write_byte", "read_byte_data", "write_byte_data",
        "read_word_data", "write_word_data", "read_i2c_block_data", "write_i2c_block_data",
        "read_block_data", "write_block_data", "process_call", "block_process_call",
        "write_quick", "close", "open", "enable_pec", "__enter__", "__exit__",
    ]
    for name in names:
        assert hasattr(smbus2.SMBus, name) and hasattr(SMBus, name), name
