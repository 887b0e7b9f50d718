"""A driver that finds another module at its address raises a typed HostError, not a crash."""

from __future__ import annotations

import asyncio

import pytest

from emulator.aio import run
from host.aio import AsyncMotorController, AsyncProtocolClient, AsyncSensorModule
from host.drivers import MotorController, SensorModule
from host.errors import HostError, WrongModule
from host.link import ProtocolClient
from protocol import MOTOR_ADDRESS, SENSOR_ADDRESS, ModuleId
from tests.host.emu_helpers import make_emulator

# each driver pointed at the other module's address
SWAPPED = [
    (MotorController, AsyncMotorController, SENSOR_ADDRESS, ModuleId.MOTOR),
    (SensorModule, AsyncSensorModule, MOTOR_ADDRESS, ModuleId.SENSOR),
]


@pytest.mark.timeout(60)
@pytest.mark.parametrize(("sync_cls", "async_cls", "address", "expected"), SWAPPED)
def test_sync_driver_refuses_the_other_module(sync_cls: type, async_cls: type, address: int,
                                              expected: ModuleId) -> None:
    emu = make_emulator(seed=1)
    emu.run_for(0.3)  # boot
    with pytest.raises(WrongModule) as err:
        sync_cls(ProtocolClient(emu.bus, address, emu.clock)).start()
    assert isinstance(err.value, HostError)
    assert (err.value.address, err.value.expected_id) == (address, expected)
    assert f"device at 0x{address:02X} is a " in str(err.value)


@pytest.mark.timeout(60)
@pytest.mark.parametrize(("sync_cls", "async_cls", "address", "expected"), SWAPPED)
def test_async_driver_refuses_the_other_module(sync_cls: type, async_cls: type, address: int,
                                               expected: ModuleId) -> None:
    emu = make_emulator(seed=1)

    async def main() -> None:
        await asyncio.sleep(0.3)  # boot
        await async_cls(AsyncProtocolClient(emu.bus, address)).start()

    with pytest.raises(WrongModule) as err:
        run(main(), emu)
    assert (err.value.address, err.value.expected_id) == (address, expected)
