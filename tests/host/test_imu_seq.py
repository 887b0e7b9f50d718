"""A sensor-module reboot nobody saw (no NACK, no status poll) is found from GET_IMU's
sample counter, by the sync and the async driver alike (``host.drivers.imu_seq``)."""

from __future__ import annotations

import asyncio

import pytest

from host.aio import AsyncProtocolClient, AsyncSensorModule
from host.drivers.imu_seq import SeqWatch
from host.drivers.sensors import SensorModule
from host.link import ProtocolClient
from protocol import SENSOR_ADDRESS
from tests.host.emu_helpers import make_emulator

CONFIG = {"accel_fs_g": 2, "gyro_fs_dps": 2000, "odr_hz": 100}  # not the module's default


@pytest.mark.parametrize("last, now, expected", [
    ((100, 1.0), (200, 2.0), False),     # 100 samples in 1 s at 100 Hz
    ((100, 1.0), (250, 2.0), False),     # within the margin
    ((100, 1.0), (260, 2.0), True),      # beyond 1.5x + 5
    ((65530, 1.0), (10, 1.1), False),    # the u16 wrap is an advance of 16
    ((500, 1.0), (3, 1.2), True),        # started again from zero
])
def test_seq_watch_rule(last: tuple[int, float], now: tuple[int, float], expected: bool) -> None:
    w = SeqWatch()
    assert not w.restarted(0, last[0], last[1], 100)
    assert w.restarted(0, now[0], now[1], 100) is expected
    assert not w.restarted(1, 0, now[1], 100)  # each unit on its own


@pytest.mark.timeout(60)
@pytest.mark.parametrize("reset", [True, False])
def test_sync_driver_sees_an_unseen_reboot_from_seq(reset: bool) -> None:
    emu = make_emulator()
    drv = SensorModule(ProtocolClient(emu.bus, SENSOR_ADDRESS, emu.clock), imu_config=CONFIG)
    emu.clock.sleep(0.3)
    drv.start()
    emu.clock.sleep(5.0)  # a counter far from zero: a restart shows as going back
    for _ in range(3):
        drv.imu_raw(0)
        emu.clock.sleep(0.01)
    if reset:
        emu.faults.reset_module("sensor", at_s=emu.clock.now() + 0.05)
    emu.clock.sleep(1.0)  # the boot ends long before the next read: no NACK to notice
    drv.imu_raw(0)
    assert drv.reboots == int(reset)
    assert emu.modules["sensor_module"].gyro_fs_dps == 2000  # configured again after it


@pytest.mark.timeout(60)
@pytest.mark.parametrize("reset", [True, False])
def test_async_driver_sees_an_unseen_reboot_from_seq(reset: bool) -> None:
    from emulator.aio import VirtualTimeLoop

    emu = make_emulator()
    drv = AsyncSensorModule(AsyncProtocolClient(emu.bus, SENSOR_ADDRESS), imu_config=CONFIG)

    async def main() -> None:
        await asyncio.sleep(0.3)
        await drv.start()
        await asyncio.sleep(5.0)
        for _ in range(3):
            await drv.imu_raw(0)
            await asyncio.sleep(0.01)
        if reset:
            emu.faults.reset_module("sensor", at_s=asyncio.get_running_loop().time() + 0.05)
        await asyncio.sleep(1.0)
        await drv.imu_raw(0)

    loop = VirtualTimeLoop(clock=emu.clock)
    try:
        loop.run_until_complete(main())
    finally:
        loop.close()
    assert drv.reboots == int(reset)
    assert emu.modules["sensor_module"].gyro_fs_dps == 2000
