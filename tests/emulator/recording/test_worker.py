"""The recording's writer in a worker process: the same file as in-process, errors that say why."""

from __future__ import annotations

import pytest

from emulator.emulator import Emulator
from emulator.recording import EmulatorRecording, Recorder
from emulator.recording.feed import Feed
from emulator.recording.recorder import RecordingUnavailable
from emulator.recording.worker import RecordingFailed, WorkerSink
from tests.emulator.recording.test_recording import _probe_and_read
from tests.recording_helpers import read_recording

pytestmark = pytest.mark.timeout(120)


def _payloads(path):
    """Every message's (topic, log time, bytes), in log-time order (per topic: file order)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return sorted(((c.topic, m.log_time, m.data)
                       for _s, c, m in make_reader(f).iter_messages(log_time_order=False)),
                      key=lambda x: (x[0], x[1]))


def test_worker_and_in_process_write_the_same_messages(tmp_path):
    paths = {}
    counts = {}
    for worker in (True, False):
        emu = Emulator(seed=5)
        emu.faults.apply("corrupt", {"address": 0x10, "direction": "response", "rate": 0.5,
                                     "start_s": 0.0})
        paths[worker] = tmp_path / f"worker_{worker}.mcap"
        with EmulatorRecording(emu, paths[worker], worker=worker) as session:
            _probe_and_read(emu)
        counts[worker] = {t: n for t, n in session.counts.items() if n}  # as the file's
    in_worker, inline = (read_recording(paths[k]) for k in (True, False))
    assert in_worker.counts == inline.counts == counts[False] == counts[True]
    assert in_worker.schemas == inline.schemas and in_worker.encodings == inline.encodings
    assert in_worker.json == inline.json and in_worker.times == inline.times
    assert _payloads(paths[False]) == _payloads(paths[True])  # protobuf topics too
    assert in_worker.counts["/bus/frames"] > 8 and in_worker.counts["/faults"] > 0


def test_the_worker_checks_the_path_before_the_run(tmp_path):
    target = tmp_path / "missing" / "x.mcap"
    with pytest.raises(OSError, match=f"cannot write the recording {target}: .*No such file"):
        EmulatorRecording(Emulator(seed=1), target, worker=True)


def test_the_live_server_is_loopback_only_in_the_worker_too():
    with pytest.raises(ValueError, match="loopback"):
        WorkerSink(foxglove_port=0, foxglove_host="0.0.0.0")


def test_a_port_taken_is_the_workers_first_answer():
    with Recorder(foxglove_port=0) as first:
        with pytest.raises(OSError, match=f"Foxglove server on 127.0.0.1:{first.port}"):
            EmulatorRecording(Emulator(seed=1), foxglove_port=first.port, worker=True)


def test_a_writer_that_fails_says_why_and_keeps_what_it_wrote(tmp_path):
    path = tmp_path / "bad.mcap"
    feed = Feed(WorkerSink(path))
    feed.json_channel("/a", {"type": "object"})
    feed.log("/a", {"x": 1}, 5)
    feed.flush()
    feed._put((99, "/b", 6, None))  # what no producer feeds
    feed.log("/a", {"x": 2}, 7)  # after the failure: dropped, not a hang
    with pytest.raises(RecordingFailed, match=r"unknown recording entry kind 99 \(topic '/b'\)"):
        feed.close()
    assert read_recording(path).json["/a"] == [{"x": 1}]


def test_the_environment_chooses_the_worker(tmp_path, monkeypatch):
    from emulator.recording.session import WORKER_ENV

    monkeypatch.setattr("os.sched_getaffinity", lambda pid: {0})  # one CPU: in this process
    for value, in_worker in (("1", True), ("0", False), ("", False)):
        monkeypatch.setenv(WORKER_ENV, value)
        with EmulatorRecording(Emulator(seed=1), tmp_path / "e.mcap") as session:
            assert isinstance(session.feed.sink, WorkerSink) == in_worker


_FORKED_RUN = """
import sys
from emulator.emulator import Emulator
from emulator.recording import EmulatorRecording
from tests.emulator.recording.test_recording import _probe_and_read
emu = Emulator(seed=5)
emu.faults.apply("corrupt", {"address": 0x10, "direction": "response", "rate": 0.5, "start_s": 0.0})
with EmulatorRecording(emu, sys.argv[1], worker=True) as session:
    assert session.feed.sink.child.proc is None, "a fresh process forks its worker"
    _probe_and_read(emu)
"""


def test_a_worker_forked_from_a_fresh_process_writes_the_same_messages(tmp_path):
    """In a process that has not imported foxglove-sdk (the command line's) the worker is
    a fork; a test process has, so it runs the fork in a fresh interpreter."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    forked, inline = tmp_path / "forked.mcap", tmp_path / "inline.mcap"
    run = subprocess.run([sys.executable, "-c", _FORKED_RUN, str(forked)], cwd=root,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    emu = Emulator(seed=5)
    emu.faults.apply("corrupt", {"address": 0x10, "direction": "response", "rate": 0.5,
                                 "start_s": 0.0})
    with EmulatorRecording(emu, inline, worker=False):
        _probe_and_read(emu)
    assert _payloads(forked) == _payloads(inline)


def test_closing_twice_is_harmless(tmp_path):
    feed = Feed(WorkerSink(tmp_path / "x.mcap"))
    feed.json_channel("/a", {"type": "object"})
    feed.log("/a", {"x": 1}, 5)
    assert feed.close() == {"/a": 1}
    assert feed.close() == {"/a": 1}


@pytest.mark.parametrize(("environ", "cpus", "worker"), [
    ({}, {0, 1}, True),  # a core for the writer
    ({}, {0}, False),  # one CPU: the worker would only take turns with the run
    ({"ROBOT_FIL_RECORD_WORKER": "0"}, {0, 1}, False),
    ({"ROBOT_FIL_RECORD_WORKER": "1"}, {0}, True),
    ({"ROBOT_FIL_RECORD_WORKER": " "}, {0}, False),  # blank: as if not set
])
def test_the_writer_has_a_worker_when_a_core_is_free(monkeypatch, environ, cpus, worker):
    from emulator.recording.session import default_worker

    monkeypatch.setattr("os.sched_getaffinity", lambda pid: cpus)
    assert default_worker(environ) is worker


@pytest.mark.parametrize("value", ["yes", "2", "true"])
def test_a_worker_setting_that_is_not_0_or_1_is_an_error(value):
    from emulator.recording.session import default_worker

    with pytest.raises(RecordingUnavailable, match=f"ROBOT_FIL_RECORD_WORKER must be 0 .* not '{value}'"):
        default_worker({"ROBOT_FIL_RECORD_WORKER": value})
