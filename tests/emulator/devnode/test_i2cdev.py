"""The i2c-dev semantics (emulator/devnode/i2cdev.py) against ctypes memory: no umockdev needed.

The client's memory is real memory of this process, laid out with the kernel's
structs, so the engine resolves pointers exactly as it does through umockdev.
"""

from __future__ import annotations

import ctypes
import errno

import pytest

import protocol
from emulator import smbus_xfer as x
from emulator.devnode import i2cdev as d
from emulator.devnode.i2cdev import ClientState, I2cDev
from emulator.smbus import SMBus
from protocol.crc import crc8_smbus

from .conftest import BLOCK, BLOCK_REG, MODULE_ADDR, REG_ADDR, make_rig


class Span:
    """A ClientPtr over this process's memory."""

    def __init__(self, addr: int, length: int) -> None:
        self.addr, self.length = addr, length

    def resolve(self, offset: int, length: int) -> Span:
        ptr = d.ULONG.unpack(ctypes.string_at(self.addr + offset, 8))[0]
        return Span(ptr, length)

    def retrieve(self) -> bytes:
        return ctypes.string_at(self.addr, self.length)

    def update(self, offset: int, data: bytes) -> None:
        assert offset + len(data) <= self.length, "wrote past the client's buffer"
        ctypes.memmove(self.addr + offset, data, len(data))


class I2cMsg(ctypes.Structure):
    _fields_ = [("addr", ctypes.c_uint16), ("flags", ctypes.c_uint16), ("len", ctypes.c_uint16),
                ("buf", ctypes.c_void_p)]


class RdwrData(ctypes.Structure):
    _fields_ = [("msgs", ctypes.c_void_p), ("nmsgs", ctypes.c_uint32)]


class SmbusIoctl(ctypes.Structure):
    _fields_ = [("read_write", ctypes.c_uint8), ("command", ctypes.c_uint8),
                ("size", ctypes.c_uint32), ("data", ctypes.c_void_p)]


def call(dev: I2cDev, state: ClientState, request: int, value: int) -> int:
    """ioctl(fd, request, value): the argument is a pointer or integer, passed by value."""
    arg = ctypes.c_ulong(value)
    return dev.ioctl(state, request, Span(ctypes.addressof(arg), 8))


def engine():
    clock, bus, mod, reg, rec = make_rig()
    return I2cDev(bus.transfer), bus, reg, rec


def rdwr(dev, state, msgs: list[tuple[int, int, bytes | int]]):
    """I2C_RDWR with (addr, flags, bytes to write | length to read); returns (ret, buffers)."""
    arr = (I2cMsg * max(len(msgs), 1))()
    bufs = []
    for i, (addr, flags, payload) in enumerate(msgs):
        n = payload if isinstance(payload, int) else len(payload)
        buf = ctypes.create_string_buffer(bytes(payload) if not isinstance(payload, int) else n, n)
        if isinstance(payload, int) and flags & d.I2C_M_RECV_LEN:
            buf[0] = 1
        bufs.append(buf)
        arr[i] = I2cMsg(addr, flags, n, ctypes.addressof(buf))
    data = RdwrData(ctypes.addressof(arr), len(msgs))
    ret = call(dev, state, d.I2C_RDWR, ctypes.addressof(data))
    return ret, [b.raw for b in bufs]


def smbus(dev, state, rw: int, command: int, size: int, data: bytes | None, null: bool = False):
    union = ctypes.create_string_buffer(d.SMBUS_DATA_SIZE)
    if data:
        ctypes.memmove(union, data, len(data))
    args = SmbusIoctl(rw, command, size, 0 if null else ctypes.addressof(union))
    ret = call(dev, state, d.I2C_SMBUS, ctypes.addressof(args))
    return ret, union.raw


# -- SMBus: the same wire traffic and results as the in-process smbus2 facade ---------------
A = REG_ADDR
R, W = x.I2C_SMBUS_READ, x.I2C_SMBUS_WRITE
SMBUS_CASES = [
    # name, rw, command, size, data in, decode of the union, the facade's call
    ("quick", W, 0, x.I2C_SMBUS_QUICK, None, None, lambda s: s.write_quick(A)),
    ("read byte", R, 0, x.I2C_SMBUS_BYTE, None, lambda u: u[0], lambda s: s.read_byte(A)),
    ("write byte", W, 0x05, x.I2C_SMBUS_BYTE, None, None, lambda s: s.write_byte(A, 5)),
    ("read byte data", R, 0x10, x.I2C_SMBUS_BYTE_DATA, None, lambda u: u[0],
     lambda s: s.read_byte_data(A, 0x10)),
    ("write byte data", W, 0x10, x.I2C_SMBUS_BYTE_DATA, b"\x99", None,
     lambda s: s.write_byte_data(A, 0x10, 0x99)),
    ("read word", R, 0x10, x.I2C_SMBUS_WORD_DATA, None, lambda u: u[0] | u[1] << 8,
     lambda s: s.read_word_data(A, 0x10)),
    ("write word", W, 0x10, x.I2C_SMBUS_WORD_DATA, b"\x34\x12", None,
     lambda s: s.write_word_data(A, 0x10, 0x1234)),
    ("process call", W, 0x10, x.I2C_SMBUS_PROC_CALL, b"\x34\x12", lambda u: u[0] | u[1] << 8,
     lambda s: s.process_call(A, 0x10, 0x1234)),
    ("block read", R, BLOCK_REG, x.I2C_SMBUS_BLOCK_DATA, None, lambda u: list(u[1 : 1 + u[0]]),
     lambda s: s.read_block_data(A, BLOCK_REG)),
    ("block write", W, 0x30, x.I2C_SMBUS_BLOCK_DATA, bytes([3, 7, 8, 9]), None,
     lambda s: s.write_block_data(A, 0x30, [7, 8, 9])),
    ("block process call", W, BLOCK_REG - 2, x.I2C_SMBUS_BLOCK_PROC_CALL, bytes([1, 0x55]),
     lambda u: list(u[1 : 1 + u[0]]), lambda s: s.block_process_call(A, BLOCK_REG - 2, [0x55])),
    ("i2c block read", R, 0x10, d.I2C_SMBUS_I2C_BLOCK_DATA, bytes([5]), lambda u: list(u[1:6]),
     lambda s: s.read_i2c_block_data(A, 0x10, 5)),
    ("i2c block write", W, 0x50, d.I2C_SMBUS_I2C_BLOCK_DATA, bytes([3, 1, 2, 3]), None,
     lambda s: s.write_i2c_block_data(A, 0x50, [1, 2, 3])),
    ("i2c block read, old convention", R, 0x10, d.I2C_SMBUS_I2C_BLOCK_BROKEN, None,
     lambda u: list(u[1:33]), lambda s: s.read_i2c_block_data(A, 0x10, 32)),
]


@pytest.mark.parametrize("name,rw,command,size,data,decode,facade", SMBUS_CASES,
                         ids=[c[0] for c in SMBUS_CASES])
def test_smbus_matches_the_facade(name, rw, command, size, data, decode, facade):
    dev, _, reg, rec = engine()
    state = ClientState(addr=A)
    ret, union = smbus(dev, state, rw, command, size, data)
    assert ret == 0
    _, bus2, reg2, rec2 = engine()
    want = facade(SMBus(bus2))
    assert rec.wire() == rec2.wire()
    assert reg.regs == reg2.regs
    if decode is not None:
        assert decode(union) == want


def test_block_read_leaves_the_count_in_block0():
    dev, *_ = engine()
    _, union = smbus(dev, ClientState(addr=A), R, BLOCK_REG, x.I2C_SMBUS_BLOCK_DATA, None)
    assert union[: 1 + len(BLOCK)] == bytes([len(BLOCK)]) + BLOCK


SMBUS_BAD = [
    ("unknown size", W, 0, 9, None, False, errno.EINVAL),
    ("bad direction", 2, 0, x.I2C_SMBUS_BYTE_DATA, None, False, errno.EINVAL),
    ("no data pointer", R, 0x10, x.I2C_SMBUS_BYTE_DATA, None, True, errno.EINVAL),
    ("block write of 33", W, 0x10, x.I2C_SMBUS_BLOCK_DATA, bytes([33]), False, errno.EINVAL),
    ("i2c block read of 33", R, 0x10, d.I2C_SMBUS_I2C_BLOCK_DATA, bytes([33]), False, errno.EINVAL),
    ("block process call of 33", W, 0x10, x.I2C_SMBUS_BLOCK_PROC_CALL, bytes([33]), False, errno.EINVAL),
]


@pytest.mark.parametrize("name,rw,command,size,data,null,err", SMBUS_BAD, ids=[c[0] for c in SMBUS_BAD])
def test_smbus_refusals(name, rw, command, size, data, null, err):
    dev, _, _, rec = engine()
    with pytest.raises(OSError) as exc:
        smbus(dev, ClientState(addr=A), rw, command, size, data, null=null)
    assert exc.value.errno == err
    assert rec.records == []  # refused before anything reached the bus


def test_smbus_quick_and_write_byte_need_no_data_pointer():
    dev, _, _, rec = engine()
    st = ClientState(addr=A)
    assert smbus(dev, st, W, 0, x.I2C_SMBUS_QUICK, None, null=True)[0] == 0
    assert smbus(dev, st, W, 7, x.I2C_SMBUS_BYTE, None, null=True)[0] == 0
    assert rec.wire() == [(A, False, b"", True), (A, False, b"\x07", True)]


def test_smbus_to_an_absent_address_is_eremoteio():
    dev, *_ = engine()
    with pytest.raises(OSError) as exc:
        smbus(dev, ClientState(addr=0x20), W, 0, x.I2C_SMBUS_QUICK, None)
    assert exc.value.errno == errno.EREMOTEIO


# -- I2C_RDWR ---------------------------------------------------------------------------------
def test_rdwr_identify():
    dev, *_ = engine()
    req = protocol.request("IDENTIFY")
    ret, bufs = rdwr(dev, ClientState(), [(MODULE_ADDR, 0, req), (MODULE_ADDR, d.I2C_M_RD, 9)])
    assert ret == 2
    assert protocol.parse_response("IDENTIFY", bufs[1])["module"] == ord("M")


def test_rdwr_recv_len_reads_the_count_then_the_block():
    dev, *_ = engine()
    ret, bufs = rdwr(dev, ClientState(), [(A, 0, bytes([BLOCK_REG])), (A, d.I2C_M_RD | d.I2C_M_RECV_LEN, 33)])
    assert ret == 2
    assert bufs[1][: 1 + len(BLOCK)] == bytes([len(BLOCK)]) + BLOCK


def _many(n):
    return [(A, 0, b"\x00")] * n


RDWR_BAD = [
    ("no messages", [], errno.EINVAL),
    ("43 messages", _many(43), errno.EINVAL),
    ("message over 8192 bytes", [(A, d.I2C_M_RD, 8193)], errno.EINVAL),
    ("recv_len on a write", [(A, d.I2C_M_RECV_LEN, bytes(33))], errno.EINVAL),
    ("recv_len buffer too short", [(A, d.I2C_M_RD | d.I2C_M_RECV_LEN, 8)], errno.EINVAL),
    ("absent address", [(0x20, 0, b"\x00")], errno.EREMOTEIO),
    ("absent after present", [(A, 0, b"\x00"), (0x21, d.I2C_M_RD, 1)], errno.EREMOTEIO),
]


@pytest.mark.parametrize("name,msgs,err", RDWR_BAD, ids=[c[0] for c in RDWR_BAD])
def test_rdwr_refusals(name, msgs, err):
    dev, *_ = engine()
    with pytest.raises(OSError) as exc:
        rdwr(dev, ClientState(), msgs)
    assert exc.value.errno == err


def test_rdwr_42_messages_is_the_limit():
    dev, _, _, rec = engine()
    assert rdwr(dev, ClientState(), _many(42))[0] == 42
    assert len(rec.records) == 42


def test_rdwr_null_array_is_einval():
    dev, *_ = engine()
    data = RdwrData(0, 1)
    with pytest.raises(OSError) as exc:
        call(dev, ClientState(), d.I2C_RDWR, ctypes.addressof(data))
    assert exc.value.errno == errno.EINVAL


# -- addresses, funcs, read/write ---------------------------------------------------------------
@pytest.mark.parametrize("request_", [d.I2C_SLAVE, d.I2C_SLAVE_FORCE])
@pytest.mark.parametrize("ten_bit,addr,ok", [
    (False, 0x00, True), (False, 0x10, True), (False, 0x7F, True), (False, 0x80, False),
    (False, 0x3FF, False), (True, 0x3FF, True), (True, 0x400, False),
])
def test_slave_address_range(request_, ten_bit, addr, ok):
    dev, *_ = engine()
    st = ClientState(ten_bit=ten_bit)
    if ok:
        assert call(dev, st, request_, addr) == 0
        assert st.addr == addr
    else:
        with pytest.raises(OSError) as exc:
            call(dev, st, request_, addr)
        assert exc.value.errno == errno.EINVAL


def test_funcs_reports_the_bcm2835_set():
    dev, *_ = engine()
    out = ctypes.c_ulong(0)
    assert call(dev, ClientState(), d.I2C_FUNCS, ctypes.addressof(out)) == 0
    assert out.value == x.I2C_FUNC_I2C | x.I2C_FUNC_SMBUS_EMUL


@pytest.mark.parametrize("request_,value,err", [
    (0x5401, 0, errno.ENOTTY),  # TCGETS: not a tty
    (d.I2C_FUNCS, 0, errno.EFAULT),
])
def test_other_ioctls_refused(request_, value, err):
    dev, *_ = engine()
    with pytest.raises(OSError) as exc:
        call(dev, ClientState(), request_, value)
    assert exc.value.errno == err


@pytest.mark.parametrize("value", [0, 1])
@pytest.mark.parametrize("request_", [d.I2C_TENBIT, d.I2C_PEC, d.I2C_RETRIES, d.I2C_TIMEOUT])
def test_flag_ioctls_answer_0_as_the_kernel_does(request_, value):
    dev, *_ = engine()
    st = ClientState()
    assert call(dev, st, request_, value) == 0
    if request_ == d.I2C_TENBIT:
        assert st.ten_bit is bool(value)
    if request_ == d.I2C_PEC:
        assert st.pec is bool(value)


# -- SMBus PEC: the kernel's software PEC (CRC-8 over address bytes and data) -------------------
def _pec(*parts: bytes) -> int:
    return crc8_smbus(b"".join(parts))


W_ADDR, R_ADDR = bytes([A << 1]), bytes([A << 1 | 1])


def _pec_state() -> ClientState:
    return ClientState(addr=A, pec=True)


def test_pec_is_appended_to_a_write():
    dev, _, reg, rec = engine()
    smbus(dev, _pec_state(), W, 0x10, x.I2C_SMBUS_BYTE_DATA, b"\x99")
    assert rec.wire()[-1][2] == bytes([0x10, 0x99, _pec(W_ADDR, b"\x10\x99")])


def test_pec_read_checks_the_extra_byte():
    dev, _, reg, rec = engine()
    reg.regs[0x10] = 0x42
    reg.regs[0x11] = _pec(W_ADDR, b"\x10", R_ADDR, b"\x42")  # a device that does PEC
    ret, union = smbus(dev, _pec_state(), R, 0x10, x.I2C_SMBUS_BYTE_DATA, None)
    assert (ret, union[0]) == (0, 0x42)
    assert [len(m[2]) for m in rec.wire()[-2:]] == [1, 2]  # the command, then data and PEC


def test_pec_mismatch_is_ebadmsg():
    dev, _, reg, _ = engine()
    reg.regs[0x10], reg.regs[0x11] = 0x42, 0x00  # a device that knows nothing of PEC
    with pytest.raises(OSError) as exc:
        smbus(dev, _pec_state(), R, 0x10, x.I2C_SMBUS_BYTE_DATA, None)
    assert exc.value.errno == errno.EBADMSG


@pytest.mark.parametrize("size,data", [
    (x.I2C_SMBUS_QUICK, None), (d.I2C_SMBUS_I2C_BLOCK_DATA, bytes([2, 1, 2])),
])
def test_pec_does_not_apply_to_quick_and_i2c_block(size, data):
    dev, _, _, rec = engine()
    dev_plain, _, _, rec_plain = engine()
    smbus(dev, _pec_state(), W, 0x50, size, data)
    smbus(dev_plain, ClientState(addr=A), W, 0x50, size, data)
    assert rec.wire() == rec_plain.wire()


def test_pec_on_a_block_read_is_refused_in_one_line():
    dev, *_ = engine()
    with pytest.raises(OSError) as exc:
        smbus(dev, _pec_state(), R, BLOCK_REG, x.I2C_SMBUS_BLOCK_DATA, None)
    assert exc.value.errno == errno.EOPNOTSUPP


def test_the_facade_does_pec_as_the_device_node_does():
    dev, _, reg, rec = engine()
    _, bus2, reg2, rec2 = engine()
    for r in (reg, reg2):
        r.regs[0x10] = 0x42
        r.regs[0x11] = _pec(W_ADDR, b"\x10", R_ADDR, b"\x42")
    smbus(dev, _pec_state(), R, 0x10, x.I2C_SMBUS_BYTE_DATA, None)
    facade = SMBus(bus2)
    facade.pec = 1
    assert facade.read_byte_data(A, 0x10) == 0x42
    assert rec.wire() == rec2.wire()


# -- ten-bit addresses: accepted, and the BCM2835 puts their low seven bits on the wire ----------
def test_tenbit_client_reaches_the_low_seven_bits():
    dev, _, reg, rec = engine()
    st = ClientState()
    call(dev, st, d.I2C_TENBIT, 1)
    assert call(dev, st, d.I2C_SLAVE, 0x200 | A) == 0
    dev.read(st, 1)
    assert rec.wire()[-1][0] == A


def test_rdwr_ten_bit_message_reaches_the_low_seven_bits():
    dev, _, _, rec = engine()
    ret, _ = rdwr(dev, ClientState(), [(0x200 | A, d.I2C_M_TEN, b"\x00")])
    assert ret == 1
    assert rec.wire()[-1][0] == A


def test_write_then_read_after_slave():
    dev, _, _, rec = engine()
    st = ClientState()
    call(dev, st, d.I2C_SLAVE, MODULE_ADDR)
    assert dev.write(st, protocol.request("IDENTIFY")) == 3
    resp = dev.read(st, 9)
    assert protocol.parse_response("IDENTIFY", resp)["fw_major"] == 2
    assert [(r.addr, r.read) for r in rec.records] == [(MODULE_ADDR, False), (MODULE_ADDR, True)]


def test_read_and_write_are_capped_at_8192_bytes():
    dev, _, _, rec = engine()
    st = ClientState(addr=A)
    assert len(dev.read(st, 10_000)) == 8192
    assert dev.write(st, bytes(9000)) == 8192


def test_read_without_slave_address_is_eremoteio():
    dev, *_ = engine()
    with pytest.raises(OSError) as exc:
        dev.read(ClientState(), 1)
    assert exc.value.errno == errno.EREMOTEIO
