"""robot-conformance as an unchanged program on the emulated /dev/i2c-1 (robot-emu exec)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.emulator.devnode.conftest import needs_umockdev

REPO = Path(__file__).resolve().parents[3]
SCRIPT = Path(sys.executable).with_name("robot-conformance")
needs_script = pytest.mark.skipif(not SCRIPT.exists(),
                                  reason="robot-conformance not installed next to python")
TIMING = ("sensor.ready.busy_before", "motor.reset.deadline", "sensor.reset.after_read",
          "motor.reset.after_read", "sensor.reset.deadline")


def conformance_under_exec(*args: str) -> tuple[subprocess.CompletedProcess[str], dict]:
    env = {**os.environ, "PATH": f"{SCRIPT.parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    proc = subprocess.run(
        [sys.executable, "-m", "emulator.cli", "exec", "--", "robot-conformance", "--bus", "1",
         "--json", "--no-progress", *args],
        capture_output=True, text=True, timeout=170, cwd=REPO, env=env)
    try:
        return proc, json.loads(proc.stdout)
    except ValueError:
        pytest.fail(f"no JSON report (exit {proc.returncode})\nstdout:\n{proc.stdout}\n"
                    f"stderr:\n{proc.stderr}")


@needs_umockdev
@needs_script
@pytest.mark.timeout(180)
def test_robot_conformance_passes_through_the_emulated_dev_i2c_1(tmp_path):
    junit = tmp_path / "c.xml"
    proc, data = conformance_under_exec("--junit", str(junit))
    failed = [r for r in data["results"] if r["status"] == "fail"]
    assert proc.returncode == 0 and not failed, failed or proc.stderr
    assert data["target"] == "/dev/i2c-1"
    assert data["options"]["clock"] == "virtual"
    assert data["summary"]["fail"] == 0
    got = {f"{r['module']}.{r['check']}": r for r in data["results"]}
    for name in ("motor.validation.bad_value", "sensor.validation.command_length",
                 "motor.exchange.padding", "sensor.commands.response_size", "adc.adc.result_format"):
        assert got[name]["status"] == "pass", got[name]
    # under exec the timing rules are measured on the served robot's own clock: exact, so
    # they pass however loaded the machine is (a skip here would hide a module's fault)
    for name in TIMING:
        assert got[name]["status"] == "pass", got[name]
    # and as exactly as in process: every verdict the same, the timing figures too
    inproc = subprocess.run([str(SCRIPT), "--emulated", "--json", "--no-progress"],
                            capture_output=True, text=True, timeout=170, cwd=REPO)
    want = {f"{r['module']}.{r['check']}": r for r in json.loads(inproc.stdout)["results"]}
    assert {k: r["status"] for k, r in got.items()} == {k: r["status"] for k, r in want.items()}
    for name in TIMING:
        assert got[name]["seen"] == want[name]["seen"], (got[name], want[name])
    assert junit.exists()


@pytest.mark.parametrize("choice", ["robot", "auto"])
def test_the_clock_of_a_real_bus(monkeypatch, choice):
    import click

    from host.clock import SystemClock
    from host.conformance.cli import _clock

    monkeypatch.delenv("ROBOT_EMU_CONTROL", raising=False)
    if choice == "auto":  # not served: the system clock
        assert isinstance(_clock(choice), SystemClock)
        return
    with pytest.raises(click.ClickException, match="--clock robot: no served robot: "
                                               "ROBOT_EMU_CONTROL is not set"):
        _clock(choice)
    assert isinstance(_clock("system"), SystemClock)


def test_the_clock_option_is_for_a_real_bus():
    from click.testing import CliRunner

    from host.conformance.cli import main

    r = CliRunner().invoke(main, ["--emulated", "--clock", "system"])
    assert r.exit_code == 2 and "--clock is for --bus" in r.output, r.output
