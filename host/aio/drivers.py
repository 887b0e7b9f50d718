"""Async module drivers over ``AsyncProtocolClient``.

They run the sync drivers' rules (``host.drivers.rules``: reboot detection and
reconfiguration, GET_ENCODERS' plausibility, GET_IMU's sample counter), awaiting each
command the rules ask for (``_run``) with the event loop's time as the host time, and
return the same values (``Identity``, ``ModuleStatus``, ``RawImu``, ``DriveState``,
``EncoderReading``). The rules' state (``epoch``, ``reboots``, ``implausible``,
``imu_config``...) reads through the driver. The battery monitor runs the sync
``BatteryMonitor`` itself (one combined ``i2c_rdwr`` per channel, no ready time to wait).
"""

from __future__ import annotations

import asyncio
from collections.abc import Mapping, Sequence
from typing import Any

from host.drivers.battery import BatteryMonitor, BatteryReading
from host.drivers.rules import CALL, ModuleRules, MotorRules, Plan, SensorModuleRules, T
from host.drivers.values import DriveState, Identity, ModuleStatus, RawImu
from host.link import Bus
from host.link.aio import AsyncProtocolClient
from host.motion.interfaces import EncoderReading
from host.robot_constants import BATTERY_ADC_ADDRESS
from protocol import DEFAULT_WATCHDOG_MS


class AsyncModuleDriver:
    def __init__(self, client: AsyncProtocolClient, rules: ModuleRules | None = None) -> None:
        self.client = client
        self.rules = rules or ModuleRules(client.address, client.note_rejected)

    def __getattr__(self, name: str) -> Any:
        if name == "rules":  # not set yet (a copy being built): no rules to read through
            raise AttributeError(name)
        return getattr(self.rules, name)  # the rules' state: epoch, reboots, imu_config...

    async def _run(self, plan: Plan[T]) -> T:
        """Do what the rules' ``plan`` asks, awaiting each command; its value."""
        loop = asyncio.get_running_loop()
        result: Any = None
        error: Exception | None = None
        try:
            while True:
                if error is None:
                    action, arg = plan.send(result)
                else:  # the rules decide what an error means
                    action, arg = plan.throw(error)
                    error = None
                if action == CALL:
                    try:
                        result = await self.client.ask(arg[0], arg[1])
                    except Exception as exc:
                        error = exc
                else:
                    result = loop.time()
        except StopIteration as stop:
            value: T = stop.value
            return value

    async def call(self, name: str, **fields: Any) -> dict[str, Any]:
        return await self._run(self.rules.call_fields(name, fields))

    async def ask(self, name: str, **fields: Any) -> Any:
        return await self._run(self.rules.call(name, fields))

    async def identify(self) -> Identity:
        return await self._run(self.rules.identify())

    async def status(self) -> ModuleStatus:
        return await self._run(self.rules.status())

    async def check_reboot(self) -> bool:
        return await self._run(self.rules.check_reboot())

    async def observe_uptime(self, uptime_ms: int) -> None:
        await self._run(self.rules.observe_uptime(uptime_ms))

    async def start(self) -> Identity:
        return await self._run(self.rules.start())

    async def initialise(self) -> None:
        """Put the module's configuration in place (after start and after every reboot)."""
        await self._run(self.rules.initialise())


class AsyncMotorController(AsyncModuleDriver):
    def __init__(self, client: AsyncProtocolClient, watchdog_ms: int = DEFAULT_WATCHDOG_MS) -> None:
        self.motor_rules = MotorRules(client.address, client.note_rejected, watchdog_ms)
        super().__init__(client, self.motor_rules)

    async def set_speed(self, speeds_mm_s: Sequence[int]) -> None:
        await self.ask("SET_SPEED", speeds_mm_s=[int(s) for s in speeds_mm_s])

    async def coast(self) -> None:
        await self.ask("COAST")

    async def brake(self) -> None:
        await self.ask("BRAKE")

    async def read_encoders(self) -> EncoderReading:
        ts, counts = await self._run(self.motor_rules.encoders())
        return EncoderReading(counts, ts, self.rules.epoch)

    async def drive(self) -> DriveState:
        r = await self.ask("GET_DRIVE")
        return DriveState(r.mode, r.alert, r.duties_permille, r.motor_supply_mv)


class AsyncSensorModule(AsyncModuleDriver):
    def __init__(self, client: AsyncProtocolClient, imu_config: Mapping[str, int] | None = None) -> None:
        self.sensor_rules = SensorModuleRules(client.address, client.note_rejected, imu_config)
        super().__init__(client, self.sensor_rules)

    async def imu_raw(self, unit: int = 0) -> RawImu:
        seq, accel, gyro = await self._run(self.sensor_rules.imu_sample(unit))
        return RawImu(seq, accel, gyro)

    async def proximity(self) -> tuple[int, list[int]]:
        r = await self.ask("GET_PROXIMITY")
        return r.valid, list(r.counts)


class AsyncBatteryMonitor:
    """The AS1540 pack monitor; each read is the sync ``BatteryMonitor.read`` (four short
    combined transactions), inline or, with ``offload``, in the default executor."""

    def __init__(self, bus: Bus, address: int = BATTERY_ADC_ADDRESS, *, offload: bool = False) -> None:
        self.sync = BatteryMonitor(bus, address)
        self.offload = offload

    async def read(self) -> BatteryReading:
        if self.offload:
            return await asyncio.get_running_loop().run_in_executor(None, self.sync.read)
        reading = self.sync.read()
        await asyncio.sleep(0)  # a read is a yield point, as it is with offload
        return reading
