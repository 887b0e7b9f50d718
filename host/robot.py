"""One robot as the host sees it: the bus, the clock, the power switches and the drivers."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

from host.clock import Clock
from host.drivers import (
    BatteryMonitor,
    CalibratedImu,
    Identity,
    ModuleDriver,
    MotorController,
    PidGains,
    PowerControl,
    SensorModule,
)
from host.gpio import PowerSwitches
from host.link import Bus, LinkStats, NoAcknowledge, ProtocolClient
from host.localization import GyroCalibration, Pose, PoseEstimator, PoseMethod
from host.motion import Executor, MotionConfig, ScriptLine, TickRecord
from host.robot_constants import (
    GYRO_CALIBRATION_SAMPLES,
    LOOP_RATE_HZ,
    MADGWICK_BETA,
    MOTOR_ADDRESS,
    SENSOR_ADDRESS,
    TURN_CORRECTION_FACTOR,
)

BOOT_POLL_S = 0.01


class Robot:
    def __init__(
        self,
        bus: Bus,
        clock: Clock,
        switches: PowerSwitches | None = None,
        *,
        imu_config: Mapping[str, int] | None = None,
        motor_gains: Mapping[int, PidGains] | None = None,
        watchdog_ms: int = 500,
    ) -> None:
        self.bus = bus
        self.clock = clock
        self.power = PowerControl(switches, clock) if switches is not None else None
        self.motor = MotorController(ProtocolClient(bus, MOTOR_ADDRESS, clock), watchdog_ms, motor_gains)
        self.sensors = SensorModule(ProtocolClient(bus, SENSOR_ADDRESS, clock), imu_config)
        self.battery = BatteryMonitor(bus)
        self.calibration: GyroCalibration | None = None
        self.executor: Executor | None = None

    def link_stats(self) -> dict[str, LinkStats]:
        return {"motor": self.motor.client.stats, "sensor": self.sensors.client.stats}

    def powered(self) -> None:
        if self.power is not None:
            self.power.power_up()

    def wait_identify(self, drv: ModuleDriver, boot_wait_s: float = 0.5) -> Identity:
        """IDENTIFY, polling while the address is not acknowledged (a module boots in
        50 / 200 ms after power or reset) for up to ``boot_wait_s``."""
        deadline = self.clock.now() + boot_wait_s
        while True:
            try:
                return drv.identify()
            except NoAcknowledge:
                if self.clock.now() >= deadline:
                    raise
                self.clock.sleep(BOOT_POLL_S)

    def start(self, modules: Iterable[str] = ("motor", "sensor"), boot_wait_s: float = 0.5) -> dict[str, Identity]:
        """Power the modules, wait until they answer, configure them."""
        self.powered()
        out: dict[str, Identity] = {}
        for name in modules:
            drv: ModuleDriver = self.motor if name == "motor" else self.sensors
            self.wait_identify(drv, boot_wait_s)
            out[name] = drv.start()
        return out

    def calibrate(self, n: int = GYRO_CALIBRATION_SAMPLES) -> GyroCalibration:
        self.calibration = self.sensors.calibrate_gyro(n)
        return self.calibration

    def make_executor(
        self,
        method: PoseMethod | str = PoseMethod.THESIS,
        *,
        correction_factor: float = TURN_CORRECTION_FACTOR,
        beta: float = MADGWICK_BETA,
        config: MotionConfig | None = None,
        on_tick: Callable[[TickRecord], None] | None = None,
    ) -> Executor:
        if self.calibration is None:
            raise RuntimeError("calibrate the gyroscope before running (Robot.calibrate)")
        cfg = config or MotionConfig()
        rate = cfg.loop_rate_hz if cfg.loop_rate_hz else LOOP_RATE_HZ
        est = PoseEstimator(method, correction_factor=correction_factor, beta=beta, sample_rate_hz=rate)
        self.executor = Executor(
            self.motor, CalibratedImu(self.sensors, self.calibration), self.clock, est, config=cfg,
            on_tick=on_tick,
        )
        return self.executor

    def run(self, script: Iterable[ScriptLine], **kwargs: Any) -> Pose:
        ex = self.make_executor(**kwargs)
        try:
            return ex.run(script)
        finally:
            try:
                self.motor.coast()
            except Exception:  # best effort: the original error matters more
                pass
