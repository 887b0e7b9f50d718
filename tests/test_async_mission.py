"""docs/examples/async_mission.py: motion + battery monitor + proximity stop, in virtual time."""

from __future__ import annotations

import importlib.util
import json
import pathlib
import sys

import pytest

from emulator import Emulator
from emulator.aio import run

PATH = pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples" / "async_mission.py"
spec = importlib.util.spec_from_file_location("async_mission", PATH)
assert spec is not None and spec.loader is not None
example = importlib.util.module_from_spec(spec)
sys.modules["async_mission"] = example  # dataclasses look their module up
spec.loader.exec_module(example)


def _fly(emu: Emulator, **kw):  # type: ignore[no-untyped-def]
    emu.run_for(0.3)
    result = run(example.mission(emu.bus, **kw), emu)
    forward_m_s, _ = emu.truth.velocity_m_s
    return result, emu.truth.pose, abs(forward_m_s)


@pytest.mark.timeout(120)
def test_short_mission_completes_and_stops_the_robot() -> None:
    result, (x_m, _, _), speed = _fly(Emulator(seed=1), distance_mm=400.0)
    assert (result.outcome, result.reason) == ("completed", None)
    assert result.distance_mm >= 400.0
    assert 0.35 < x_m < 0.5  # from the middle of the room, heading +x
    assert speed < 0.005  # braked, then coasting at rest


@pytest.mark.timeout(120)
def test_wall_ahead_stops_the_robot_before_it() -> None:
    result, (x_m, _, _), speed = _fly(Emulator(seed=1), distance_mm=5000.0)
    assert result.outcome == "aborted" and result.reason.startswith("obstacle")
    assert 1.0 < x_m < 2.0 - 0.1  # the wall is at x = 2 m; the body stays clear of it
    assert speed < 0.005


@pytest.mark.timeout(120)
def test_undervoltage_aborts_before_the_cutoff() -> None:
    emu = Emulator(seed=1)
    emu.faults.battery_profile([(0.0, 11.1), (2.0, 11.1), (4.0, 9.5)])
    result, _, speed = _fly(emu, distance_mm=5000.0)
    assert result.outcome == "aborted" and result.reason.startswith("undervoltage")
    assert 9.3 < result.pack_v < 10.0  # seen by the monitor before the 9.3 V cutoff
    assert speed < 0.005


@pytest.mark.timeout(120)
def test_the_one_command(capsys: pytest.CaptureFixture[str]) -> None:
    outcome = example.main(["--distance-mm", "300", "--seed", "2"])
    printed = json.loads(capsys.readouterr().out)
    assert printed["outcome"] == outcome.outcome == "completed"
    assert printed["distance_mm"] >= 300.0


def test_a_missing_bus_is_one_line_saying_how_to_get_one(monkeypatch: pytest.MonkeyPatch) -> None:
    import smbus2

    def absent(self: object, bus: int) -> None:
        raise FileNotFoundError(2, "No such file or directory", f"/dev/i2c-{bus}")

    monkeypatch.setattr(smbus2.SMBus, "open", absent)
    with pytest.raises(SystemExit) as exit_info:
        example.main(["--bus", "7"])
    message = str(exit_info.value.code)
    assert message.startswith("async_mission: no /dev/i2c-7: ") and "\n" not in message
    assert "robot-emu exec -- python docs/examples/async_mission.py --bus 7" in message
