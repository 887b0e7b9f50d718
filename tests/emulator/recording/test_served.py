"""``serve --record/--foxglove``'s recording: what a user sees when it cannot start."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path
from types import SimpleNamespace

import click
import pytest

from emulator.emulator import Emulator
from emulator.recording.served import served_recording

pytestmark = pytest.mark.timeout(120)
REPO = Path(__file__).resolve().parents[3]


def _robot(emu=None):
    return SimpleNamespace(emulator=emu, lock=threading.Lock())


def test_nothing_asked_records_nothing():
    with served_recording(_robot(), None, None) as session:
        assert session is None


def test_a_robot_without_an_emulator_cannot_be_recorded(tmp_path):
    with pytest.raises(click.ClickException, match="need an emulated robot"):
        with served_recording(_robot(), str(tmp_path / "x.mcap"), None):
            pass


_WITHOUT_SDK = """
import sys, threading
from types import SimpleNamespace
sys.modules["foxglove"] = None  # as if foxglove-sdk were not installed: its import fails
import click
from emulator.emulator import Emulator
from emulator.recording.served import served_recording
robot = SimpleNamespace(emulator=Emulator(seed=1), lock=threading.Lock())
try:
    with served_recording(robot, sys.argv[1], None):
        pass
except click.ClickException as e:
    print(e.message)
"""


def test_a_missing_sdk_names_the_install(tmp_path):
    # a fresh interpreter: the compiled build keeps a module it imported once
    out = subprocess.run([sys.executable, "-c", _WITHOUT_SDK, str(tmp_path / "x.mcap")],
                         capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "recordings need foxglove-sdk: pip install -e '.[record]'" in out.stdout, out.stdout


def test_a_file_that_cannot_be_written_is_named(tmp_path):
    path = tmp_path / "no" / "such" / "dir" / "x.mcap"
    with pytest.raises(click.ClickException, match="cannot write the recording"):
        with served_recording(_robot(Emulator(seed=1)), str(path), None):
            pass


def test_a_recording_that_starts_is_closed_with_the_block(tmp_path):
    path = tmp_path / "x.mcap"
    with served_recording(_robot(Emulator(seed=1)), str(path), None) as session:
        assert session is not None and session.port is None
    assert session.counts and path.stat().st_size > 0
