"""robot-emu serve --record --foxglove: a served robot seen live by a Foxglove client, and on file."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from tests.recording_helpers import read_recording, receive_topic

from .conftest import needs_umockdev, serving

pytestmark = [pytest.mark.timeout(120), needs_umockdev]

ROBOT_HOST = [sys.executable, "-m", "host.cli"]


def test_serve_streams_live_and_records(tmp_path):
    mcap = tmp_path / "served.mcap"
    # port 0: serve picks a free one and names it (on stderr, before it prints the environment)
    with serving(tmp_path, "--record", str(mcap), "--foxglove", "0") as (env, stderr):
        said = stderr.read_text()
        found = re.search(r"Foxglove live view on ws://127\.0\.0\.1:(\d+)", said)
        assert found, said
        poses = receive_topic(int(found[1]), "/truth/pose", 3)
        assert [t for t, _ in poses] == sorted(t for t, _ in poses)
        host = subprocess.run([*ROBOT_HOST, "--bus", "1", "identify"], env=env,
                              capture_output=True, text=True)
        assert host.returncode == 0, host.stdout + host.stderr
    r = read_recording(mcap)
    # the other process's exchanges, decoded, beside the truth
    assert {e["module"] for e in r.json["/host/motor/identify"]} == {ord("M")}
    assert {e["module"] for e in r.json["/host/sensor/identify"]} == {ord("S")}
    assert len(r.times["/truth/pose"]) >= 3
    for topic, times in r.times.items():
        assert times == sorted(times), topic
