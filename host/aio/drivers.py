"""Async module drivers over ``AsyncProtocolClient``.

Each method awaits one command and builds the same value as its sync twin in
``host.drivers``, from the same types and helpers (``Identity``,
``ModuleStatus``, ``ImuConfig``, ``RawImu``, ``DriveState``, ``uptime_went_back``);
the battery monitor runs the sync ``BatteryMonitor`` itself (one combined
``i2c_rdwr`` per channel, no ready time to wait).

Reboot detection follows host.drivers.base: a GET_STATUS whose uptime went back
(the u32 wrap excepted) or whose reset cause changed is a reboot; it is checked
after a NACK, when GET_ENCODERS' timestamp goes back and when GET_IMU's sample counter
restarts (``host.drivers.imu_seq``), and answered with
``epoch += 1`` and ``initialise()`` again. GET_ENCODERS readings pass the sync driver's
plausibility rules (``host.plausibility.EncoderCheck``, one implementation).
"""

from __future__ import annotations

import asyncio
from collections.abc import Mapping, Sequence
from typing import Any

from host.aio.link import AsyncProtocolClient
from host.drivers.base import Identity, ModuleStatus
from host.drivers.battery import BatteryMonitor, BatteryReading
from host.drivers.imu_seq import SeqWatch
from host.drivers.motor import DEFAULT_WATCHDOG_MS, DriveState, MotorController
from host.drivers.sensors import ImuConfig, RawImu, SensorModule
from host.errors import RetriesExhausted, WrongModule
from host.link import Bus, NoAcknowledge
from host.motion.interfaces import EncoderReading
from host.plausibility import IMPLAUSIBLE_RETRIES, PLAUSIBLE, WENT_BACK, EncoderCheck, EncoderSample
from host.robot_constants import BATTERY_ADC_ADDRESS, DEFAULT_IMU_CONFIG
from host.uptime import uptime_floor_ms, uptime_went_back


class AsyncModuleDriver:
    EXPECTED_MODULE_ID: int = 0

    def __init__(self, client: AsyncProtocolClient) -> None:
        self.client = client
        self.epoch = 0
        self.reboots = 0
        self._last_status: ModuleStatus | None = None
        self._last_uptime_ms: int | None = None
        self._last_uptime_t = 0.0
        self._suspect = False

    async def call(self, name: str, **fields: Any) -> dict[str, Any]:
        try:
            r = await self.client.call(name, **fields)
        except NoAcknowledge:
            self._suspect = True
            raise
        if self._suspect and name != "GET_STATUS":
            self._suspect = False
            await self.check_reboot()
        return r

    async def identify(self) -> Identity:
        return Identity(**await self.call("IDENTIFY"))

    async def status(self) -> ModuleStatus:
        st = ModuleStatus(**await self.call("GET_STATUS"))
        last = self._last_status
        floor = self._uptime_floor_ms()
        rebooted = last is not None and (
            st.reset_cause != last.reset_cause
            or (floor is not None and uptime_went_back(st.uptime_ms, floor))
        )
        self._last_status = st
        self._remember_uptime(st.uptime_ms)
        self._suspect = False
        if rebooted:
            self.epoch += 1
            self.reboots += 1
            await self.initialise()
        return st

    async def check_reboot(self) -> bool:
        before = self.reboots
        await self.status()
        return self.reboots != before

    # the sync drivers' rule (host.drivers.base): behind the uptime the module must have by now
    def _uptime_floor_ms(self) -> int | None:
        return uptime_floor_ms(self._last_uptime_ms, self._last_uptime_t,
                               asyncio.get_running_loop().time())

    def _remember_uptime(self, uptime_ms: int) -> None:
        self._last_uptime_ms = uptime_ms
        self._last_uptime_t = asyncio.get_running_loop().time()

    async def observe_uptime(self, uptime_ms: int) -> None:
        floor = self._uptime_floor_ms()
        if floor is not None and uptime_went_back(uptime_ms, floor):
            await self.check_reboot()
        else:
            self._remember_uptime(uptime_ms)

    async def start(self) -> Identity:
        ident = await self.identify()
        if self.EXPECTED_MODULE_ID and ident.module != self.EXPECTED_MODULE_ID:
            raise WrongModule(self.client.address, ident.module_name, self.EXPECTED_MODULE_ID)
        await self.status()
        await self.initialise()
        return ident

    async def initialise(self) -> None:
        """Put the module's configuration in place (after start and after every reboot)."""


class AsyncMotorController(AsyncModuleDriver):
    EXPECTED_MODULE_ID = MotorController.EXPECTED_MODULE_ID

    def __init__(self, client: AsyncProtocolClient, watchdog_ms: int = DEFAULT_WATCHDOG_MS) -> None:
        super().__init__(client)
        self.watchdog_ms = watchdog_ms
        self.encoder_check = EncoderCheck()
        self.implausible = 0

    async def initialise(self) -> None:
        await self.call("SET_WATCHDOG", timeout_ms=self.watchdog_ms)

    async def set_speed(self, speeds_mm_s: Sequence[int]) -> None:
        await self.call("SET_SPEED", speeds_mm_s=[int(s) for s in speeds_mm_s])

    async def coast(self) -> None:
        await self.call("COAST")

    async def brake(self) -> None:
        await self.call("BRAKE")

    async def read_encoders(self) -> EncoderReading:
        """The sync driver's ``encoders``: the same ``host.plausibility`` rules, awaited."""
        now = asyncio.get_running_loop().time
        for _ in range(IMPLAUSIBLE_RETRIES + 1):
            t0 = now()
            r = await self.call("GET_ENCODERS")
            s = EncoderSample(self.epoch, r["timestamp_ms"], tuple(r["counts"]), t0, now())
            verdict = self.encoder_check.judge(s)
            if verdict == WENT_BACK:
                verdict = PLAUSIBLE if await self.check_reboot() else verdict
            if verdict == PLAUSIBLE:
                break
            self.implausible += 1
            self.client.note_rejected("GET_ENCODERS", r)
        else:
            raise RetriesExhausted(self.client.address, "GET_ENCODERS",
                                   f"{IMPLAUSIBLE_RETRIES + 1} readings no wheel could produce")
        await self.observe_uptime(s.timestamp_ms)
        self.encoder_check.accept(s.with_epoch(self.epoch))
        c = s.counts
        return EncoderReading((c[0], c[1], c[2], c[3]), s.timestamp_ms, self.epoch)

    async def drive(self) -> DriveState:
        r = await self.call("GET_DRIVE")
        return DriveState(r["mode"], r["alert"], tuple(r["duties_permille"]), r["motor_supply_mv"])


class AsyncSensorModule(AsyncModuleDriver):
    EXPECTED_MODULE_ID = SensorModule.EXPECTED_MODULE_ID

    def __init__(self, client: AsyncProtocolClient, imu_config: Mapping[str, int] | None = None) -> None:
        super().__init__(client)
        self.imu_config = ImuConfig(**(imu_config or DEFAULT_IMU_CONFIG))
        self.seq_watch = SeqWatch()

    async def initialise(self) -> None:
        cfg = self.imu_config
        await self.call("SET_IMU_CONFIG", accel_fs_g=cfg.accel_fs_g, gyro_fs_dps=cfg.gyro_fs_dps,
                        odr_hz=cfg.odr_hz)
        self.seq_watch.clear()

    async def imu_raw(self, unit: int = 0) -> RawImu:
        r = await self.call("GET_IMU", unit=unit)
        a, g = r["accel"], r["gyro"]
        now_s = asyncio.get_running_loop().time()
        if self.seq_watch.restarted(unit, r["seq"], now_s, self.imu_config.odr_hz):
            await self.check_reboot()
        return RawImu(r["seq"], (a[0], a[1], a[2]), (g[0], g[1], g[2]))

    async def proximity(self) -> tuple[int, list[int]]:
        r = await self.call("GET_PROXIMITY")
        return r["valid"], list(r["counts"])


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
