import pathlib

import pytest

import protocol
from protocol import ErrorCode, FieldRangeError, Module, ProtocolError, UnexpectedResponse
from tests.helpers import roundtrip_command

ROOT = pathlib.Path(__file__).resolve().parents[2]

# (name, code, request DATA bytes, response DATA bytes, modules) from protocol-v1.md 4-6
SPEC_TABLE = [
    ("IDENTIFY", 0x01, 0, 6, "MS"),
    ("GET_STATUS", 0x02, 0, 12, "MS"),
    ("GET_ERRORS", 0x03, 0, 8, "MS"),
    ("RESET", 0x04, 0, 0, "MS"),
    ("SET_SPEED", 0x10, 8, 0, "M"),
    ("SET_DUTY", 0x11, 8, 0, "M"),
    ("COAST", 0x12, 0, 0, "M"),
    ("BRAKE", 0x13, 0, 0, "M"),
    ("SET_PID", 0x14, 7, 0, "M"),
    ("GET_PID", 0x15, 1, 6, "M"),
    ("SET_WATCHDOG", 0x16, 2, 0, "M"),
    ("CLEAR_FAULTS", 0x17, 0, 0, "M"),
    ("GET_ENCODERS", 0x20, 0, 20, "M"),
    ("GET_SPEED", 0x21, 0, 8, "M"),
    ("GET_CURRENT", 0x22, 0, 8, "M"),
    ("GET_DRIVE", 0x23, 0, 12, "M"),
    ("GET_IMU", 0x30, 1, 14, "S"),
    ("GET_GYRO_AUX", 0x31, 1, 8, "S"),
    ("GET_MAG", 0x32, 0, 8, "S"),
    ("GET_TEMPERATURE", 0x33, 0, 4, "S"),
    ("SET_IMU_CONFIG", 0x34, 5, 0, "S"),
    ("GET_IMU_CONFIG", 0x35, 0, 5, "S"),
    ("GET_PROXIMITY", 0x40, 0, 26, "S"),
    ("GET_AMBIENT", 0x41, 0, 26, "S"),
    ("GET_PRESENCE", 0x42, 0, 4, "S"),
    ("GET_DIGITAL", 0x43, 0, 1, "S"),
]


def test_every_command_of_the_spec_is_declared_once():
    assert [c.name for c in protocol.COMMANDS] == [row[0] for row in SPEC_TABLE]


@pytest.mark.parametrize("name, code, req, resp, mods", SPEC_TABLE)
def test_declared_sizes_match_the_spec(name, code, req, resp, mods):
    cmd = protocol.command(name)
    assert cmd is protocol.command(code)
    assert (cmd.code, cmd.request_size, cmd.response_size) == (code, req, resp)
    want = {Module.MOTOR} if mods == "M" else {Module.SENSOR} if mods == "S" else set(Module)
    assert set(cmd.modules) == want
    assert cmd.response_frame_size <= 32


@pytest.mark.parametrize("pick", ["lo", "hi"])
@pytest.mark.parametrize("cmd", protocol.COMMANDS, ids=lambda c: c.name)
def test_round_trip_of_every_command(cmd, pick):
    roundtrip_command(cmd, pick)


@pytest.mark.parametrize("pick", ["lo", "hi"])
@pytest.mark.parametrize("cmd", protocol.COMMANDS, ids=lambda c: c.name)
def test_response_values_are_the_fields_in_packed_order(cmd, pick):
    """The host's dict-free reads: the same answer as parse_response, flattened in field order."""
    from tests.helpers import example_fields

    fields = example_fields(cmd.response, pick)
    raw = protocol.response(cmd.name, **fields) + b"\xff" * 3
    values = protocol.parse_response_values(cmd, raw)
    expected: list[int] = []
    for f in cmd.response:
        expected.extend(fields[f.name] if f.is_array else [fields[f.name]])
    assert list(values) == expected == cmd.response_layout.flatten(fields)
    assert cmd.response_layout.from_values(values) == protocol.parse_response(cmd, raw)


def test_response_values_raise_as_parse_response_does():
    cmd = protocol.command("GET_ENCODERS")
    with pytest.raises(ProtocolError):
        protocol.parse_response_values(cmd, protocol.error_response(cmd.code, ErrorCode.BUSY))
    with pytest.raises(UnexpectedResponse):
        protocol.parse_response_values(cmd, protocol.response("GET_SPEED", speeds_mm_s=[0, 0, 0, 0]))


def test_ready_times():
    assert protocol.command("SET_IMU_CONFIG").ready_time_s == pytest.approx(5e-3)
    others = {c.ready_time_s for c in protocol.COMMANDS if c.name != "SET_IMU_CONFIG"}
    assert others == {50e-6}


def test_set_speed_layout_is_big_endian_two_complement():
    raw = protocol.request("SET_SPEED", speeds_mm_s=[100, -100, 1000, -1000])
    assert raw[:2] == b"\x10\x08"
    assert raw[2:10] == bytes.fromhex("0064ff9c03e8fc18")


@pytest.mark.parametrize(
    "name, fields",
    [
        ("SET_SPEED", {"speeds_mm_s": [0, 0, 1001, 0]}),
        ("SET_DUTY", {"duties_permille": [-1001, 0, 0, 0]}),
        ("SET_PID", {"wheel": 4, "kp": 0, "ki": 0, "kd": 0}),
        ("GET_PID", {"wheel": 0xFF}),
        ("GET_IMU", {"unit": 2}),
        ("SET_IMU_CONFIG", {"accel_fs_g": 3, "gyro_fs_dps": 250, "odr_hz": 100}),
        ("SET_IMU_CONFIG", {"accel_fs_g": 2, "gyro_fs_dps": 1000, "odr_hz": 100}),
        ("SET_IMU_CONFIG", {"accel_fs_g": 2, "gyro_fs_dps": 250, "odr_hz": 25}),
    ],
)
def test_out_of_range_fields_are_named(name, fields):
    with pytest.raises(FieldRangeError) as info:
        protocol.request(name, **fields)
    bad = next(iter(fields)) if len(fields) == 1 else info.value.field
    assert info.value.field == bad and name in str(info.value)
    # conformance tests can still build the frame the module must reject
    assert protocol.request(name, validate=False, **fields)


@pytest.mark.parametrize(
    "name, fields, error",
    [
        ("SET_SPEED", {}, TypeError),
        ("SET_SPEED", {"speeds_mm_s": [1, 2, 3]}, ValueError),
        ("SET_SPEED", {"speeds_mm_s": [0] * 4, "extra": 1}, TypeError),
        ("SET_WATCHDOG", {"timeout_ms": 70000}, ValueError),
    ],
)
def test_malformed_request_arguments(name, fields, error):
    with pytest.raises(error):
        protocol.request(name, **fields)


def test_parse_error_response_raises_with_code():
    raw = protocol.error_response(0x10, ErrorCode.NOT_ALLOWED) + b"\xff" * 3
    with pytest.raises(ProtocolError) as info:
        protocol.parse_response("SET_SPEED", raw)
    assert info.value.code is ErrorCode.NOT_ALLOWED


def test_parse_no_request_response():
    with pytest.raises(ProtocolError) as info:
        protocol.parse_response("IDENTIFY", protocol.NO_REQUEST_RESPONSE + b"\xff" * 5)
    assert info.value.code is ErrorCode.NO_REQUEST


def test_parse_answer_of_another_command_is_rejected():
    raw = protocol.response("GET_SPEED", speeds_mm_s=[0, 0, 0, 0])
    with pytest.raises(UnexpectedResponse):
        protocol.parse_response("GET_CURRENT", raw)


def test_docs_protocol_md_is_current():
    import importlib.util

    spec = importlib.util.spec_from_file_location("gen", ROOT / "docs" / "gen_protocol_md.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    current = (ROOT / "docs" / "protocol.md").read_text()
    assert gen.render(current) == current, "docs/protocol.md is stale: run python docs/gen_protocol_md.py"
