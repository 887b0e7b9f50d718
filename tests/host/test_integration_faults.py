"""Host link layer against the whole emulated robot with faults forced through the bus taps."""

from __future__ import annotations

import math

import pytest

from host.motion.script import DelayMs, Forward, Left
from tests.host.emu_helpers import TruthRecorder, make_emulator, make_faults, make_robot

MOTOR, SENSOR = 0x10, 0x11


@pytest.fixture
def emu():  # type: ignore[no-untyped-def]
    return make_emulator(seed=3)


def _started(emu, **kwargs):  # type: ignore[no-untyped-def]
    robot = make_robot(emu, **kwargs)
    robot.start()
    robot.calibrate(200)
    return robot


def test_corrupted_responses_during_a_run_are_reread(emu) -> None:  # type: ignore[no-untyped-def]
    robot = _started(emu)
    faults = make_faults(emu)
    for addr in (MOTOR, SENSOR):
        faults.corrupt(addr, direction="response", rate=0.05, bits=1, start_s=emu.clock.now())
    rec = TruthRecorder(emu)
    robot.run([Forward(400.0, 100.0), Left(90.0, 100.0)], on_tick=rec)
    stats = robot.link_stats()
    assert stats["motor"].rereads > 0 and stats["sensor"].rereads > 0
    assert stats["motor"].resends == stats["sensor"].resends == 0
    # a corrupted encoder or gyro value acted on would show as a jump in the estimate
    heading_err, pos_err = rec.window_errors(10.0)
    assert heading_err < 5.0 and pos_err < 0.05


def test_busy_module_is_retried(emu) -> None:  # type: ignore[no-untyped-def]
    robot = _started(emu)
    make_faults(emu).slow_module("sensor", factor=8.0, at_s=emu.clock.now())
    emu.clock.sleep(0.01)
    robot.sensors.imu_raw()
    assert robot.sensors.client.stats.busy_retries > 0


@pytest.mark.parametrize(("module", "driver"), [("motor", "motor"), ("sensor", "sensors")])
def test_module_reset_mid_run_is_reinitialised(emu, module: str, driver: str) -> None:  # type: ignore[no-untyped-def]
    robot = _started(emu, imu_config={"accel_fs_g": 4, "gyro_fs_dps": 500, "odr_hz": 100},
                     watchdog_ms=800)
    faults = make_faults(emu)
    faults.reset_module(module, at_s=emu.clock.now() + 2.0)
    rec = TruthRecorder(emu)
    robot.run([Forward(500.0, 100.0), DelayMs(300.0)], on_tick=rec)
    drv = getattr(robot, driver)
    assert drv.reboots == 1
    # the configuration the host depends on is back in place
    cfg = robot.sensors.get_imu_config()
    assert (cfg.accel_fs_g, cfg.gyro_fs_dps, cfg.odr_hz) == (4, 500, 100)
    assert emu.modules["motor_controller"].watchdog_ms == 800
    # and the run still ended where it should, the estimate with it
    x0, y0, _ = rec.samples[0].truth
    x1, y1, _ = rec.samples[-1].truth
    assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(0.5, abs=0.05)
    _, pos_err = rec.window_errors(10.0)
    assert pos_err < 0.05
