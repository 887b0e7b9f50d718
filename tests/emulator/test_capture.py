"""pcap capture (LINKTYPE_I2C_LINUX) and the Wireshark dissector for the frame protocol."""

from __future__ import annotations

import importlib.util
import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from smbus2 import i2c_msg

import protocol
from emulator.bus import I2CBus, I2CDevice, MessageRecord
from emulator.capture import (
    FLAG_NACK,
    FLAG_RD,
    FLAG_REPEATED_START,
    PcapCapture,
    PcapWriter,
    encode_record,
    read_pcap,
)
from emulator.clock import VirtualClock
from emulator.smbus import SMBus
from emulator.wire import WireLog, decode, encode

REPO = Path(__file__).resolve().parents[2]
LUA = REPO / "docs" / "wireshark" / "robot_fil.lua"
needs_tshark = pytest.mark.skipif(shutil.which("tshark") is None, reason="tshark not installed (.ci/run installs it)")
pytestmark = pytest.mark.timeout(120)  # tshark runs as a process


@pytest.mark.parametrize("read,acked,repeated,flags", [
    (False, True, False, 0),
    (True, True, False, FLAG_RD),
    (False, False, False, FLAG_NACK),
    (True, True, True, FLAG_RD | FLAG_REPEATED_START),
])
def test_record_layout(read, acked, repeated, flags):
    data = b"\x01\x00\x01" if acked else b""
    rec = MessageRecord(1_500_000_007, 1_500_400_000, 0x10, read, data, acked, repeated)
    raw = encode_record(rec, bus_number=1)
    body = bytes([1]) + struct.pack(">I", flags) + bytes([0x20 | int(read)]) + data
    assert raw == struct.pack("<IIII", 1, 500_000_007, len(body), len(body)) + body


# (start ns, end ns, address, read, data, acked, repeated START): a wire log's records
WIRE_RECORDS = [
    (0, 400_000, 0x10, False, b"\x01\x00\x01", True, True),
    (400_000, 1_300_000, 0x10, True, bytes(range(9)), True, False),
    (75_491_000_123, 75_491_200_000, 0x11, False, b"", False, False),  # NACK, past 2**32 ns
    (2**40 + 5, 2**40 + 90_000, 0x48, True, b"\x0f\xff", True, False),
    (7, 9, 0x7F, False, b"\xaa" * 300, True, False),
]


def _logged(records):
    log = WireLog()
    for i, (start, end, addr, read, data, acked, rep) in enumerate(records):
        log.message(i == 0, start, end, addr, read, data, acked, rep)
    return log


@pytest.mark.parametrize("bus_number", [1, 3, 0x85])
def test_a_wire_log_encodes_each_message_as_encode_record_does(bus_number):
    for records in (WIRE_RECORDS, WIRE_RECORDS[::-1]):  # its cached prefixes: per kind
        log = _logged(records)
        assert len(log) == len(records)
        assert encode(log.take(), bus_number) == b"".join(
            encode_record(w, bus_number) for w in records)


def test_a_wire_log_decodes_to_the_records_it_was_given():
    log = _logged(WIRE_RECORDS)
    assert log.records() == WIRE_RECORDS and len(log) == len(WIRE_RECORDS)
    assert decode(log.take()) == WIRE_RECORDS
    assert len(log) == 0 and log.take() == ([], [], [])


def test_lists_that_are_no_wire_log_are_an_error():
    starts, marks, data = _logged(WIRE_RECORDS).take()
    with pytest.raises(ValueError, match="wire log of 5 starts, 4 marks and 5 data"):
        decode((starts, marks[:-1], data))


@pytest.mark.parametrize("clock", [False, True], ids=["no-clock", "clock"])
def test_capture_in_chunks_is_the_file_of_one_chunk(tmp_path, clock):
    """A capture writes every ``CHUNK_RECORDS`` messages (a bus without a clock) or every
    ``DRAIN_EVERY_S`` (with one): the file does not depend on where it cut."""
    files = {}
    for chunk, every_s in ((1, 0.0001), (3, 0.002), (10_000, 100.0)):
        path = tmp_path / f"c{chunk}.pcap"
        bus = I2CBus(VirtualClock() if clock else None)
        bus.attach(0x10, _Echo())
        with PcapCapture(path, drain_every_s=every_s, chunk_records=chunk).attach(bus) as cap:
            for i in range(7):
                bus.write_read(0x10, bytes([i, 1]), 2)
            with pytest.raises(OSError):
                bus.write(0x22, b"\x00")  # NACK: captured too
            assert cap.records == 15
            if chunk == 1:  # written as it went: only the last transaction can be held
                assert len(cap.log) <= 2
        files[chunk] = path.read_bytes()
    assert files[1] == files[3] == files[10_000]
    assert len(read_pcap(files[1])) == 15


def test_a_capture_path_that_cannot_be_written_is_one_line(tmp_path):
    with pytest.raises(OSError, match=r"^cannot write the capture .*missing/x\.pcap: "):
        PcapWriter(tmp_path / "missing" / "x.pcap")


class _Echo(I2CDevice):
    """A device that acknowledges and reads back 0x5A bytes."""

    def i2c_read(self, length: int) -> bytes:
        return b"\x5a" * length


def test_file_header_is_nanosecond_pcap_of_link_type_209(tmp_path):
    path = tmp_path / "x.pcap"
    PcapCapture(path).close()
    magic, major, minor, _tz, _sig, snaplen, link = struct.unpack("<IHHiIII", path.read_bytes())
    assert (magic, major, minor, snaplen, link) == (0xA1B23C4D, 2, 4, 65535, 209)


def _emulator(seed: int):
    if importlib.util.find_spec("emulator.emulator") is None:
        pytest.skip("emulator.emulator is not there yet")
    from emulator.emulator import Emulator

    return Emulator(seed=seed)


def _session(bus: SMBus, clock) -> None:
    """A short host-like session: identify both modules, then poll sensors for a while."""
    def xfer(addr: int, name: str, n: int, **fields) -> None:
        w, r = i2c_msg.write(addr, protocol.request(name, **fields)), i2c_msg.read(addr, n)
        bus.i2c_rdwr(w)
        clock.sleep(0.002)
        bus.i2c_rdwr(r)

    clock.sleep(0.3)  # boot
    for addr in (0x10, 0x11):
        xfer(addr, "IDENTIFY", 9)
    for _ in range(20):
        xfer(0x11, "GET_IMU", 32, unit=0)
        xfer(0x10, "GET_ENCODERS", 32)
        clock.sleep(0.01)
    try:
        bus.write_quick(0x22)  # an absent address: a NACK record
    except OSError:
        pass


def _capture_of(seed: int, path: Path) -> bytes:
    emu = _emulator(seed)
    with PcapCapture(path).attach(emu.bus.i2c_bus):
        _session(emu.bus, emu.clock)
    return path.read_bytes()


def test_same_seed_same_bytes(tmp_path):
    a = _capture_of(7, tmp_path / "a.pcap")
    b = _capture_of(7, tmp_path / "b.pcap")
    c = _capture_of(8, tmp_path / "c.pcap")
    assert len(read_pcap(a)) > 80
    assert a == b
    assert a != c  # sensor noise follows the seed, so the test can tell


def test_records_follow_the_bus_in_virtual_time(tmp_path):
    clock = VirtualClock()
    bus = I2CBus(clock)
    path = tmp_path / "t.pcap"
    with PcapCapture(path).attach(bus):
        clock.sleep(1.0)
        with pytest.raises(OSError):
            bus.write(0x10, b"\x01\x00\x01")
    [(ts, busno, flags, msg)] = read_pcap(path.read_bytes())
    assert (ts, busno, flags, msg) == (1_000_000_000, 1, FLAG_NACK, b"\x20")


# -- tshark ---------------------------------------------------------------------------------------
def _tshark(*args: str) -> list[str]:
    # no timeout of its own: the tests' pytest-timeout guards a hang, however slow the machine
    out = subprocess.run(["tshark", *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout.splitlines()


@pytest.fixture(scope="module")
def capture_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("cap") / "robot.pcap"
    _capture_of(3, path)
    return path


@needs_tshark
def test_tshark_reads_the_modules_traffic(capture_file):
    rows = [line.split("\t") for line in _tshark("-r", str(capture_file), "-T", "fields", "-e", "i2c.addr")]
    assert {int(r[0], 16) for r in rows} == {0x10, 0x11, 0x22}


@needs_tshark
def test_dissector_names_the_commands(capture_file):
    lines = _tshark("-X", f"lua_script:{LUA}", "-r", str(capture_file), "-T", "fields", "-e", "robot_fil.cmd")
    names = [name for name in lines if name]
    assert names[:4] == ["IDENTIFY"] * 4
    assert {"GET_IMU", "GET_ENCODERS"} <= set(names)


@needs_tshark
def test_dissector_names_the_values(capture_file):
    # the ENUMS table comes from protocol/values.py; IDENTIFY's module byte names its module
    lines = _tshark("-X", f"lua_script:{LUA}", "-r", str(capture_file), "-T", "fields", "-e", "robot_fil.field")
    fields = {f for line in lines for f in line.split(",")}
    assert f"module = {int(protocol.ModuleId.MOTOR)} (MOTOR)" in fields
    assert f"module = {int(protocol.ModuleId.SENSOR)} (SENSOR)" in fields


@needs_tshark
def test_dissector_checks_the_checksum(tmp_path):
    emu = _emulator(1)
    path = tmp_path / "bad.pcap"
    with PcapCapture(path).attach(emu.bus.i2c_bus):
        emu.clock.sleep(0.3)
        emu.bus.i2c_rdwr(i2c_msg.write(0x10, [0x01, 0x00, 0x02]))  # CHK should be 1
        emu.clock.sleep(0.002)
        emu.bus.i2c_rdwr(i2c_msg.read(0x10, 4))  # the BAD_CHECKSUM error response
    lines = _tshark("-X", f"lua_script:{LUA}", "-r", str(path), "-T", "fields",
                    "-e", "frame.number", "-e", "robot_fil.checksum_ok", "-e", "robot_fil.error")
    rows = [line.split("\t") for line in lines]
    assert rows[0][:2] == ["1", "False"] or rows[0][:2] == ["1", "0"]
    assert rows[1][1] in ("True", "1") and int(rows[1][2], 16) == protocol.ErrorCode.BAD_CHECKSUM


def test_dissector_command_table_is_fresh():
    spec = importlib.util.spec_from_file_location("gen_dissector", REPO / "docs" / "gen_dissector.py")
    assert spec is not None and spec.loader is not None
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    text = LUA.read_text()
    assert gen.render(text) == text, "run python3 docs/gen_dissector.py"
    for c in protocol.COMMANDS:
        assert f'name = "{c.name}"' in text
