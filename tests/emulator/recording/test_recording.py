"""An Emulator recorded as MCAP and served live: what a Foxglove user opens."""

from __future__ import annotations

import pytest

from emulator.capture import PcapCapture, read_pcap
from emulator.emulator import Emulator
from emulator.recording import EmulatorRecording, Recorder
from tests.recording_helpers import read_recording, receive_topic

pytestmark = pytest.mark.timeout(120)


def _probe_and_read(emu: Emulator) -> None:
    """A few protocol exchanges and one battery sweep, as a host makes them."""
    import protocol
    from host.drivers.battery import BatteryMonitor

    emu.run_for(0.3)  # modules boot
    for name in ("IDENTIFY", "GET_SPEED", "GET_CURRENT", "GET_DRIVE"):
        emu.i2c.write(0x10, protocol.request(name))
        emu.run_for(0.001)
        emu.i2c.read(0x10, 32)
    BatteryMonitor(emu.bus).read()
    emu.run_for(0.2)


def test_truth_frames_and_readings_in_virtual_time(tmp_path):
    emu = Emulator(seed=2)
    path, pcap = tmp_path / "emu.mcap", tmp_path / "emu.pcap"
    cap = PcapCapture(pcap).attach(emu.i2c)
    with EmulatorRecording(emu, path, truth_rate_hz=50):  # a sample every 20 ms
        _probe_and_read(emu)
    cap.close()
    end_ns = emu.clock.now_ns()
    r = read_recording(path)
    assert r.schemas["/truth/pose"] == "foxglove.PoseInFrame"
    assert r.schemas["/tf"] == r.schemas["/tf_static"] == "foxglove.FrameTransforms"
    assert r.encodings["/truth/pose"] == "protobuf" and r.encodings["/bus/frames"] == "json"
    # a sample every 20 ms from 0 to the end, at the emulator's times
    assert r.times["/truth/pose"] == list(range(0, end_ns + 1, 20_000_000))
    assert r.counts == {t: len(v) for t, v in r.times.items()}
    # the bus topic holds every message of the pcap, byte for byte, in order
    records = read_pcap(pcap.read_bytes())
    frames = r.json["/bus/frames"]
    assert [f["raw"] for f in frames] == [msg[1:].hex() for *_, msg in records]
    assert [f["address"] for f in frames] == [msg[0] >> 1 for *_, msg in records]
    responses = [f for f in frames if f["kind"] == "response"]
    assert [f["command"] for f in responses] == ["IDENTIFY", "GET_SPEED", "GET_CURRENT", "GET_DRIVE"]
    assert all(f["check_ok"] for f in responses)
    assert r.json["/host/motor/identify"][0]["module"] == ord("M")
    assert r.json["/host/motor/get_drive"][0]["mode"] == 0  # COAST after boot
    battery = r.json["/host/battery"]
    assert len(battery) == 1 and 10.0 < battery[0]["pack_v"] < 13.0
    assert sum(battery[0]["cells_v"]) == pytest.approx(battery[0]["pack_v"])
    for topic, times in r.times.items():
        assert times == sorted(times), topic


def test_fault_log_entries_at_their_times(tmp_path):
    emu = Emulator(seed=4)
    emu.faults.apply("corrupt", {"address": 0x10, "direction": "response", "rate": 1.0,
                                 "start_s": 0.0})
    path = tmp_path / "faults.mcap"
    with EmulatorRecording(emu, path):
        _probe_and_read(emu)
    r = read_recording(path)
    log = emu.faults.log
    assert len(log) >= 4
    assert [(e["kind"], e["time_s"]) for e in r.json["/faults"]] == [(e.kind, e.time_s) for e in log]
    assert r.times["/faults"] == [round(e.time_s * 1e9) for e in log]
    assert r.schemas["/log"] == "foxglove.Log" and len(r.times["/log"]) == len(log)
    bad = [f for f in r.json["/bus/frames"] if f["kind"] == "response"]
    assert bad and not any(f["check_ok"] for f in bad)  # every response corrupted on the way


def test_live_server_streams_the_recorded_topics():
    emu = Emulator(seed=1)
    with EmulatorRecording(emu, foxglove_port=0) as rec:
        assert rec.port
        got = receive_topic(rec.port, "/truth/pose", 5, drive=lambda: emu.run_for(0.05))
    # the default rate: a sample every 40 ms
    times = [t for t, _ in got]
    assert times == sorted(times) and all(t % 40_000_000 == 0 for t in times)
    assert all(payload for _, payload in got)


def test_live_server_is_loopback_only():
    with pytest.raises(ValueError, match="loopback"):
        Recorder(foxglove_port=0, foxglove_host="0.0.0.0")


def test_a_taken_port_is_a_clear_error():
    with Recorder(foxglove_port=0) as first:
        with pytest.raises(OSError, match=f"Foxglove server on 127.0.0.1:{first.port}"):
            Recorder(foxglove_port=first.port)


@pytest.mark.parametrize("worker", [False, True], ids=["in-process", "worker"])
def test_frames_keep_bus_order_and_times(tmp_path, worker):
    """In this process each message is written as it comes; to a worker the feed hands
    entries over in batches, and batch edges and flushes lose nothing."""
    emu = Emulator(seed=2)
    path, pcap = tmp_path / "emu.mcap", tmp_path / "emu.pcap"
    cap = PcapCapture(pcap).attach(emu.i2c)
    with EmulatorRecording(emu, path, truth_rate_hz=200, worker=worker) as session:
        session.feed.flush_every = 3
        _probe_and_read(emu)
    cap.close()
    r = read_recording(path)
    records = read_pcap(pcap.read_bytes())
    frames_ = r.json["/bus/frames"]
    assert [f["raw"] for f in frames_] == [msg[1:].hex() for *_, msg in records]
    assert r.times["/bus/frames"] == sorted(r.times["/bus/frames"])
    assert r.times["/bus/frames"][-1] <= emu.clock.now_ns()
    assert [e["module"] for e in r.json["/host/motor/identify"]] == [ord("M")]
    assert len(r.json["/host/battery"]) == 1


def test_every_frame_record_has_the_schemas_keys_in_order(tmp_path):
    """Successful responses are set into a template, the other messages built as dicts:
    both give the schema's record, and a response's fields are its command topic's."""
    import protocol
    from emulator.recording import schemas

    emu = Emulator(seed=2)
    path = tmp_path / "emu.mcap"
    with EmulatorRecording(emu, path):
        _probe_and_read(emu)
        bad = bytearray(protocol.request("GET_SPEED"))
        bad[-1] ^= 0xFF
        emu.i2c.write(0x10, bytes(bad))  # answered with BAD_CHECKSUM
        emu.run_for(0.001)
        emu.i2c.read(0x10, 32)
        with pytest.raises(OSError):
            emu.i2c.write(0x13, b"\x00")  # nobody there: a NACK
    r = read_recording(path)
    frames_ = r.json["/bus/frames"]
    keys = list(schemas.FRAME["properties"])
    assert all(list(f) == keys for f in frames_)
    assert {f["kind"] for f in frames_} == {"request", "response", "error", "adc_command",
                                             "adc_result", "probe"}
    assert [f["error"] for f in frames_ if f["kind"] == "error"] == ["BAD_CHECKSUM"]
    ok = [f for f in frames_ if f["kind"] == "response" and f["address"] == 0x10]
    for f, speed in zip([f for f in ok if f["command"] == "GET_SPEED"],
                        r.json["/host/motor/get_speed"], strict=True):
        assert f["fields"] == speed and f["check_ok"] is True and f["error"] is None
    wire_us = [f["wire_time_us"] for f in ok]
    assert all(isinstance(w, float) and 0 < w < 5000 for w in wire_us)


def test_live_server_streams_bus_frames_while_the_robot_runs():
    """Frames held by the observer reach a live viewer with the next truth sample, not at close."""
    import protocol

    emu = Emulator(seed=1)
    emu.run_for(0.3)  # modules boot

    def exchange() -> None:
        emu.i2c.write(0x10, protocol.request("GET_SPEED"))
        emu.run_for(0.001)
        emu.i2c.read(0x10, 32)
        emu.run_for(0.05)

    with EmulatorRecording(emu, foxglove_port=0) as rec:
        got = receive_topic(rec.port, "/bus/frames", 4, drive=exchange)
    import json

    frames_ = [json.loads(payload) for _, payload in got]
    assert {f["command"] for f in frames_} == {"GET_SPEED"}
    assert [t for t, _ in got] == sorted(t for t, _ in got)


def test_protocol_v2_frames_are_checked_with_their_crc(tmp_path):
    """Modules built with protocol 2: frames decode with each module's CRC, and the v1
    discovery IDENTIFY (answered in v1) with the checksum."""
    from pathlib import Path

    import protocol

    scenario = Path(__file__).resolve().parents[3] / "emulator" / "scenarios" / "v2.toml"
    emu = Emulator(scenario, seed=2)
    path = tmp_path / "v2.mcap"
    with EmulatorRecording(emu, path):
        emu.run_for(0.3)
        for framing in (protocol.framing(1, 0x10), protocol.framing(2, 0x10)):
            emu.i2c.write(0x10, protocol.request("IDENTIFY", check=framing.request))
            emu.run_for(0.001)
            emu.i2c.read(0x10, 32)
        emu.i2c.write(0x10, protocol.request("GET_SPEED", check=protocol.framing(2, 0x10).request))
        emu.run_for(0.001)
        emu.i2c.read(0x10, 32)
        emu.run_for(0.05)
    r = read_recording(path)
    frames_ = [f for f in r.json["/bus/frames"] if f["address"] == 0x10]
    assert [(f["kind"], f["command"], f["check_ok"]) for f in frames_] == [
        (kind, cmd, True) for cmd in ("IDENTIFY", "IDENTIFY", "GET_SPEED")
        for kind in ("request", "response")]
    assert [e["protocol"] for e in r.json["/host/motor/identify"]] == [2, 2]
    assert len(r.json["/host/motor/get_speed"]) == 1
