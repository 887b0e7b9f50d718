"""robot-emu run/experiment --record: the recording holds the run, as the run reported it."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from emulator.cli import main
from emulator.experiments import rig as rig_mod
from tests.recording_helpers import read_recording

pytestmark = pytest.mark.timeout(240)

SCRIPT = "FORWARD(300, 100)\nDELAY_MS(300)\nLEFT(90, 60)\nSTOP()\n"


@pytest.fixture
def rigs():
    """Every HostRig the command builds, with the virtual time of each host tick."""
    seen: list[tuple[object, list[int]]] = []

    def observe(rig):
        ticks: list[int] = []
        rig.tick_observers.append(lambda tr, w: ticks.append(rig.emu.clock.now_ns()))
        seen.append((rig, ticks))

    rig_mod.RIG_OBSERVERS.append(observe)
    yield seen
    rig_mod.RIG_OBSERVERS.remove(observe)


def test_run_record_matches_the_run(tmp_path, rigs):
    script = tmp_path / "s.txt"
    script.write_text(SCRIPT)
    mcap, pcap = tmp_path / "run.mcap", tmp_path / "run.pcap"
    res_args = ["run", "--json", "--seed", "3", "--script", str(script), "--record", str(mcap),
                "--capture", str(pcap), "--fault", "corrupt:address=0x10,rate=0.05",
                "--fault", "reset_module:module=sensor,at_s=4"]
    res = CliRunner().invoke(main, res_args, catch_exceptions=False)
    assert res.exit_code == 0, res.output
    report = json.loads(res.stdout)
    (rig, ticks), = rigs[:1]
    r = read_recording(mcap)

    # one estimate per host tick, at the tick's virtual time
    assert rig.robot.executor.stats.ticks == len(ticks) > 100
    assert r.times["/host/pose"] == ticks == r.times["/host/tick"]
    assert r.schemas["/host/pose"] == r.schemas["/truth/pose"] == "foxglove.PoseInFrame"
    last = r.json["/host/tick"][-1]
    assert last["heading_deg"] == pytest.approx(report["estimate"]["heading_deg"], abs=0.01)
    # every fault-log entry, at its time
    faults = report["faults"]
    assert len(faults) > 10
    assert [(f["kind"], f["time_s"]) for f in r.json["/faults"]] == [
        (f["kind"], f["time_s"]) for f in faults]
    # every link event the host counted
    link = report["link"]
    events = r.json["/host/link_events"]
    for module in ("motor", "sensor"):
        for key in ("rereads", "nacks", "reboots_recovered"):
            event = "reboots" if key == "reboots_recovered" else key
            assert sum(e["count"] for e in events
                       if e["module"] == module and e["event"] == event) == link[module][key]
    assert link["motor"]["rereads"] > 0 and link["sensor"]["reboots_recovered"] == 1
    # every bus message is a frame; the readings the host decoded are on their topics
    from emulator.capture import read_pcap

    assert len(r.json["/bus/frames"]) == len(read_pcap(pcap.read_bytes()))
    assert len(r.times["/host/motor/get_encoders"]) >= len(ticks) - link["motor"]["nacks"]
    assert r.schemas["/host/sensor/get_imu"] == "robot_fil.GET_IMU.response"
    assert set(r.json["/host/sensor/get_imu"][0]) >= {"seq", "accel", "gyro"}
    from emulator.plant.drivetrain import WHEEL_NAMES

    assert r.json["/truth/wheels"][0]["names"] == list(WHEEL_NAMES)
    assert all(p["cutoff_on"] for p in r.json["/truth/power"])  # a full pack all along
    # times: monotonic on every topic, within the run's virtual time
    end_ns = round(report["sim_time_s"] * 1e9)
    for topic, times in r.times.items():
        assert times == sorted(times), topic
        assert 0 <= times[0] and times[-1] <= end_ns, topic
    assert r.counts == {t: len(v) for t, v in r.times.items()}
    # recording only observes: the same run without it has the same bus bytes and result
    plain_pcap = tmp_path / "plain.pcap"
    args = [a if a != str(pcap) else str(plain_pcap) for a in res_args if a]
    i = args.index("--record")
    plain = CliRunner().invoke(main, args[:i] + args[i + 2:], catch_exceptions=False)
    assert plain_pcap.read_bytes() == pcap.read_bytes()
    unstable = ("wall_time_s", "realtime_factor", "capture")
    assert ({k: v for k, v in json.loads(plain.stdout).items() if k not in unstable}
            == {k: v for k, v in report.items() if k not in unstable})


def test_experiment_records_each_run(tmp_path, rigs):
    mcap = tmp_path / "drift.mcap"
    res = CliRunner().invoke(main, ["experiment", "drift", "--t", "1", "--n", "2", "--json",
                                    "--record", str(mcap)], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    files = [mcap, tmp_path / "drift-2.mcap"]
    assert "recording: " + ", ".join(map(str, files)) in res.stderr
    assert len(rigs) == 2
    for (rig, _ticks), f in zip(rigs, files, strict=True):
        r = read_recording(f)
        assert r.times["/truth/pose"][-1] <= rig.emu.clock.now_ns()
        assert len(r.times["/host/sensor/get_imu"]) > 50


def test_record_to_a_missing_directory_is_one_line(tmp_path):
    target = tmp_path / "no" / "x.mcap"
    res = CliRunner().invoke(main, ["run", "--record", str(target)], catch_exceptions=False)
    assert res.exit_code == 1
    lines = res.output.strip().splitlines()
    assert lines == [f"Error: --record {target}: no directory {target.parent}"]
