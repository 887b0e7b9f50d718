"""The sync drivers' reads of every tick, made without the plans' generators when the rules
say so (``ModuleDriver._ask_quiet``), give what running the plans gives: the same values,
reboots, refusals and bytes on the bus, through reboots, NACKs and corrupted answers."""

from __future__ import annotations

from typing import Any

import pytest

from emulator.bus import BusTap
from host.drivers import MotorController, SensorModule
from tests.host.emu_helpers import make_emulator, make_robot

FAST_GYRO = {"accel_fs_g": 2, "gyro_fs_dps": 2000, "odr_hz": 100}


class _Wire(BusTap):
    def __init__(self) -> None:
        self.records: list[tuple[int, bool, bytes]] = []

    def on_message(self, bus: Any, record: Any) -> None:
        self.records.append((record.addr, record.read, bytes(record.data)))


def _drive(plans: bool) -> tuple[list[Any], list[Any], list[tuple[int, bool, bytes]]]:
    emu = make_emulator(seed=4)
    for module, at_s in (("motor", 1.0), ("sensor", 1.5), ("motor", 2.5)):
        emu.faults.reset_module(module, at_s=at_s)
    emu.faults.nack(address=0x10, start_s=2.0, duration_s=0.2)
    emu.faults.corrupt(address=0x10, direction="response", rate=0.2)
    wire = emu.i2c.add_tap(_Wire()).records
    robot = make_robot(emu, imu_config=FAST_GYRO, watchdog_ms=300)
    robot.start()
    motor: MotorController = robot.motor
    sensors: SensorModule = robot.sensors
    out: list[Any] = []
    for _ in range(300):
        for read in (
            lambda: motor._run(motor.rules.call("SET_SPEED", {"speeds_mm_s": [100] * 4}))
            if plans else motor.ask("SET_SPEED", speeds_mm_s=[100] * 4),
            lambda: motor._run(motor.motor_rules.encoders()) if plans else motor.encoders(),
            lambda: sensors._run(sensors.sensor_rules.imu_sample(0)) if plans else sensors.imu_sample(0),
        ):
            try:
                out.append(read())
            except Exception as exc:  # a link error is a result too
                out.append(type(exc).__name__)
        emu.clock.sleep(0.01)
    counters = [(d.epoch, d.reboots, d.implausible, d.client.stats.as_dict()) for d in (motor, sensors)]
    return out, counters, wire


@pytest.mark.timeout(120)
def test_the_reads_without_the_plans_generators_are_the_plans() -> None:
    fast, plans = _drive(plans=False), _drive(plans=True)
    assert fast[1] == plans[1]
    assert fast[0] == plans[0]
    assert fast[2] == plans[2]
    assert fast[1][0][1] >= 2 and fast[1][1][1] >= 1  # the reboots happened and were seen
