"""The demand-driven sensor module answers exactly what the eager one does (docs/sensors.md).

Each mission runs twice with one seed, eager (the module's ``eager`` switch) and demand-driven, and
compares every byte on the host bus (a pcap of it, or every response read) and the
``robot-emu run --json`` report.
"""

from __future__ import annotations

import io
import random
from pathlib import Path
from typing import Any

import pytest

import protocol
from emulator import Emulator
from emulator.capture import PcapCapture
from emulator.experiments.rig import FaultSpec, HostRig
from emulator.experiments.run import run_job
from protocol import Module

EAGER, LAZY = True, False
SENSOR = protocol.MODULE_ADDRESS[Module.SENSOR]
MOTOR = protocol.MODULE_ADDRESS[Module.MOTOR]
# ordinary sensor faults, and a module reset in the middle of them
SENSOR_FAULTS: tuple[FaultSpec, ...] = (
    ("sensor_stuck", {"chip": "l3gd20_0", "start_s": 1.3, "duration_s": 1.1}),
    ("sensor_bias", {"chip": "lis3dh_0", "bias": (0.02, -0.01, 0.0), "at_s": 2.05}),
    ("sensor_bias", {"chip": "max21000_1", "bias": (0.5, 0.0, -0.5), "at_s": 1.0}),
    ("chip_fail", {"chip": "lis3dh_1", "start_s": 2.5, "duration_s": 0.7}),
    ("chip_fail", {"chip": "vcnl4020_3", "start_s": 1.5, "duration_s": 1.0}),
    ("branch_stuck_closed", {"sensor": 7, "at_s": 3.3}),
    ("reset_module", {"module": "sensor", "at_s": 4.2}),
)
SHORT_SCRIPT = "FORWARD(300, 100)\nDELAY_MS(300)\nLEFT(90, 100)\nFORWARD(150, 80)\nSTOP()\n"


@pytest.fixture
def eager_rigs(monkeypatch: pytest.MonkeyPatch) -> Any:
    """``set(eager)``: whether the robots ``run_job`` builds from now on sample eagerly."""
    init = HostRig.__init__
    mode = {"eager": False}

    def build(self: HostRig, *args: Any, **kwargs: Any) -> None:
        init(self, *args, **kwargs)
        self.emu.modules["sensor_module"].eager = mode["eager"]

    monkeypatch.setattr(HostRig, "__init__", build)
    return lambda eager: mode.update(eager=eager)


def _report(eager: bool, tmp_path: Path, name: str, script: Path | None = None,
            faults: tuple[FaultSpec, ...] = (), *, rigs: Any) -> tuple[dict[str, Any], bytes]:
    pcap = tmp_path / f"{name}.pcap"
    rigs(eager)
    report, _rec = run_job(None, seed=7, script=script, faults=faults, capture=pcap)
    for key in ("wall_time_s", "realtime_factor", "scenario", "capture"):
        report.pop(key, None)
    return report, pcap.read_bytes()


@pytest.mark.timeout(300)
def test_default_mission_same_report_and_bus_bytes(tmp_path: Path, eager_rigs: Any) -> None:
    eager = _report(EAGER, tmp_path, "eager", rigs=eager_rigs)
    lazy = _report(LAZY, tmp_path, "lazy", rigs=eager_rigs)
    assert lazy[0] == eager[0]
    assert lazy[1] == eager[1]


@pytest.mark.timeout(300)
def test_mission_with_sensor_faults_and_a_module_reset(tmp_path: Path, eager_rigs: Any) -> None:
    script = tmp_path / "short.txt"
    script.write_text(SHORT_SCRIPT)
    eager = _report(EAGER, tmp_path, "eager", script, SENSOR_FAULTS, rigs=eager_rigs)
    lazy = _report(LAZY, tmp_path, "lazy", script, SENSOR_FAULTS, rigs=eager_rigs)
    assert lazy[0]["faults"] == eager[0]["faults"] and lazy[0]["faults"]
    assert lazy == eager


def _robot(eager: bool, seed: int, scenario: dict[str, Any] | None = None) -> Emulator:
    emu = Emulator(scenario, seed=seed)
    emu.modules["sensor_module"].eager = eager
    return emu


def _ask(emu: Emulator, addr: int, name: str, wait_s: float, **fields: Any) -> bytes:
    cmd = protocol.command(name)
    try:
        emu.i2c.write(addr, protocol.request(name, **fields))
        emu.clock.sleep(wait_s)
        return emu.i2c.read(addr, cmd.response_frame_size)
    except OSError:  # NACK: the module is booting
        return b"NACK"


_READS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("GET_IMU", {"unit": 0}), ("GET_IMU", {"unit": 1}), ("GET_GYRO_AUX", {"unit": 0}),
    ("GET_GYRO_AUX", {"unit": 1}), ("GET_MAG", {}), ("GET_TEMPERATURE", {}),
    ("GET_PROXIMITY", {}), ("GET_AMBIENT", {}), ("GET_DIGITAL", {}), ("GET_PRESENCE", {}),
    ("GET_IMU_CONFIG", {}), ("GET_STATUS", {}), ("GET_ERRORS", {}),
)


def _odd_moments(eager: bool, seed: int) -> tuple[list[bytes], bytes]:
    """Every sensor command at irregular times while the robot drives and turns, with
    chip faults, an IMU reconfiguration and a RESET command on the way."""
    # a box the front sensors see come close (the robot passes through it: no collisions)
    emu = _robot(eager, seed, {"arena": {"boxes": [{"x_min_m": 0.32, "y_min_m": -0.3,
                                                    "x_max_m": 0.6, "y_max_m": 0.3}]}})
    for kind, params in SENSOR_FAULTS[:-1]:
        emu.faults.apply(kind, params)
    pcap = io.BytesIO()
    cap = PcapCapture(pcap).attach(emu.i2c)
    rnd = random.Random(seed)
    out: list[bytes] = []
    emu.run_for(0.3)
    out.append(_ask(emu, MOTOR, "SET_SPEED", 1e-4, speeds_mm_s=[90, 90, 160, 160]))
    steps = 0
    while emu.clock.now() < 5.5:
        emu.clock.sleep(rnd.uniform(0.0, 0.037))
        name, fields = rnd.choice(_READS)
        out.append(_ask(emu, SENSOR, name, rnd.uniform(5e-5, 3e-3), **fields))
        steps += 1
        if steps == 40:
            out.append(_ask(emu, SENSOR, "SET_IMU_CONFIG", 1e-4, accel_fs_g=4, gyro_fs_dps=500,
                            odr_hz=200))
        if steps == 90:
            out.append(_ask(emu, MOTOR, "SET_SPEED", 1e-4, speeds_mm_s=[-50, -50, 50, 50]))
        if steps == 150:
            out.append(_ask(emu, SENSOR, "RESET", 1e-4))
    cap.close()
    return out, pcap.getvalue()


@pytest.mark.timeout(300)
@pytest.mark.parametrize("seed", [11, 12])
def test_every_sensor_command_at_odd_moments_same_bytes(seed: int) -> None:
    eager, eager_pcap = _odd_moments(EAGER, seed)
    lazy, lazy_pcap = _odd_moments(LAZY, seed)
    assert len(lazy) > 200
    prox = [protocol.parse_response("GET_PROXIMITY", r)["counts"][1] for r in eager
            if r[:1] == bytes((protocol.command("GET_PROXIMITY").code,))]
    assert max(prox) > 100 + min(prox)  # the readings move with the pose
    assert lazy == eager
    assert lazy_pcap == eager_pcap


def test_the_switch_selects_the_eager_model() -> None:
    fw = Emulator(seed=1).modules["sensor_module"]
    assert fw.eager is False and fw.sweep.eager is False
    fw.eager = True
    assert fw.eager is True and fw.sweep.eager is True


def test_switching_modes_mid_run_changes_no_byte() -> None:
    """Deferred samples taken before a switch to eager are computed as they were taken."""
    runs = []
    for switch in (False, True):
        emu = Emulator(seed=3)
        fw = emu.modules["sensor_module"]
        emu.run_for(0.5)
        _ask(emu, MOTOR, "SET_SPEED", 1e-4, speeds_mm_s=[80, 80, 140, 140])
        out = []
        for step in range(60):
            emu.run_for(0.013 * (1 + step % 3))
            if switch and step % 20 == 10:
                fw.eager = not fw.eager
            out += [_ask(emu, SENSOR, name, 1e-4, **fields) for name, fields in _READS[:8]]
        runs.append(out)
    assert runs[0] == runs[1]


@pytest.mark.parametrize("how", ["command", "power"])
def test_a_reset_mid_sweep_leaves_one_sweep_running(how: str) -> None:
    """The sweep queues its one step event again and again: a module reset or a power cycle
    in the middle of a sweep stops it, and the sweep of the new boot runs alone, as in eager."""
    out = []
    for eager in (EAGER, LAZY):
        emu = _robot(eager, 5)
        fw = emu.modules["sensor_module"]
        emu.run_for(0.5)
        while fw.sweep._pos in (0, 11):  # stop between two steps of one sweep
            emu.run_for(0.0007)
        old = fw.sweep
        if how == "command":
            out.append(_ask(emu, SENSOR, "RESET", 1e-4))
        else:
            fw.power_off()
            emu.run_for(0.05)
            fw.power_on()
        sweeps_at_reset = old.sweeps
        emu.run_for(1.0)
        assert fw.sweep is not old and old.sweeps == sweeps_at_reset
        assert 7 <= fw.sweep.sweeps <= 10  # 10 Hz from the boot 200 ms after the reset
        out += [_ask(emu, SENSOR, name, 1e-4, **fields) for name, fields in _READS]
        out.append(repr((fw.sweep.sweeps, fw.sweep.valid, fw.sweep.corrupt_reads, fw.bus_errors)).encode())
    half = len(out) // 2
    assert out[:half] == out[half:]


def test_get_imu_leaves_the_aux_gyro_deferred_and_exact() -> None:
    """GET_IMU decodes the unit's accelerometer and gyro only; the MAX21000's sample, asked for
    later by GET_GYRO_AUX, still has the bytes the eager model gives."""
    runs = []
    for eager in (EAGER, LAZY):
        emu = _robot(eager, 9)
        emu.run_for(0.4)
        _ask(emu, MOTOR, "SET_SPEED", 1e-4, speeds_mm_s=[60, 60, 120, 120])
        out = []
        for step in range(40):
            emu.run_for(0.004 + 0.003 * (step % 5))
            out.append(_ask(emu, SENSOR, "GET_IMU", 1e-4, unit=step % 2))
            if step % 7 == 3:
                out.append(_ask(emu, SENSOR, "GET_GYRO_AUX", 1e-4, unit=(step // 7) % 2))
        runs.append(out)
    assert runs[0] == runs[1]
